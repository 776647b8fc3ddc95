// The store spec: what a preset in scenes/data/presets says, and what `gist
// generate --spec FILE` reads. A spec plus a seed determines a scene.
//
// Every field has its default here; a spec file lists only what it changes.
// Unknown keys are rejected, naming them ("store.widht_m: unknown key").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/generators/catalogue_builder.h"

namespace gist::generators {

inline constexpr int kStoreSpecFormatVersion = 1;

struct StoreSpec {
  std::string name = "custom";  // preset name, written into scene.json
  // "grocery": gondola aisles, produce, coolers, checkout (the paper's store).
  // "warehouse": long pallet-racking aisles, no produce or checkout.
  std::string kind = "grocery";

  struct Store {
    // Floor area of the rectangular outline. Paper: 3,500 sq ft ≈ 325 m². Range
    // [20, 20000]: generation grows faster than the area (measured on 2
    // cores: 3,600 m² 6 s, 10,000 m² 23 s), and beyond 20,000 m² (5.5× the
    // warehouse preset) generating, rendering and mapping would each take
    // tens of minutes, so a larger value is refused up front.
    double area_m2 = 325.0;
    // Width/depth ratio drawn uniformly in [aspect_min, aspect_max] per seed.
    // Range [0.5, 3].
    double aspect_min = 1.0;
    double aspect_max = 1.35;
    double wall_height_m = 3.0;
  } store;

  struct Aisles {
    // Clear width between facing shelves, drawn per seed in [width_min_m,
    // width_max_m]. Range [0.6, 4].
    double width_min_m = 1.0;
    double width_max_m = 1.8;
    // Depth of a double-sided gondola (or a back-to-back rack pair). Range
    // [0.3, 3].
    double gondola_depth_m = 1.0;
    double gondola_height_m = 1.9;
    // Depth of the end caps at each end of a gondola run. Range [0, 1].
    double end_cap_depth_m = 0.45;
    // Width of the front, back and cross alleys. Range [0.8, 5].
    double front_alley_m = 1.6;
    double back_alley_m = 1.4;
    double cross_aisle_m = 1.4;
    // Whether the gondola runs are split by a cross-aisle, and where (fraction
    // of run length from the front, drawn per seed in [cross_aisle_min,
    // cross_aisle_max]).
    bool cross_aisle = true;
    double cross_aisle_min = 0.35;
    double cross_aisle_max = 0.6;
  } aisles;

  struct Shelving {
    int levels = 5;         // shelf levels per face. Range [1, 10].
    double bottom_m = 0.1;  // height of the lowest shelf surface
    double top_m =
        1.8;  // height of the highest shelf surface... below fixture top
    double wall_shelf_depth_m = 0.5;
  } shelving;

  struct Front {
    // Depth of the strip between the front wall and the front alley that holds
    // checkouts and produce (grocery only). Range [0, 10].
    double depth_m = 2.6;
    int checkouts = 2;  // Range [0, 20].
    int produce_tables =
        3;  // produce tables (+ one bin per table). Range [0, 50].
  } front;

  struct Cold {
    // Length of upright coolers (dairy) along the back wall and of freezers
    // along the side wall opposite the entrance. Range [0, 200].
    double cooler_length_m = 6.0;
    double freezer_length_m = 7.0;
    double depth_m = 0.8;
  } cold;

  struct Clutter {
    int carts = 4;
    int crate_stacks = 6;
    int promo_displays = 3;
    int wall_sections = 4;
  } clutter;

  CatalogueOptions catalogue;

  // Scenario set to place: "paper" (scenes/data/scenarios/paper.json), a path,
  // or "" for none.
  std::string scenarios = "paper";
  // Zone layouts tried to put every scenario target inside its own zone. Range
  // [1, 100000].
  int zone_attempts = 300;

  Status Validate() const;
};

nlohmann::json ToJson(const StoreSpec& spec);
// Strict parse; `source` (a file name) prefixes every message.
Result<StoreSpec> StoreSpecFromJson(const nlohmann::json& j,
                                    const std::string& source);
// A preset by name (embedded scenes/data/presets/<name>.json) or a spec file
// path, with dotted `key=value` overrides applied before the strict parse.
Result<StoreSpec> LoadStoreSpec(const std::string& name_or_path,
                                const std::vector<std::string>& overrides = {});
// Embedded preset names, sorted.
std::vector<std::string> PresetNames();

}  // namespace gist::generators
