// The walk to a search answer: from a start, through every target it has a
// position for (one target: a route; a dish: the optimal multi-stop order).
//
//   GIST_ASSIGN_OR_RETURN(SearchAnswer a, search.Search("biryani", {}));
//   GIST_ASSIGN_OR_RETURN(SearchRoute r,
//                         RouteToTargets(&a, graph, grid, start_m, options));
//   r.plan->length_m;              // the whole walk
//   a.targets[r.point_target[r.plan->order[0]]];  // the first stop
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/multi_stop.h"
#include "gist/routing/route.h"
#include "gist/semantic/search.h"
#include "gist/topology/graph.h"

namespace gist::semantic {

struct SearchRoute {
  // Absent when no target has a position.
  std::optional<routing::MultiStopResult> plan;
  // plan's stop k is answer.targets[point_target[k]].
  std::vector<int> point_target;
};

// First, among the hits of a product target's class and ingredient that
// score the same as it (one product seen in several places), the one with the
// shortest walk from the start becomes the target (at most 16 are routed);
// then a product target the start cannot reach (a product seen across a
// gap the graph does not bridge) gives way to the next hit of the same class
// for the same thing that it can reach (its reason says so); then the walk
// through every target that is not kNone. Errors: invalid route options.
Result<SearchRoute> RouteToTargets(SearchAnswer* answer,
                                   const topology::Graph& graph,
                                   const map::OccupancyGrid& grid,
                                   const Eigen::Vector2d& from_m,
                                   const routing::RouteOptions& options);

// The lowest-id node of the graph's largest connected component (by edge
// length): scans leave small islands (a corner seen once) that nothing can be
// routed to from, and node 0 may be on one. −1 for a graph without edges. The
// default start when a map records no entrance.
int DefaultStartNode(const topology::Graph& graph);

}  // namespace gist::semantic
