// Inventory drift: the quasi-static change a store goes through between the
// mapping walk and a later visit (paper §2.2: "objects frequently shift or
// fluctuate in quantity"), applied to a generated scene, and a second, shorter
// walk rendered through the drifted store — the honest test of a localizer
// built on the first walk's map.
//
//   GIST_ASSIGN_OR_RETURN(DriftedScene d,
//                         ApplyInventoryDrift(store.scene, store.catalogue,
//                                             InventoryDriftOptions{}, seed));
//   d.scene   // the store as it is now; d.moved, d.out_of_stock, ...
//
// Drift model. Placements (runs of facings of one SKU on one shelf level)
// are drawn without replacement, in a seeded random order, into three
// disjoint sets:
//   moved         pairs of placements in different zones swap their SKUs
//                 (product A now sits where B was, and B where A was);
//   out of stock  the placement is removed (an empty slot);
//   substituted   the placement is restocked with another SKU of the same
//                 catalogue category, preferring one not yet in the scene
//                 (else one stocked elsewhere; any other SKU when the
//                 category has no other).
// A restocked placement keeps its slot: facings = max(1, ⌊slot width / SKU
// width⌋), width = facings × SKU width, its front centre and height
// recomputed as the generator places them. Placements of the scenario and
// probe targets are left alone (keep_target_skus) so the store's scenarios
// stay valid. Deterministic for (scene, options, seed).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/generators/capture_renderer.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators {

struct InventoryDriftOptions {
  // Share of placements whose SKU moves (swaps with another placement's).
  // Range [0, 1].
  double moved_fraction = 0.10;
  // Share of placements sold out (removed). Range [0, 1].
  double out_of_stock_fraction = 0.05;
  // Share of placements restocked with another SKU. Range [0, 1].
  double substituted_fraction = 0.10;
  // Leave the scenario and probe targets' placements unchanged.
  bool keep_target_skus = true;

  // InvalidArgument naming the field; the three fractions must sum to <= 1.
  Status Validate() const;
};
nlohmann::json ToJson(const InventoryDriftOptions& o);
Result<InventoryDriftOptions> InventoryDriftOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

struct DriftedScene {
  scenes::Scene scene;
  int moved = 0;         // placements whose SKU changed by a swap
  int out_of_stock = 0;  // placements removed
  int substituted = 0;   // placements restocked with a new SKU
};

// Errors: invalid options, a placement whose SKU or fixture is unknown.
Result<DriftedScene> ApplyInventoryDrift(const scenes::Scene& scene,
                                         const scenes::Catalogue& catalogue,
                                         const InventoryDriftOptions& options,
                                         uint64_t seed);

// The second walk. The render options of the first walk are reused except
// the trajectory: another seed (the first's + seed_offset), a frame every
// frame_every poses, and only the first `frames` frames.
struct DriftWalkOptions {
  InventoryDriftOptions drift;
  // Frames of the second walk. Range [1, 100000].
  int frames = 200;
  // A frame every this many 60 Hz poses (15: 4 fps, so 200 frames cover 50
  // s of walking). Range [1, 600].
  int frame_every = 15;
  // Walk seed = first walk's seed + seed_offset (a different route through
  // the store's aisles and different sweeps). Range >= 1.
  uint64_t seed_offset = 1000;

  Status Validate() const;
};
nlohmann::json ToJson(const DriftWalkOptions& o);
Result<DriftWalkOptions> DriftWalkOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source);

struct DriftWalk {
  DriftedScene drifted;
  RenderSummary render;
};

// Writes the drifted scene (scene.json, catalogue.json) to `scene_dir` and
// renders the second walk into `capture_dir` (a capture with ground truth,
// as gist render writes). `first_walk` is the first walk's render options and
// `first_seed` its seed (ground_truth/render.json of the mapping capture).
Result<DriftWalk> RenderDriftWalk(const scenes::Scene& scene,
                                  const scenes::Catalogue& catalogue,
                                  const RenderOptions& first_walk,
                                  uint64_t first_seed,
                                  const DriftWalkOptions& options,
                                  uint64_t drift_seed,
                                  const std::filesystem::path& scene_dir,
                                  const std::filesystem::path& capture_dir,
                                  Progress& progress = NullProgress());

}  // namespace gist::generators
