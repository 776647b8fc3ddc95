// Multi-stop routes (paper §4.2, "optimized multi-stop path planning"): the
// order in which to visit N targets from a start that minimises the total
// walk on the navigation graph, and the walk itself, leg by leg.
//
//   GIST_ASSIGN_OR_RETURN(routing::MultiStopResult plan,
//                         routing::PlanMultiStop(graph, grid, user_m,
//                                                {rice_m, ghee_m, masala_m}));
//   plan.order;      // {2, 0, 1}: masala first, then rice, then ghee
//   plan.length_m;   // total walk
//   plan.legs[0];    // the route start → masala
//
// Costs are walking distances from routing::Router, one route per ordered
// pair: leg i → j starts where the route to i ended (the projection of target
// i onto its aisle's edge: products sit on shelves, which are occupied, so a
// route cannot start at the product itself). The order is exact (Held–Karp
// dynamic programming, O(2^N · N²)) for N ≤ MultiStopOptions::exact_max_stops,
// nearest neighbour improved by 2-opt above. The walk is open (it ends at the
// last target) unless return_to_start.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/topology/graph.h"

namespace gist::routing {

struct MultiStopOptions {
  RouteOptions route;
  // Held–Karp up to this many targets (2^12 · 12² ≈ 0.6 M steps, ~1 ms);
  // heuristic above. Range [0, 16].
  int exact_max_stops = 12;
  // 2-opt passes over the heuristic order (each O(N³)). Range [0, 1000].
  int max_two_opt_passes = 100;
  // The walk comes back to the start after the last target.
  bool return_to_start = false;
  // InvalidArgument naming the field: "multi_stop.exact_max_stops = 20: must
  // be in [0, 16]"; the route options' own checks.
  Status Validate() const;
};

// The best visiting order for a cost matrix: cost[i][j] is the cost of going
// from i to j, index 0 the start, 1..N the stops (all finite, ≥ 0; the matrix
// is square, possibly asymmetric). `order` lists the stops 1..N in visiting
// order. Exact when N ≤ exact_max_stops.
struct VisitOrder {
  std::vector<int> order;
  double cost = 0.0;
  bool exact = false;
};
VisitOrder SolveVisitOrder(const std::vector<std::vector<double>>& cost,
                           int exact_max_stops = 12,
                           int max_two_opt_passes = 100,
                           bool return_to_start = false);

enum class MultiStopStatus {
  kNotRun,     // PlanMultiStop was not called
  kOk,         // every target is visited
  kPartial,    // some targets cannot be reached from the start (listed)
  kNoRoute,    // none can (or the start is not routable: outside, obstacle)
  kNoTargets,  // no targets were given
};
std::string_view MultiStopStatusName(MultiStopStatus s);  // "ok", ...

struct MultiStopResult {
  MultiStopStatus status = MultiStopStatus::kNotRun;
  std::string message = "PlanMultiStop was not called.";
  bool ok() const { return status == MultiStopStatus::kOk; }
  // Indices into the given targets, in visiting order (reachable ones only).
  std::vector<int> order;
  std::vector<int> unreachable;  // targets no route reaches, ascending
  double length_m = 0.0;         // sum of the legs' lengths
  bool exact = false;            // the order is optimal (Held–Karp)
  // legs[k] walks to targets[order[k]] (from the start, then from where the
  // previous leg ended); a final leg back to the start if return_to_start.
  std::vector<RouteResult> legs;
  int routes_computed = 0;  // pairwise routes (for the cost matrix)
};

// Errors: invalid options, non-finite points, an empty grid (as Route). The
// route outcomes (no path, outside the map) are statuses.
Result<MultiStopResult> PlanMultiStop(
    const topology::Graph& graph,
    const map::OccupancyGrid& grid,
    const Eigen::Vector2d& start_m,
    const std::vector<Eigen::Vector2d>& targets_m,
    const MultiStopOptions& options = {});

// status, message, order, unreachable, length, exact, legs (ToJson of each).
nlohmann::json ToJson(const MultiStopResult& result);

}  // namespace gist::routing
