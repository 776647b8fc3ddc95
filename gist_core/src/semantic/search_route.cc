#include "gist/semantic/search_route.h"

#include <cmath>
#include <optional>

namespace gist::semantic {
namespace {
// Equal-scoring hits routed to find the nearest (bounds the work).
constexpr int kMaxEqualHits = 16;
}  // namespace

Result<SearchRoute> RouteToTargets(SearchAnswer* answer,
                                   const topology::Graph& graph,
                                   const map::OccupancyGrid& grid,
                                   const Eigen::Vector2d& from_m,
                                   const routing::RouteOptions& options) {
  for (SearchTarget& t : answer->targets) {
    if (t.kind != TargetKind::kProduct) continue;
    auto walk = [&](const Eigen::Vector2d& p) -> std::optional<double> {
      auto r = routing::Route(graph, grid, from_m, p, options);
      if (!r || !r->ok()) return std::nullopt;
      return r->length_m;
    };
    auto reachable = [&](const Eigen::Vector2d& p) {
      return walk(p).has_value();
    };
    const SearchHit& was = answer->hits[t.hit];
    // The same product seen in several places (facings, a second shelf, an
    // end cap) scores the same each time: walk to the nearest.
    int best = -1;
    double best_m = 0;
    int tried = 0;
    for (size_t i = 0; i < answer->hits.size() && tried < kMaxEqualHits; ++i) {
      const SearchHit& h = answer->hits[i];
      if (h.hit_class != was.hit_class || h.ingredient != was.ingredient ||
          std::abs(h.score - was.score) > 1e-9)
        continue;
      ++tried;
      const std::optional<double> m = walk(h.position_m);
      if (m && (best < 0 || *m < best_m - 1e-9)) {
        best = static_cast<int>(i);
        best_m = *m;
      }
    }
    if (best >= 0) {
      if (best != t.hit) {
        t.hit = best;
        t.position_m = answer->hits[best].position_m;
        t.reason += " (the nearest of its equals)";
      }
      continue;
    }
    for (size_t i = 0; i < answer->hits.size(); ++i) {
      const SearchHit& h = answer->hits[i];
      if (static_cast<int>(i) == t.hit || h.hit_class != was.hit_class ||
          h.ingredient != was.ingredient || !reachable(h.position_m))
        continue;
      t.hit = static_cast<int>(i);
      t.position_m = h.position_m;
      t.reason =
          h.reason + " (the best hit, " + was.name + ", cannot be reached)";
      break;
    }
  }
  SearchRoute out;
  std::vector<Eigen::Vector2d> points;
  for (size_t i = 0; i < answer->targets.size(); ++i) {
    if (answer->targets[i].kind == TargetKind::kNone) continue;
    points.push_back(answer->targets[i].position_m);
    out.point_target.push_back(static_cast<int>(i));
  }
  if (points.empty()) return out;
  routing::MultiStopOptions mo;
  mo.route = options;
  GIST_ASSIGN_OR_RETURN(
      routing::MultiStopResult plan,
      routing::PlanMultiStop(graph, grid, from_m, points, mo));
  out.plan = std::move(plan);
  return out;
}

int DefaultStartNode(const topology::Graph& g) {
  std::vector<int> component(g.num_nodes(), -1);
  std::vector<double> length;
  std::vector<int> first;
  for (int n = 0; n < g.num_nodes(); ++n) {
    if (component[n] >= 0) continue;
    const int c = static_cast<int>(length.size());
    length.push_back(0.0);
    first.push_back(n);
    std::vector<int> stack = {n};
    component[n] = c;
    while (!stack.empty()) {
      const int at = stack.back();
      stack.pop_back();
      for (const auto& [edge, next] : g.neighbours(at)) {
        if (at < next) length[c] += g.edge(edge).length_m;
        if (component[next] < 0) {
          component[next] = c;
          stack.push_back(next);
        }
      }
    }
  }
  int best = -1;
  for (size_t c = 0; c < length.size(); ++c)
    if (length[c] > 0 && (best < 0 || length[c] > length[best]))
      best = static_cast<int>(c);
  return best < 0 ? -1 : first[best];
}

}  // namespace gist::semantic
