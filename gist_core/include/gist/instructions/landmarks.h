// Route landmarks (paper §4.4): from the midpoint of each segment of a route,
// every mapped product within `radius_m` (paper: 50 px = 2.5 m) whose cell is
// in Bresenham line of sight on the occupancy grid is a candidate; candidates
// are deduplicated by category (each category once per route, at the probe
// point it is nearest to), and each gets its side of the path — the sign of
// the cross product of the segment's heading with (product − midpoint),
// positive = left.
//
//   std::vector<std::string> cats = ...;  // category per product, "" = none
//   GIST_ASSIGN_OR_RETURN(auto marks,
//                         FindLandmarks(route, grid, products, cats, {}));
//   marks[0].category;  // "Condiments", marks[0].side == Side::kRight
//
// Products are visible from the aisle, but they sit on shelves the grid marks
// occupied: the sight line may cross occupied cells within
// los_end_tolerance_m of the product (its own shelf), nowhere else.
// Unknown cells do not block (unscanned is not a wall).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/semantic/product_map.h"

namespace gist::instructions {

struct LandmarkOptions {
  // Products farther than this from a segment's midpoint are not landmarks
  // of it. Paper §4.4: 50 px at 0.05 m/px = 2.5 m. Metres, range (0, 20].
  double radius_m = 2.5;
  // The sight line may cross occupied cells this close to the product (the
  // shelf it stands on). Metres, range [0, 2].
  double los_end_tolerance_m = 0.3;
  // Only products labelled sharp are landmarks (paper §3.3: the sharp ones
  // feed localization, zones and landmarks). false: every product.
  bool sharp_only = true;

  // InvalidArgument naming the field, e.g.
  // "landmarks.radius_m = 0: must be in (0, 20]".
  Status Validate() const;
};
nlohmann::json ToJson(const LandmarkOptions& o);
// Strict: unknown keys are errors naming "<source>.<key>"; validated.
Result<LandmarkOptions> LandmarkOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source);

struct Landmark {
  std::string category;  // the deduplication key, as given by the caller
  int product = -1;      // index into the products given
  int segment = 0;       // route segment whose midpoint sees it
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double distance_m = 0.0;  // from the segment's midpoint
  // Along the segment from its start to the product's foot point on the
  // segment's chord, clamped to [0, length]. Metres.
  double along_m = 0.0;
  routing::Side side = routing::Side::kOn;
};

// True when the Bresenham line from `from_m` to `to_m` meets no occupied cell
// farther than `end_tolerance_m` from `to_m`. Points outside the grid: false.
bool LineOfSight(const map::OccupancyGrid& grid,
                 const Eigen::Vector2d& from_m,
                 const Eigen::Vector2d& to_m,
                 double end_tolerance_m);

// Landmarks of an ok route, sorted by (segment, along_m, category). Products
// with an empty category are skipped. `categories` is parallel to `products`
// (InvalidArgument otherwise, as for invalid options). Cost O(segments ×
// products + visible × radius / resolution).
Result<std::vector<Landmark>> FindLandmarks(
    const routing::RouteResult& route,
    const map::OccupancyGrid& grid,
    const std::vector<semantic::Product>& products,
    const std::vector<std::string>& categories,
    const LandmarkOptions& options);

nlohmann::json ToJson(const Landmark& landmark);

}  // namespace gist::instructions
