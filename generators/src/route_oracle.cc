#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <queue>
#include <tuple>

#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

// Distances compared as integer micrometres so ties are exact and the result
// cannot depend on floating-point summation order.
int64_t Micro(double m) { return static_cast<int64_t>(std::llround(m * 1e6)); }

}  // namespace

RouteOracle::RouteOracle(const scenes::Scene& scene, double turn_threshold_deg)
    : entrance_heading_(std::cos(scene.entrance.yaw_rad),
                        std::sin(scene.entrance.yaw_rad)),
      cos_threshold_(std::cos(turn_threshold_deg * M_PI / 180.0)) {
  std::map<int, int> index_of;
  for (const auto& n : scene.aisle_graph.nodes) {
    index_of[n.id] = static_cast<int>(nodes_.size());
    if (n.kind == "entrance") entrance_node_ = static_cast<int>(nodes_.size());
    nodes_.push_back(n.p_m);
  }
  for (const auto& e : scene.aisle_graph.edges) {
    edges_.emplace_back(index_of.at(e.a), index_of.at(e.b));
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  states_.assign(edges_.size() * 2, State{kInf, 0, -1});
  if (entrance_node_ < 0) return;

  // Adjacency: directed states leaving each node.
  std::vector<std::vector<int>> leaving(nodes_.size());
  for (size_t e = 0; e < edges_.size(); ++e) {
    leaving[edges_[e].first].push_back(static_cast<int>(2 * e));
    leaving[edges_[e].second].push_back(static_cast<int>(2 * e + 1));
  }
  auto from = [&](int s) {
    return s % 2 == 0 ? edges_[s / 2].first : edges_[s / 2].second;
  };
  auto to = [&](int s) {
    return s % 2 == 0 ? edges_[s / 2].second : edges_[s / 2].first;
  };
  auto dir = [&](int s) -> Eigen::Vector2d {
    Eigen::Vector2d d = nodes_[to(s)] - nodes_[from(s)];
    return d.norm() > 0 ? Eigen::Vector2d(d.normalized())
                        : Eigen::Vector2d::Zero();
  };
  auto turn = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.dot(b) < cos_threshold_ ? 1 : 0;
  };

  using Key = std::tuple<int64_t, int, int>;  // (µm, turns, state)
  std::priority_queue<Key, std::vector<Key>, std::greater<>> queue;
  std::vector<std::pair<int64_t, int>> best(states_.size(),
                                            {INT64_MAX, INT32_MAX});
  for (int s : leaving[entrance_node_]) {
    const double len = (nodes_[to(s)] - nodes_[from(s)]).norm();
    const std::pair<int64_t, int> key{Micro(len),
                                      turn(entrance_heading_, dir(s))};
    if (key < best[s]) {
      best[s] = key;
      states_[s] = State{len, key.second, -1};
      queue.emplace(key.first, key.second, s);
    }
  }
  while (!queue.empty()) {
    auto [d, t, s] = queue.top();
    queue.pop();
    if (std::pair{d, t} != best[s]) continue;
    const Eigen::Vector2d ds = dir(s);
    for (int n : leaving[to(s)]) {
      if (n / 2 == s / 2) continue;  // no U-turn along the same edge
      const double len = (nodes_[to(n)] - nodes_[from(n)]).norm();
      const double dist = states_[s].dist + len;
      const std::pair<int64_t, int> key{Micro(dist), t + turn(ds, dir(n))};
      if (key < best[n]) {
        best[n] = key;
        states_[n] = State{dist, key.second, s};
        queue.emplace(key.first, key.second, n);
      }
    }
  }
}

int RouteOracle::NearestEdge(const Eigen::Vector2d& p, double* t_out) const {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (size_t e = 0; e < edges_.size(); ++e) {
    const Eigen::Vector2d a = nodes_[edges_[e].first];
    const Eigen::Vector2d ab = nodes_[edges_[e].second] - a;
    const double len2 = ab.squaredNorm();
    const double t =
        len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (a + t * ab - p).squaredNorm();
    if (d2 < best_d2 - 1e-12) {
      best_d2 = d2;
      best = static_cast<int>(e);
      *t_out = t;
    }
  }
  return best;
}

GroundTruthRoute RouteOracle::RouteTo(const Eigen::Vector2d& goal_m) const {
  double t = 0;
  const int e = NearestEdge(goal_m, &t);
  if (e < 0 || entrance_node_ < 0) return {};
  return Finish(e, t);
}

GroundTruthRoute RouteOracle::Finish(int e, double t) const {
  const int a = edges_[e].first;
  const int b = edges_[e].second;
  const Eigen::Vector2d goal = nodes_[a] + t * (nodes_[b] - nodes_[a]);
  auto turn = [&](const Eigen::Vector2d& x, const Eigen::Vector2d& y) {
    return x.dot(y) < cos_threshold_ ? 1 : 0;
  };
  auto to = [&](int s) {
    return s % 2 == 0 ? edges_[s / 2].second : edges_[s / 2].first;
  };
  auto from = [&](int s) {
    return s % 2 == 0 ? edges_[s / 2].first : edges_[s / 2].second;
  };

  // Candidates: arrive at `a` (or b) by any state, then walk along the edge to
  // the goal.
  struct Candidate {
    int64_t dist_um;
    int turns;
    int state;  // -1: start at the entrance node
    double dist;
  };
  std::vector<Candidate> candidates;
  for (int end : {a, b}) {
    const double along = (goal - nodes_[end]).norm();
    Eigen::Vector2d d = goal - nodes_[end];
    const bool moves = d.norm() > 1e-9;
    if (moves) d.normalize();
    if (end == entrance_node_) {
      const int tr = moves ? turn(entrance_heading_, d) : 0;
      candidates.push_back({Micro(along), tr, -1, along});
    }
    for (size_t s = 0; s < states_.size(); ++s) {
      if (to(static_cast<int>(s)) != end || !std::isfinite(states_[s].dist))
        continue;
      // Arriving along this very edge from the other end and walking back is
      // not a route.
      if (static_cast<int>(s) / 2 == e && moves) continue;
      Eigen::Vector2d in = nodes_[end] - nodes_[from(static_cast<int>(s))];
      in.normalize();
      const int tr = moves ? turn(in, d) : 0;
      const double dist = states_[s].dist + along;
      candidates.push_back(
          {Micro(dist), states_[s].turns + tr, static_cast<int>(s), dist});
    }
  }
  if (candidates.empty()) return {};
  const Candidate& c =
      *std::min_element(candidates.begin(),
                        candidates.end(),
                        [](const Candidate& x, const Candidate& y) {
                          return std::tie(x.dist_um, x.turns, x.state) <
                                 std::tie(y.dist_um, y.turns, y.state);
                        });
  GroundTruthRoute route;
  route.reachable = true;
  route.length_m = c.dist;
  route.turns = c.turns;
  std::vector<Eigen::Vector2d> reversed{goal};
  for (int s = c.state; s >= 0; s = states_[s].prev) {
    reversed.push_back(nodes_[to(s)]);
    if (states_[s].prev < 0) reversed.push_back(nodes_[from(s)]);
  }
  if (c.state < 0) reversed.push_back(nodes_[entrance_node_]);
  route.polyline_m.assign(reversed.rbegin(), reversed.rend());
  // Drop a zero-length last hop (goal exactly on a node).
  if (route.polyline_m.size() >= 2 &&
      (route.polyline_m.back() - route.polyline_m[route.polyline_m.size() - 2])
              .norm() < 1e-9) {
    route.polyline_m.pop_back();
  }
  return route;
}

}  // namespace gist::generators
