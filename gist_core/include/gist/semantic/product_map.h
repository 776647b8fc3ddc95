// Product positions (paper §3.3): each labelled crop is placed on the map by
// median-depth unprojection of its box centre, X = t + Z·R·K⁻¹·ũ, snapped
// along the camera's line of sight to the shelf boundary (Bresenham on the
// occupancy grid), and repeated observations of one product across keyframes
// are merged into one map entry with a count (and, with the tracks crop
// strategy, the views of one track are one entry whatever their labels). Each
// entry is then bound to its nearest visible graph edge and aisle side.
//
//   GIST_ASSIGN_OR_RETURN(ProductMap products,
//                         LocateProducts(capture, grid, floor_y, crops, labels,
//                                        ProductMapOptions{}));
//   BindProducts(topology.graph, grid, &products);
//
// Map frame as map::OccupancyGrid: (world x, −world z); height above the
// floor = world y − floor_height_m.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/labeler.h"
#include "gist/semantic/tracks.h"
#include "gist/topology/graph.h"

namespace gist::semantic {

struct ProductMapOptions {
  // The median depth is taken over the central part of the box, this fraction
  // of its width and height (the box edges catch the shelf and neighbours).
  // Range (0, 1].
  double box_core_fraction = 0.5;
  // Fewer valid depth pixels (non-zero, confidence ≥ min_confidence) than this
  // in the core: the observation is dropped (no depth). Range [1, 10000].
  int min_depth_pixels = 3;
  int min_confidence = 1;  // ARKit confidence 0/1/2, range [0, 2]
  // Bresenham snap (paper §3.3): the ray camera → raw point is walked on the
  // grid up to this far past the point; the product moves to where the ray
  // first enters an occupied cell (pulled back when the point lies inside an
  // obstacle, dragged forward when it falls short of the shelf). A boundary
  // farther than max_snap_m from the raw point is not trusted: the point
  // stays. Metres, ranges [0, 5] and [0, 5]; snap = false is the ablation.
  bool snap = true;
  double snap_extension_m = 1.0;
  double max_snap_m = 1.0;
  // A point whose boundary lies within this distance along the ray stays
  // where the depth put it: the snap corrects outliers, and at a grazing
  // angle a one-cell error of the grid becomes several cells along the ray.
  // 0 = the paper's unconditional snap. Metres, range [0, 1].
  double snap_tolerance_m = 0.0;
  // A box without depth (beyond the LiDAR's range, dropouts) is placed where
  // its centre ray, walked on the grid from the camera, first enters an
  // occupied cell within grid_ray_max_m; false (the paper: no depth, no
  // position) drops it. Off by default: on paper-grocery it adds 269
  // observations (+2.5 points of placement recall) but their errors are
  // large (the ray meets the first obstacle, often not the product's shelf;
  // position error p90 0.26 → 0.79 m). Metres, (0, 50].
  bool grid_ray_without_depth = false;
  double grid_ray_max_m = 8.0;
  // Observations whose labels normalise to the same key (name and brand, or
  // brand and category for partial answers) and lie within this distance of
  // each other (single linkage) are one product. Metres, range [0, 10].
  double merge_radius_m = 0.75;
  // Tracks only (observations with a track): an observation with a partial
  // answer (no name or no brand) joins the nearest observation with a
  // complete answer within this distance and partial_max_height_gap_m of
  // its height — one spot of a shelf face is one product, so it is the same
  // product split into two tracks, not a neighbour. 0 = off. Metres, ranges
  // [0, 2] and [0, 2].
  double partial_merge_radius_m = 0.15;
  double partial_max_height_gap_m = 0.06;

  Status Validate() const;
};
nlohmann::json ToJson(const ProductMapOptions& o);
Result<ProductMapOptions> ProductMapOptionsFromJson(const nlohmann::json& j,
                                                    std::string_view source);

// Median z-depth (metres) of the valid depth pixels (non-zero, confidence ≥
// options.min_confidence) in the part of `box` (RGB pixels) centred at
// fraction `centre_x` of its width and its vertical centre, spanning
// `width_fraction` × box_core_fraction of it, read at depth resolution;
// nullopt with fewer than options.min_depth_pixels. The box core of the
// paper's unprojection is centre_x = 0.5, width_fraction =
// box_core_fraction.
std::optional<double> MedianBoxDepth(const cv::Mat& depth,
                                     const cv::Mat& confidence,
                                     const capture::Intrinsics& rgb_k,
                                     const cv::Rect2d& box,
                                     double centre_x,
                                     double width_fraction,
                                     const ProductMapOptions& options);

// Locates a detection on the shelf face for the tracks (tracks.h): the
// centre strip's median depth unprojected at the box centre, the strips at
// 20 % and 80 % of the width (each 20 % wide) unprojected at their own depth
// and extended to the box edges (the face segment; at the centre depth when a
// strip has too little depth, frontality then 1). Sets `record`'s located,
// centre_m, left_m, right_m, height_m, depth_m, frontality; `depth` and
// `confidence` are frame `record->frame`'s.
void LocateDetection(const capture::Capture& capture,
                     const cv::Mat& depth,
                     const cv::Mat& confidence,
                     double floor_height_m,
                     const ProductMapOptions& options,
                     DetectionRecord* record);

// Lower case, ASCII letters and digits only, words separated by one space:
// "Laxmi  Chana-Dal" → "laxmi chana dal". The key labels are merged on.
std::string NormaliseLabelText(std::string_view text);

// One labelled crop placed on the map.
struct Observation {
  int crop = 0;   // index into the crops given to LocateProducts
  int frame = 0;  // capture frame
  DetectionPass pass = DetectionPass::kShelf;
  cv::Rect2d box;  // detector box, RGB pixels
  ProductLabel label;
  // Placed on the map: by depth, or (from_grid) by the grid ray. false:
  // dropped (no depth in the box core and no obstacle along the ray).
  bool has_depth = false;
  bool from_grid = false;
  double depth_m = 0;  // median z-depth in the box core (0 when from_grid)
  Eigen::Vector2d camera_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d raw_m = Eigen::Vector2d::Zero();  // unprojected, map frame
  double height_m = 0;                              // above the floor
  bool snapped = false;                             // the snap moved it
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // after the snap
  // The free cell in front of the product along the line of sight (where a
  // shopper stands to see it); raw_m when the ray met no obstacle.
  Eigen::Vector2d access_m = Eigen::Vector2d::Zero();
  int product = -1;  // the map entry it was merged into; -1 when dropped
  int track = -1;    // the crop's product track; -1 under the paper rule
};

// One map entry: a product seen in one or more keyframes.
struct Product {
  int id = 0;          // index in ProductMap::products
  ProductLabel label;  // the most frequent label among its observations
  std::string key;     // normalised merge key
  DetectionPass pass = DetectionPass::kShelf;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();      // median, snapped
  Eigen::Vector2d raw_position_m = Eigen::Vector2d::Zero();  // median, raw
  Eigen::Vector2d access_m = Eigen::Vector2d::Zero();        // median
  double height_m = 0;  // median above the floor
  int count = 0;        // observations merged
  // Some observation was labelled sharp: only these feed localization, zones
  // and landmarks (paper §3.3).
  bool sharp = false;
  std::vector<int> observations;  // indices into ProductMap::observations
  // Set by BindProducts: the edge the product is reached from, and its side.
  std::optional<routing::EdgeBinding> binding;
};

struct ProductMap {
  std::vector<Observation> observations;  // one per labelled crop
  std::vector<Product> products;
  int not_products = 0;      // cells the labeller called no product
  int dropped_no_depth = 0;  // product cells placed neither by depth nor grid
  int placed_by_grid = 0;    // product cells without depth, placed by the ray
  int snapped = 0;           // observations the snap moved
};

// Places every crop labelled as a product. `labels` is parallel to `crops`.
// Errors: sizes disagree, a depth or confidence image fails to load (naming
// the file), invalid options.
Result<ProductMap> LocateProducts(const capture::Capture& capture,
                                  const map::OccupancyGrid& grid,
                                  double floor_height_m,
                                  const std::vector<Crop>& crops,
                                  const std::vector<ProductLabel>& labels,
                                  const ProductMapOptions& options);

// Binds each product to the nearest edge from whose projection point the
// product's access point is in line of sight on the grid (so a product on
// the far side of a shelf never binds to the wrong aisle), falling back to
// the nearest edge. No-op on a graph without edges.
void BindProducts(const topology::Graph& graph,
                  const map::OccupancyGrid& grid,
                  ProductMap* products);

// map.json's "products": [{id, name, brand, packaging, category, pass,
// position_m, raw_position_m, access_m, height_m, count, sharp, edge, t,
// side, distance_m, frames}] and "observations" summary counts.
nlohmann::json ProductsToJson(const ProductMap& map);
// Reads the entries back (observations are not stored). Strict.
Result<std::vector<Product>> ProductsFromJson(const nlohmann::json& j,
                                              std::string_view source);

}  // namespace gist::semantic
