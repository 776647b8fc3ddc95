#include "gist/routing/multi_stop.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gist/common/strings.h"

namespace gist::routing {
namespace {

constexpr double kUnreached = std::numeric_limits<double>::infinity();

double PathCost(const std::vector<std::vector<double>>& cost,
                const std::vector<int>& order,
                bool return_to_start) {
  double total = 0.0;
  int at = 0;
  for (int s : order) {
    total += cost[at][s];
    at = s;
  }
  if (return_to_start && !order.empty()) total += cost[at][0];
  return total;
}

VisitOrder HeldKarp(const std::vector<std::vector<double>>& cost,
                    bool return_to_start) {
  const int n = static_cast<int>(cost.size()) - 1;
  const size_t full = (size_t{1} << n) - 1;
  // dp[mask * n + last]: cheapest walk from the start through `mask` ending
  // at stop `last` (0-based stop index; stop k is matrix index k + 1).
  std::vector<double> dp((full + 1) * n, kUnreached);
  std::vector<int> parent((full + 1) * n, -1);
  for (int k = 0; k < n; ++k) dp[(size_t{1} << k) * n + k] = cost[0][k + 1];
  for (size_t mask = 1; mask <= full; ++mask) {
    for (int last = 0; last < n; ++last) {
      if (!(mask >> last & 1)) continue;
      const double here = dp[mask * n + last];
      if (here == kUnreached) continue;
      for (int next = 0; next < n; ++next) {
        if (mask >> next & 1) continue;
        const size_t m2 = mask | (size_t{1} << next);
        const double c = here + cost[last + 1][next + 1];
        if (c < dp[m2 * n + next]) {
          dp[m2 * n + next] = c;
          parent[m2 * n + next] = last;
        }
      }
    }
  }
  VisitOrder best;
  best.exact = true;
  best.cost = kUnreached;
  int last = -1;
  for (int k = 0; k < n; ++k) {
    const double c =
        dp[full * n + k] + (return_to_start ? cost[k + 1][0] : 0.0);
    if (c < best.cost) {
      best.cost = c;
      last = k;
    }
  }
  size_t mask = full;
  while (last >= 0) {
    best.order.push_back(last + 1);
    const int prev = parent[mask * n + last];
    mask &= ~(size_t{1} << last);
    last = prev;
  }
  std::reverse(best.order.begin(), best.order.end());
  return best;
}

}  // namespace

Status MultiStopOptions::Validate() const {
  GIST_RETURN_IF_ERROR(route.Validate());
  if (exact_max_stops < 0 || exact_max_stops > 16)
    return InvalidArgument(
        StrFormat("multi_stop.exact_max_stops = %d: must be in [0, 16]",
                  exact_max_stops));
  if (max_two_opt_passes < 0 || max_two_opt_passes > 1000)
    return InvalidArgument(
        StrFormat("multi_stop.max_two_opt_passes = %d: must be in [0, 1000]",
                  max_two_opt_passes));
  return Ok();
}

std::string_view MultiStopStatusName(MultiStopStatus s) {
  switch (s) {
    case MultiStopStatus::kNotRun:
      return "not_run";
    case MultiStopStatus::kOk:
      return "ok";
    case MultiStopStatus::kPartial:
      return "partial";
    case MultiStopStatus::kNoRoute:
      return "no_route";
    case MultiStopStatus::kNoTargets:
      return "no_targets";
  }
  return "not_run";
}

VisitOrder SolveVisitOrder(const std::vector<std::vector<double>>& cost,
                           int exact_max_stops,
                           int max_two_opt_passes,
                           bool return_to_start) {
  const int n = static_cast<int>(cost.size()) - 1;
  VisitOrder out;
  if (n <= 0) {
    out.exact = true;
    return out;
  }
  if (n <= std::min(exact_max_stops, 16))
    return HeldKarp(cost, return_to_start);
  // Nearest neighbour from the start.
  std::vector<bool> done(n + 1, false);
  int at = 0;
  for (int step = 0; step < n; ++step) {
    int best = -1;
    for (int k = 1; k <= n; ++k)
      if (!done[k] && (best < 0 || cost[at][k] < cost[at][best])) best = k;
    done[best] = true;
    out.order.push_back(best);
    at = best;
  }
  // 2-opt: reverse a segment when that shortens the walk (the matrix may be
  // asymmetric, so every candidate is costed in full).
  double current = PathCost(cost, out.order, return_to_start);
  for (int pass = 0; pass < max_two_opt_passes; ++pass) {
    bool improved = false;
    for (int i = 0; i + 1 < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        std::reverse(out.order.begin() + i, out.order.begin() + j + 1);
        const double c = PathCost(cost, out.order, return_to_start);
        if (c + 1e-12 < current) {
          current = c;
          improved = true;
        } else {
          std::reverse(out.order.begin() + i, out.order.begin() + j + 1);
        }
      }
    }
    if (!improved) break;
  }
  out.cost = current;
  out.exact = false;
  return out;
}

Result<MultiStopResult> PlanMultiStop(
    const topology::Graph& graph,
    const map::OccupancyGrid& grid,
    const Eigen::Vector2d& start_m,
    const std::vector<Eigen::Vector2d>& targets_m,
    const MultiStopOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  MultiStopResult result;
  const int n = static_cast<int>(targets_m.size());
  if (n == 0) {
    result.status = MultiStopStatus::kNoTargets;
    result.message = "no targets to visit";
    return result;
  }
  Router router;
  // Row 0: the start to every target.
  std::vector<RouteResult> from_start(n);
  std::vector<int> reachable;
  for (int k = 0; k < n; ++k) {
    GIST_ASSIGN_OR_RETURN(
        from_start[k],
        router.Route(graph, grid, start_m, targets_m[k], options.route));
    ++result.routes_computed;
    if (from_start[k].ok())
      reachable.push_back(k);
    else
      result.unreachable.push_back(k);
  }
  if (reachable.empty()) {
    result.status = MultiStopStatus::kNoRoute;
    result.message = "no target can be reached: " + from_start[0].message;
    return result;
  }
  const int m = static_cast<int>(reachable.size());
  // Where a shopper stands at each target: the end of the route to it.
  std::vector<Eigen::Vector2d> stand(m);
  for (int i = 0; i < m; ++i) stand[i] = from_start[reachable[i]].path_m.back();
  std::vector<std::vector<double>> cost(m + 1, std::vector<double>(m + 1, 0.0));
  std::vector<std::vector<RouteResult>> legs(m + 1,
                                             std::vector<RouteResult>(m + 1));
  for (int i = 0; i < m; ++i) {
    cost[0][i + 1] = from_start[reachable[i]].length_m;
    legs[0][i + 1] = from_start[reachable[i]];
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      if (i == j) continue;
      GIST_ASSIGN_OR_RETURN(
          legs[i + 1][j + 1],
          router.Route(
              graph, grid, stand[i], targets_m[reachable[j]], options.route));
      ++result.routes_computed;
      // Both are reachable from the start, so a failure here is a stand
      // point the router rejects (an occupied projection cell): the pair is
      // priced out below rather than dropped.
      cost[i + 1][j + 1] =
          legs[i + 1][j + 1].ok() ? legs[i + 1][j + 1].length_m : kUnreached;
    }
    if (options.return_to_start) {
      GIST_ASSIGN_OR_RETURN(
          legs[i + 1][0],
          router.Route(graph, grid, stand[i], start_m, options.route));
      ++result.routes_computed;
      cost[i + 1][0] =
          legs[i + 1][0].ok() ? legs[i + 1][0].length_m : kUnreached;
    }
  }
  // An infinite pair would poison the DP; make it very expensive instead.
  double finite_max = 0.0;
  for (const auto& row : cost)
    for (double c : row)
      if (std::isfinite(c)) finite_max = std::max(finite_max, c);
  for (auto& row : cost)
    for (double& c : row)
      if (!std::isfinite(c)) c = 1e6 + 10 * finite_max;
  const VisitOrder visit = SolveVisitOrder(cost,
                                           options.exact_max_stops,
                                           options.max_two_opt_passes,
                                           options.return_to_start);
  result.exact = visit.exact;
  int at = 0;
  for (int s : visit.order) {
    result.order.push_back(reachable[s - 1]);
    result.legs.push_back(legs[at][s]);
    result.length_m += legs[at][s].length_m;
    at = s;
  }
  if (options.return_to_start) {
    result.legs.push_back(legs[at][0]);
    result.length_m += legs[at][0].length_m;
  }
  result.status = result.unreachable.empty() ? MultiStopStatus::kOk
                                             : MultiStopStatus::kPartial;
  result.message = StrFormat(
      "%d stops, %.1f m%s%s",
      m,
      result.length_m,
      result.exact ? " (optimal order)" : " (heuristic order)",
      result.unreachable.empty()
          ? ""
          : StrFormat(", %zu unreachable", result.unreachable.size()).c_str());
  return result;
}

nlohmann::json ToJson(const MultiStopResult& r) {
  nlohmann::json legs = nlohmann::json::array();
  for (const RouteResult& l : r.legs) legs.push_back(ToJson(l));
  return {{"status", MultiStopStatusName(r.status)},
          {"message", r.message},
          {"order", r.order},
          {"unreachable", r.unreachable},
          {"length_m", r.length_m},
          {"exact", r.exact},
          {"routes_computed", r.routes_computed},
          {"legs", legs}};
}

}  // namespace gist::routing
