// Scores of the product map against a simulated capture's ground truth
// (issue "Semantic product map"): recall of placements by shelf level, label
// accuracy, position error before and after the Bresenham snap, aisle-side
// accuracy.
//
// Which product an observation saw is read from the ground truth: the
// placement covering most of its detection box's central half in the
// frame's instance image (ground_truth/instances/NNNNNN.png). A map entry's
// true placement is the one most of its observations saw.
//
//   GIST_ASSIGN_OR_RETURN(auto truth, CropTruth::Load(capture_dir, crops));
//   ProductScore s = ScoreProducts(products, graph, truth, scene, catalogue);
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/product_map.h"
#include "gist/topology/graph.h"

namespace gist::metrics {

// The true placement behind each crop (-1: background, a false detection).
struct CropTruth {
  std::vector<int> placement;  // parallel to the crops; index into
                               // Scene::placements
  // Reads instances.json and the instance image of every frame with a crop.
  static Result<CropTruth> Load(const std::filesystem::path& capture_dir,
                                const std::vector<semantic::Crop>& crops);
};

// How a free-text label compares with the true SKU. Text is compared after
// semantic::NormaliseLabelText; the category counts as right when a word of
// it (plural "s"/"es" stripped) is a word of the SKU's category name, its
// zone's name, its category id or its product type ("dal" ~ "Chana Dal",
// "Pulses" ~ "Lentils, beans & pulses") — a lenient reading of what a VLM
// means; words under 3 letters and "and", "the", "goods", "food", "items",
// "other" never match.
enum class LabelMatch {
  kExact,         // the true name is in the label's name
  kBrandOnly,     // not exact, but the brand is right
  kCategoryOnly,  // neither, but the category is right
  kWrong,
};
LabelMatch MatchLabel(const semantic::ProductLabel& label,
                      const scenes::Sku& sku,
                      const scenes::Scene& scene);

struct LevelRecall {
  int level = 0;
  int placements = 0;   // stocked placements on this level
  int found = 0;        // seen by some map entry
  int found_exact = 0;  // seen by an entry whose label is exact
};

// Map entry position errors, metres (localization_metrics.h's ErrorStats
// is the localizer's own: mean and sd).
struct PositionErrorStats {
  int n = 0;
  double median_m = 0, p90_m = 0, mean_m = 0;
};

struct ProductScore {
  int products = 0;             // map entries
  int products_background = 0;  // entries whose observations saw no product
  int products_true = 0;        // entries with a true placement
  int distinct_skus_found = 0;  // SKUs some entry saw
  int skus_stocked = 0;         // SKUs on a shelf in the scene
  int placements = 0;
  int placements_found = 0;
  std::vector<LevelRecall> by_level;
  // Of the entries with a true placement, by label match.
  int label_exact = 0, label_brand_only = 0, label_category_only = 0,
      label_wrong = 0;
  // Of the sharp entries only (what localization, zones and landmarks use).
  int sharp_products = 0, sharp_exact = 0;
  PositionErrorStats error_raw;      // entry raw position → true front centre
  PositionErrorStats error_snapped;  // entry position → true front centre
  // Entries with a binding whose true position lies on the same side of the
  // bound edge as the entry (kOn counts as wrong).
  int side_checked = 0, side_correct = 0;
  // Bound to an edge within 1.5 m of the placement's shelf face's aisle
  // point (true front centre + 0.5 m along the face normal).
  int edge_checked = 0, edge_near_truth = 0;
  // Per placement: 0 not found, 1 seen by some entry, 2 by an exact one
  // (not in JSON; the coverage table below reads it).
  std::vector<int> found_by_placement;
};

ProductScore ScoreProducts(const semantic::ProductMap& products,
                           const topology::Graph& graph,
                           const CropTruth& truth,
                           const scenes::Scene& scene,
                           const scenes::Catalogue& catalogue);
nlohmann::json ToJson(const ProductScore& score);

// Where the stocked placements of each shelf level are lost (issue 25), from
// the simulated sensors' ground truth over the frames the detector ran on.
// Each placement lands in one bin:
//   found          some map entry saw it (ProductScore::found_by_placement)
//   not_labelled   some detection's box saw it (CropTruth's rule), but no
//                  map entry: not selected, no depth, called "no product",
//                  beyond the budget, blurred-only track
//   never_in_view  in no frame with at least min_visible_px pixels of it in
//                  the instance image
//   too_oblique    in view, but only where the true camera looks at its face
//                  more than max_oblique_deg off the face normal
//   too_blurred    in view and frontal enough, but the RGB inside its visible
//                  box never reaches min_sharpness (Laplacian variance)
//   not_detected   in view, frontal and sharp somewhere, never detected
struct CoverageOptions {
  int min_visible_px = 50;      // pixels of 960×720, range [1, 1e6]
  double max_oblique_deg = 70;  // range (0, 90]
  double min_sharpness = 20;    // the simulated detector's blur midpoint
};
struct LevelCoverage {
  int level = 0;
  int placements = 0;
  int found = 0, not_labelled = 0, never_in_view = 0, too_oblique = 0,
      too_blurred = 0, not_detected = 0;
};
// `frames`: the frames the detector ran on (keyframes); `detections`:
// crops (frame, detection_box) of every detection made on them. Reads
// ground_truth/{instances.json, poses.csv, instances/NNNNNN.png} and the RGB
// frames; errors name the file.
Result<std::vector<LevelCoverage>> ScoreCoverage(
    const std::filesystem::path& capture_dir,
    const std::vector<int>& frames,
    const std::vector<semantic::Crop>& detections,
    const ProductScore& score,
    const scenes::Scene& scene,
    const CoverageOptions& options = {});
nlohmann::json ToJson(const std::vector<LevelCoverage>& coverage);

}  // namespace gist::metrics
