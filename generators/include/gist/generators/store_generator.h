// The procedural store: a spec and a seed → a scene (fixtures, stocked
// products, zones, clutter, the aisle graph, the paper's scenarios placed so
// that their ground-truth routes match the paper) plus its ground-truth
// rasters. Deterministic: the same spec and seed give byte-identical output.
//
//   GIST_ASSIGN_OR_RETURN(auto spec, LoadStoreSpec("paper-grocery"));
//   GIST_ASSIGN_OR_RETURN(auto store, GenerateStore(spec, /*seed=*/1));
//   GIST_RETURN_IF_ERROR(WriteStore(store, "out/paper-grocery"));
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/generators/store_spec.h"
#include "gist/map/occupancy_grid.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators {

// Resolution of the ground-truth rasters (the paper's map resolution).
inline constexpr double kGroundTruthResolutionM = 0.05;

struct GeneratedStore {
  scenes::Scene scene;
  scenes::Catalogue catalogue;
  // Static structure only (walls, fixtures); transient clutter is not in it.
  map::OccupancyGrid occupancy;
  // Zone index + 1 per free cell (0 = none), same size as `occupancy`, row 0 at
  // the bottom.
  cv::Mat zone_raster;
  double generation_time_s = 0.0;
};

Result<GeneratedStore> GenerateStore(const StoreSpec& spec,
                                     uint64_t seed,
                                     Progress& progress = NullProgress());

// Writes, into a folder that appears only when complete:
//   scene.json, catalogue.json, scenarios.csv, products.csv, aisle_graph.json,
//   occupancy.pgm + occupancy.yaml (ROS map_server), zones.png + zones.json
//   (legend), store.png (the top-down figure).
Status WriteStore(const GeneratedStore& store,
                  const std::filesystem::path& out_dir);

// The ground-truth walking route on the aisle graph from the entrance to a
// point: lexicographically shortest (length, then turns), where a turn is a
// heading change over `turn_threshold_deg` (the paper's 30°), counted from the
// entrance heading.
struct GroundTruthRoute {
  bool reachable = false;
  double length_m = 0.0;
  int turns = 0;
  std::vector<Eigen::Vector2d> polyline_m;
};

class RouteOracle {
 public:
  explicit RouteOracle(const scenes::Scene& scene,
                       double turn_threshold_deg = 30.0);
  // Route to the point of the aisle graph nearest to `goal_m`.
  GroundTruthRoute RouteTo(const Eigen::Vector2d& goal_m) const;

 private:
  struct State {
    double dist = 0;
    int turns = 0;
    int prev = -1;  // previous state index
  };
  int NearestEdge(const Eigen::Vector2d& p, double* t) const;
  GroundTruthRoute Finish(int edge, double t) const;

  std::vector<Eigen::Vector2d> nodes_;
  std::vector<std::pair<int, int>> edges_;  // undirected
  // Directed edge states: 2*e (a→b) and 2*e+1 (b→a).
  std::vector<State> states_;
  int entrance_node_ = -1;
  Eigen::Vector2d entrance_heading_;
  double cos_threshold_;
};

// Writes the top-down figure: fixtures, products coloured by zone, legend,
// scale bar, entrance, scenario targets and the aisle graph.
cv::Mat DrawStoreFigure(const scenes::Scene& scene,
                        const scenes::Catalogue& catalogue);

}  // namespace gist::generators
