#include "gist/routing/route.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "gist/common/random.h"

namespace gist::routing {
namespace {

using Eigen::Vector2d;
using topology::Graph;
using topology::NodeKind;

constexpr double kInf = std::numeric_limits<double>::infinity();

// A free grid covering [-1, 21] x [-1, 18], the random graphs' area.
map::OccupancyGrid FreeGrid() {
  return map::OccupancyGrid(220, 190, 0.1, {-1.0, -1.0}, map::Cell::kFree);
}

// Random points in 20 x 17 m; each joins its nearest earlier point (a
// spanning tree, so connected), and half of them also their second nearest.
Graph RandomConnectedGraph(uint64_t seed, int n) {
  Rng rng(seed);
  Graph g;
  for (int i = 0; i < n; ++i) {
    g.AddNode({rng.Uniform(0, 20), rng.Uniform(0, 17)}, NodeKind::kJunction);
  }
  for (int i = 1; i < n; ++i) {
    int best = -1;
    int second = -1;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double d = (g.node(i).position_m - g.node(j).position_m).norm();
      if (best < 0 ||
          d < (g.node(i).position_m - g.node(best).position_m).norm()) {
        second = best;
        best = j;
      } else if (second < 0 ||
                 d < (g.node(i).position_m - g.node(second).position_m)
                         .norm()) {
        second = j;
      }
    }
    int earlier = 0;
    for (int j = 1; j < i; ++j) {
      if ((g.node(i).position_m - g.node(j).position_m).norm() <
          (g.node(i).position_m - g.node(earlier).position_m).norm()) {
        earlier = j;
      }
    }
    g.AddEdge(i, earlier);
    if (rng.Bernoulli(0.5) && second >= 0 && second != earlier) {
      g.AddEdge(i, second);
    }
  }
  return g;
}

// A 2 m lattice of aisles with a third of its edges missing (often
// disconnected): many collinear runs and exact right angles.
Graph RandomLattice(uint64_t seed) {
  Rng rng(seed);
  Graph g;
  constexpr int kCols = 10;
  constexpr int kRows = 8;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      g.AddNode({1.0 + 2.0 * c, 1.0 + 2.0 * r}, NodeKind::kJunction);
    }
  }
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const int id = r * kCols + c;
      if (c + 1 < kCols && rng.Bernoulli(0.65)) g.AddEdge(id, id + 1);
      if (r + 1 < kRows && rng.Bernoulli(0.65)) g.AddEdge(id, id + kCols);
    }
  }
  return g;
}

// Query points: mostly uniform, some exactly at a node, some at a node plus
// a perpendicular-ish offset.
Vector2d RandomQuery(const Graph& g, Rng& rng) {
  const double kind = rng.Uniform();
  const Vector2d node =
      g.node(static_cast<int>(rng.UniformInt(0, g.num_nodes() - 1))).position_m;
  if (kind < 0.1) return node;
  if (kind < 0.2) return node + Vector2d(rng.Uniform(-0.5, 0.5), 0.0);
  return {rng.Uniform(0, 20), rng.Uniform(0, 17)};
}

double Dijkstra(const Graph& g, int source, int target) {
  std::vector<double> dist(g.num_nodes(), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  dist[source] = 0;
  queue.push({0.0, source});
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > dist[u]) continue;
    for (const auto& [edge, next] : g.neighbours(u)) {
      const double nd = d + g.edge(edge).length_m;
      if (nd < dist[next]) {
        dist[next] = nd;
        queue.push({nd, next});
      }
    }
  }
  return dist[target];
}

// The reference: a copy of the graph with the two virtual nodes spliced in
// as real nodes, and a plain Dijkstra between them.
double DijkstraWithVirtualNodes(const Graph& g,
                                const EdgeBinding& s,
                                const EdgeBinding& t) {
  Graph aug;
  for (const auto& n : g.nodes()) aug.AddNode(n.position_m, n.kind);
  for (const auto& e : g.edges()) aug.AddEdge(e.a, e.b);
  const int vs = aug.AddNode(s.projection_m, NodeKind::kTurn);
  const int vt = aug.AddNode(t.projection_m, NodeKind::kTurn);
  aug.AddEdge(vs, g.edge(s.edge_id).a);
  aug.AddEdge(vs, g.edge(s.edge_id).b);
  aug.AddEdge(vt, g.edge(t.edge_id).a);
  aug.AddEdge(vt, g.edge(t.edge_id).b);
  if (s.edge_id == t.edge_id) aug.AddEdge(vs, vt);
  return Dijkstra(aug, vs, vt);
}

// Distance from p to segment ab, written independently of the library.
double SegmentDistance(const Vector2d& p,
                       const Vector2d& a,
                       const Vector2d& b) {
  const Vector2d ab = b - a;
  double best = std::min((p - a).norm(), (p - b).norm());
  const double len = ab.norm();
  if (len > 0) {
    const double along = (p - a).dot(ab) / len;
    if (along > 0 && along < len) {
      best = std::min(
          best, std::abs((ab.x() * (p - a).y() - ab.y() * (p - a).x()) / len));
    }
  }
  return best;
}

bool OnSomeEdgeTogether(const Graph& g, const Vector2d& p, const Vector2d& q) {
  for (const auto& e : g.edges()) {
    const Vector2d& a = g.node(e.a).position_m;
    const Vector2d& b = g.node(e.b).position_m;
    if (SegmentDistance(p, a, b) < 1e-9 && SegmentDistance(q, a, b) < 1e-9) {
      return true;
    }
  }
  return false;
}

std::vector<Graph> PropertyGraphs() {
  std::vector<Graph> graphs;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    graphs.push_back(
        RandomConnectedGraph(seed, 60 + 20 * static_cast<int>(seed)));
    graphs.push_back(RandomLattice(seed));
  }
  return graphs;
}

// ---------------------------------------------------------------------------
// Binding

TEST(Binding, ProjectionIsPerpendicularOrAtAClampedEnd) {
  const Graph g = RandomConnectedGraph(7, 80);
  Rng rng(11);
  for (int i = 0; i < 2000; ++i) {
    const Vector2d p(rng.Uniform(-1, 21), rng.Uniform(-1, 18));
    const int e = static_cast<int>(rng.UniformInt(0, g.num_edges() - 1));
    const EdgeBinding b = ProjectOntoEdge(g, e, p);
    const Vector2d a = g.node(g.edge(e).a).position_m;
    const Vector2d ab = g.node(g.edge(e).b).position_m - a;
    const double along = (p - b.projection_m).dot(ab.normalized());
    ASSERT_GE(b.t, 0.0);
    ASSERT_LE(b.t, 1.0);
    if (b.t > 0.0 && b.t < 1.0) {
      EXPECT_NEAR(along, 0.0, 1e-9);  // perpendicular
    } else if (b.t == 0.0) {
      EXPECT_LE(along, 1e-9);  // beyond a, projected onto a
      EXPECT_NEAR((b.projection_m - a).norm(), 0.0, 1e-12);
    } else {
      EXPECT_GE(along, -1e-9);  // beyond b
      EXPECT_NEAR((b.projection_m - a - ab).norm(), 0.0, 1e-12);
    }
    EXPECT_NEAR(b.distance_m, (p - b.projection_m).norm(), 1e-12);
  }
}

TEST(Binding, NearestEdgeMatchesABruteForceDistance) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Graph g = RandomConnectedGraph(seed, 100);
    Rng rng(seed + 100);
    for (int i = 0; i < 300; ++i) {
      const Vector2d p(rng.Uniform(-1, 21), rng.Uniform(-1, 18));
      double best = kInf;
      for (const auto& e : g.edges()) {
        best = std::min(
            best,
            SegmentDistance(p, g.node(e.a).position_m, g.node(e.b).position_m));
      }
      const auto b = BindToGraph(g, p);
      ASSERT_TRUE(b.has_value());
      EXPECT_NEAR(b->distance_m, best, 1e-9);
    }
  }
}

TEST(Binding, SideIsLeftForAPositiveCrossProduct) {
  Graph g;
  g.AddNode({0, 0}, NodeKind::kEndpoint);
  g.AddNode({4, 0}, NodeKind::kEndpoint);
  g.AddEdge(0, 1);  // pointing +x: left is +y in the map frame
  EXPECT_EQ(BindToGraph(g, {2, 1})->side, Side::kLeft);
  EXPECT_EQ(BindToGraph(g, {2, -1})->side, Side::kRight);
  EXPECT_EQ(BindToGraph(g, {2, 0})->side, Side::kOn);
  const auto beyond = BindToGraph(g, {6, 0});  // on the line past b
  EXPECT_EQ(beyond->side, Side::kOn);
  EXPECT_DOUBLE_EQ(beyond->t, 1.0);
  EXPECT_DOUBLE_EQ(beyond->distance_m, 2.0);
  const auto past_left = BindToGraph(g, {6, 1});
  EXPECT_EQ(past_left->side, Side::kLeft);
  EXPECT_DOUBLE_EQ(past_left->t, 1.0);
  const auto mid = BindToGraph(g, {1, 3});
  EXPECT_DOUBLE_EQ(mid->t, 0.25);
  EXPECT_EQ(mid->projection_m, Vector2d(1, 0));
  EXPECT_DOUBLE_EQ(mid->distance_m, 3.0);
}

TEST(Binding, NothingToBindWithoutEdges) {
  Graph g;
  EXPECT_FALSE(BindToGraph(g, {0, 0}).has_value());
  g.AddNode({1, 1}, NodeKind::kEndpoint);
  EXPECT_FALSE(BindToGraph(g, {0, 0}).has_value());
}

TEST(Binding, ZeroLengthEdgeProjectsOntoItsNode) {
  Graph g;
  g.AddNode({1, 1}, NodeKind::kJunction);
  g.AddNode({1, 1}, NodeKind::kJunction);
  g.AddEdge(0, 1);
  const auto b = BindToGraph(g, {4, 5});
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->t, 0.0);
  EXPECT_EQ(b->side, Side::kOn);
  EXPECT_DOUBLE_EQ(b->distance_m, 5.0);
}

TEST(Binding, EqualDistancesGoToTheLowestEdgeId) {
  Graph g;
  g.AddNode({0, 1}, NodeKind::kEndpoint);
  g.AddNode({4, 1}, NodeKind::kEndpoint);
  g.AddNode({0, -1}, NodeKind::kEndpoint);
  g.AddNode({4, -1}, NodeKind::kEndpoint);
  g.AddEdge(2, 3);
  g.AddEdge(0, 1);
  EXPECT_EQ(BindToGraph(g, {2, 0})->edge_id, 0);
}

// ---------------------------------------------------------------------------
// Route properties on random graphs (fixed seeds)

TEST(Route, LengthEqualsDijkstraWithTheSameVirtualNodes) {
  const map::OccupancyGrid grid = FreeGrid();
  Router router;
  int routed = 0;
  int unreachable = 0;
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_edges()));
    for (int i = 0; i < 150; ++i) {
      const Vector2d from = RandomQuery(g, rng);
      const Vector2d to = RandomQuery(g, rng);
      auto r = router.Route(g, grid, from, to);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      ASSERT_TRUE(r->start_binding && r->goal_binding);
      const double ref =
          DijkstraWithVirtualNodes(g, *r->start_binding, *r->goal_binding);
      if (ref == kInf) {
        EXPECT_EQ(r->status, RouteStatus::kNoPath) << r->message;
        ++unreachable;
        continue;
      }
      ASSERT_EQ(r->status, RouteStatus::kOk) << r->message;
      EXPECT_NEAR(r->graph_length_m, ref, 1e-9);
      EXPECT_NEAR(r->length_m, ref + r->start_binding->distance_m, 1e-9);
      EXPECT_NEAR(r->reach_distance_m, r->goal_binding->distance_m, 1e-12);
      ++routed;
    }
  }
  EXPECT_GT(routed, 900);
  EXPECT_GT(unreachable, 0);  // the lattices do disconnect now and then
}

TEST(Route, SnappingLengthEqualsDijkstraBetweenTheNearestNodes) {
  const map::OccupancyGrid grid = FreeGrid();
  RouteOptions snap;
  snap.use_virtual_nodes = false;
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_nodes()));
    for (int i = 0; i < 60; ++i) {
      const Vector2d from = RandomQuery(g, rng);
      const Vector2d to = RandomQuery(g, rng);
      auto r = Route(g, grid, from, to, snap);
      ASSERT_TRUE(r.has_value());
      if (r->status == RouteStatus::kNoPath) continue;
      ASSERT_TRUE(r->ok()) << r->message;
      ASSERT_FALSE(r->node_ids.empty());
      // The nearest connected node, by brute force.
      double nearest_to = kInf;
      for (const auto& n : g.nodes()) {
        if (g.neighbours(n.id).empty()) continue;
        nearest_to = std::min(nearest_to, (n.position_m - to).norm());
      }
      EXPECT_NEAR(r->reach_distance_m, nearest_to, 1e-12);
      EXPECT_NEAR(r->graph_length_m,
                  Dijkstra(g, r->node_ids.front(), r->node_ids.back()),
                  1e-9);
      for (size_t k = 1; k < r->node_ids.size(); ++k) {
        bool adjacent = false;
        for (const auto& [edge, next] : g.neighbours(r->node_ids[k - 1])) {
          adjacent |= next == r->node_ids[k];
        }
        EXPECT_TRUE(adjacent);
      }
    }
  }
}

TEST(Route, PolylineRunsAlongEdgesFromStartProjectionToGoalProjection) {
  const map::OccupancyGrid grid = FreeGrid();
  Router router;
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_nodes()) + 5);
    for (int i = 0; i < 60; ++i) {
      const Vector2d from = RandomQuery(g, rng);
      const Vector2d to = RandomQuery(g, rng);
      auto r = router.Route(g, grid, from, to);
      ASSERT_TRUE(r.has_value());
      if (!r->ok()) continue;
      const auto& p = r->path_m;
      ASSERT_FALSE(p.empty());
      EXPECT_EQ(p.front(), from);
      // The graph part starts at the start's projection (index 1, or 0 when
      // the start is on the graph) and ends at the goal's projection.
      const size_t join = r->start_binding->distance_m > 1e-9 ? 1 : 0;
      ASSERT_LT(join, p.size());
      EXPECT_NEAR((p[join] - r->start_binding->projection_m).norm(), 0, 1e-9);
      EXPECT_NEAR((p.back() - r->goal_binding->projection_m).norm(), 0, 1e-9);
      for (size_t k = join + 1; k < p.size(); ++k) {
        EXPECT_GT((p[k] - p[k - 1]).norm(), 1e-9) << "duplicate point " << k;
        EXPECT_TRUE(OnSomeEdgeTogether(g, p[k - 1], p[k]))
            << "leg " << k << " leaves the graph";
      }
      for (int id : r->node_ids) {
        bool listed = false;
        for (const Vector2d& q : p) {
          listed |= (q - g.node(id).position_m).norm() < 1e-9;
        }
        EXPECT_TRUE(listed);
      }
    }
  }
}

TEST(Route, SegmentsTileThePathAndEveryTurnExceedsTheThreshold) {
  const map::OccupancyGrid grid = FreeGrid();
  Router router;
  for (double threshold : {30.0, 45.0}) {
    RouteOptions options;
    options.turn_threshold_deg = threshold;
    for (const Graph& g : PropertyGraphs()) {
      Rng rng(static_cast<uint64_t>(g.num_edges()) + 9);
      for (int i = 0; i < 60; ++i) {
        auto r = router.Route(
            g, grid, RandomQuery(g, rng), RandomQuery(g, rng), options);
        ASSERT_TRUE(r.has_value());
        if (!r->ok()) continue;
        double sum = 0;
        for (size_t k = 0; k < r->segments.size(); ++k) {
          const RouteSegment& s = r->segments[k];
          sum += s.length_m;
          EXPECT_GE(s.length_m + 1e-9, (s.end_m - s.start_m).norm());
          EXPECT_EQ(s.start_m, r->path_m[s.first_point]);
          EXPECT_EQ(s.end_m, r->path_m[s.last_point]);
          if (k == 0) {
            EXPECT_EQ(s.turn, Turn::kStart);
            EXPECT_EQ(s.first_point, 0);
          } else {
            EXPECT_NE(s.turn, Turn::kStart);
            EXPECT_GT(std::abs(s.turn_angle_deg), threshold);
            EXPECT_EQ(s.first_point, r->segments[k - 1].last_point);
          }
          if (r->segments.size() > 1) {
            EXPECT_GE(s.length_m, options.min_segment_length_m);
          }
        }
        EXPECT_NEAR(sum, r->length_m, 1e-9);
        if (!r->segments.empty()) {
          EXPECT_EQ(r->segments.back().last_point,
                    static_cast<int>(r->path_m.size()) - 1);
        }
        EXPECT_EQ(
            r->turn_count,
            r->segments.empty() ? 0 : static_cast<int>(r->segments.size()) - 1);
      }
    }
  }
}

TEST(Route, VirtualNodesReachNoFartherThanSnappingToNodes) {
  const map::OccupancyGrid grid = FreeGrid();
  RouteOptions snap;
  snap.use_virtual_nodes = false;
  double virtual_sum = 0;
  double snap_sum = 0;
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_nodes()) + 3);
    for (int i = 0; i < 60; ++i) {
      const Vector2d from = RandomQuery(g, rng);
      const Vector2d to = RandomQuery(g, rng);
      auto v = Route(g, grid, from, to);
      auto s = Route(g, grid, from, to, snap);
      ASSERT_TRUE(v.has_value() && s.has_value());
      if (!v->ok() || !s->ok()) continue;
      EXPECT_LE(v->reach_distance_m, s->reach_distance_m + 1e-12);
      virtual_sum += v->reach_distance_m;
      snap_sum += s->reach_distance_m;
    }
  }
  EXPECT_LT(virtual_sum, snap_sum);
}

TEST(Route, GoalSideIsTheGoalEdgeSideSeenInTheDirectionOfTravel) {
  const map::OccupancyGrid grid = FreeGrid();
  Router router;
  int checked = 0;
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_edges()) + 23);
    for (int i = 0; i < 100; ++i) {
      auto r = router.Route(g, grid, RandomQuery(g, rng), RandomQuery(g, rng));
      ASSERT_TRUE(r.has_value());
      if (!r->ok() || r->path_m.size() < 2) continue;
      const EdgeBinding& b = *r->goal_binding;
      // Only a perpendicular binding with a real offset has a side.
      if (b.t <= 0.0 || b.t >= 1.0 || b.distance_m < 0.2) continue;
      const auto& e = g.edge(b.edge_id);
      const Vector2d along = g.node(e.b).position_m - g.node(e.a).position_m;
      const Vector2d travel =
          r->path_m.back() - r->path_m[r->path_m.size() - 2];
      ASSERT_NEAR(
          std::abs(travel.normalized().dot(along.normalized())), 1.0, 1e-9)
          << "the last leg runs along the goal's edge";
      const bool with_edge = travel.dot(along) > 0;
      const GoalSide expected = (b.side == Side::kLeft) == with_edge
                                    ? GoalSide::kLeft
                                    : GoalSide::kRight;
      EXPECT_EQ(r->goal_side, expected);
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

TEST(Router, ReusedScratchGivesTheSameRoutesAsFreshOnes) {
  const map::OccupancyGrid grid = FreeGrid();
  Router router;  // shared across graphs of different sizes
  for (const Graph& g : PropertyGraphs()) {
    Rng rng(static_cast<uint64_t>(g.num_nodes()) + 17);
    for (int i = 0; i < 30; ++i) {
      const Vector2d from = RandomQuery(g, rng);
      const Vector2d to = RandomQuery(g, rng);
      auto reused = router.Route(g, grid, from, to);
      auto fresh = Route(g, grid, from, to);
      ASSERT_TRUE(reused.has_value() && fresh.has_value());
      EXPECT_EQ(reused->status, fresh->status);
      EXPECT_EQ(reused->path_m, fresh->path_m);
      EXPECT_EQ(reused->node_ids, fresh->node_ids);
    }
  }
}

// ---------------------------------------------------------------------------
// Route geometry on small hand-made graphs

// An L-shaped corridor (0,0)–(5,0)–(5,4) plus a spur (5,0)–(9,0).
Graph LGraph() {
  Graph g;
  g.AddNode({0, 0}, NodeKind::kEndpoint);  // 0
  g.AddNode({5, 0}, NodeKind::kJunction);  // 1
  g.AddNode({5, 4}, NodeKind::kEndpoint);  // 2
  g.AddNode({9, 0}, NodeKind::kEndpoint);  // 3
  g.AddEdge(0, 1);
  g.AddEdge(1, 2);
  g.AddEdge(1, 3);
  return g;
}

TEST(Route, SameEdgeStartAndGoalWalkStraightAlongIt) {
  const Graph g = LGraph();
  const map::OccupancyGrid grid = FreeGrid();
  for (bool forward : {true, false}) {
    const Vector2d from = forward ? Vector2d(1, 0.5) : Vector2d(4, 0.5);
    const Vector2d to = forward ? Vector2d(4, -0.6) : Vector2d(1, -0.6);
    auto r = Route(g, grid, from, to);
    ASSERT_TRUE(r.has_value());
    ASSERT_TRUE(r->ok()) << r->message;
    EXPECT_EQ(r->start_binding->edge_id, r->goal_binding->edge_id);
    ASSERT_EQ(r->path_m.size(), 3u);
    EXPECT_EQ(r->path_m[1], Vector2d(from.x(), 0));
    EXPECT_EQ(r->path_m[2], Vector2d(to.x(), 0));
    EXPECT_TRUE(r->node_ids.empty());  // never reaches a graph node
    EXPECT_NEAR(r->graph_length_m, 3.0, 1e-12);
    EXPECT_NEAR(r->length_m, 3.5, 1e-12);
    EXPECT_NEAR(r->reach_distance_m, 0.6, 1e-12);
    ASSERT_EQ(r->segments.size(), 1u);  // the 0.5 m step is absorbed
    // Walking +x the goal (−y) is on the right; walking −x it is on the left.
    EXPECT_EQ(r->goal_side, forward ? GoalSide::kRight : GoalSide::kLeft);
  }
}

TEST(Route, ProjectionExactlyOnANodeAddsNoZeroLengthLeg) {
  const Graph g = LGraph();
  auto r = Route(g, FreeGrid(), {5, 0}, {5, 3});  // start is node 1
  ASSERT_TRUE(r.has_value() && r->ok());
  EXPECT_EQ(r->start_binding->distance_m, 0.0);
  ASSERT_EQ(r->path_m.size(), 2u);
  EXPECT_EQ(r->path_m[0], Vector2d(5, 0));
  EXPECT_EQ(r->path_m[1], Vector2d(5, 3));
  EXPECT_EQ(r->node_ids, std::vector<int>{1});
  EXPECT_NEAR(r->length_m, 3.0, 1e-12);
  EXPECT_EQ(r->goal_side, GoalSide::kAhead);  // on the path itself
}

TEST(Route, GoalBeyondADeadEndProjectsOntoTheEnd) {
  const Graph g = LGraph();
  auto r = Route(g, FreeGrid(), {1, 0}, {5, 5});  // past node 2
  ASSERT_TRUE(r.has_value() && r->ok());
  EXPECT_EQ(r->path_m.back(), Vector2d(5, 4));
  EXPECT_NEAR(r->reach_distance_m, 1.0, 1e-12);
  EXPECT_EQ(r->goal_side, GoalSide::kAhead);
}

TEST(Route, StartEqualToGoalIsAZeroLengthRoute) {
  const Graph g = LGraph();
  auto r = Route(g, FreeGrid(), {2, 0}, {2, 0});
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->ok()) << r->message;
  EXPECT_EQ(r->path_m.size(), 1u);
  EXPECT_EQ(r->length_m, 0.0);
  EXPECT_TRUE(r->segments.empty());
  EXPECT_EQ(r->turn_count, 0);
  EXPECT_EQ(r->goal_side, GoalSide::kUndefined);
}

TEST(Route, LCorridorIsOneLeftTurnWithTheGoalOnItsSide) {
  const Graph g = LGraph();
  // Goal 0.5 m right of the vertical corridor (x = 5.5 is right when walking
  // +y), start on the horizontal one.
  auto r = Route(g, FreeGrid(), {0.5, 0}, {5.5, 3});
  ASSERT_TRUE(r.has_value() && r->ok());
  ASSERT_EQ(r->segments.size(), 2u);
  EXPECT_EQ(r->turn_count, 1);
  EXPECT_EQ(r->segments[1].turn, Turn::kLeft);
  EXPECT_NEAR(r->segments[1].turn_angle_deg, 90.0, 1e-9);
  EXPECT_NEAR(r->segments[0].length_m, 4.5, 1e-12);
  EXPECT_NEAR(r->segments[1].length_m, 3.0, 1e-12);
  EXPECT_EQ(r->goal_side, GoalSide::kRight);
  EXPECT_EQ(r->goal_binding->side, Side::kRight);  // edge 1→2 points +y too
  EXPECT_EQ(FormatRoute(*r),
            "1. walk 4.5 m\n"
            "2. turn left, walk 3.0 m\n"
            "The goal is on your right, 0.5 m away.\n");
}

TEST(Route, GoalSideIsTakenOnTheLastLegEvenWhenItIsAbsorbed) {
  // Down an aisle (−y), then 0.7 m round the corner (+x) to a product north
  // of the corridor: the short last leg joins the first segment, whose chord
  // points nearly south, but on arrival the user walks +x, product on the
  // left.
  Graph g;
  g.AddNode({0, 6}, NodeKind::kEndpoint);
  g.AddNode({0, 0}, NodeKind::kTurn);
  g.AddNode({3, 0}, NodeKind::kEndpoint);
  g.AddEdge(0, 1);
  g.AddEdge(1, 2);
  auto r = Route(g, FreeGrid(), {0, 6}, {0.7, 0.6});
  ASSERT_TRUE(r.has_value() && r->ok());
  EXPECT_NEAR((r->path_m.back() - Vector2d(0.7, 0)).norm(), 0.0, 1e-12);
  ASSERT_EQ(r->segments.size(), 1u);
  EXPECT_EQ(r->goal_side, GoalSide::kLeft);
}

TEST(Route, SnappingIsTheAblationThatStopsAtNodes) {
  const Graph g = LGraph();
  RouteOptions snap;
  snap.use_virtual_nodes = false;
  auto r = Route(g, FreeGrid(), {0.5, 0.3}, {5.5, 3}, snap);
  ASSERT_TRUE(r.has_value() && r->ok());
  EXPECT_EQ(r->node_ids, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(r->path_m.back(), Vector2d(5, 4));
  EXPECT_NEAR(r->reach_distance_m, std::hypot(0.5, 1.0), 1e-12);
  EXPECT_EQ(r->goal_side, GoalSide::kBehind);  // past it, to the right
}

// ---------------------------------------------------------------------------
// Segment chunking

TEST(ChunkSegments, CollinearRunsMergeIntoOneSegment) {
  const RouteOptions o;
  const std::vector<Vector2d> straight = {
      {0, 0}, {1, 0}, {2.5, 0}, {4, 0}, {7, 0}};
  auto s = ChunkSegments(straight, o);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR(s[0].length_m, 7.0, 1e-12);
  EXPECT_NEAR(s[0].heading_deg, 0.0, 1e-12);
  // Bends of 20° either way stay one forward segment.
  const std::vector<Vector2d> wobbly = {
      {0, 0}, {3, 0}, {3 + 3 * std::cos(0.35), 3 * std::sin(0.35)}, {9, 1}};
  EXPECT_EQ(ChunkSegments(wobbly, o).size(), 1u);
}

TEST(ChunkSegments, TurnsAreSignedLeftPositive) {
  RouteOptions o;
  o.min_segment_length_m = 0;
  const std::vector<Vector2d> zig = {{0, 0}, {4, 0}, {4, -3}, {8, -3}};
  auto s = ChunkSegments(zig, o);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[1].turn, Turn::kRight);
  EXPECT_NEAR(s[1].turn_angle_deg, -90.0, 1e-9);
  EXPECT_EQ(s[2].turn, Turn::kLeft);
  EXPECT_NEAR(s[2].turn_angle_deg, 90.0, 1e-9);
  EXPECT_NEAR(s[1].heading_deg, -90.0, 1e-9);
}

TEST(ChunkSegments, ReversalIsTurnAround) {
  const RouteOptions o;
  auto s = ChunkSegments({{0, 0}, {4, 0}, {1, 0.1}}, o);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].turn, Turn::kAround);
  EXPECT_GT(std::abs(s[1].turn_angle_deg), 150.0);
}

TEST(ChunkSegments, ShortJogIsAbsorbedUnlessTheMinimumIsZero) {
  const std::vector<Vector2d> jog = {{0, 0}, {5, 0}, {5, 0.3}, {10, 0.3}};
  RouteOptions o;
  auto merged = ChunkSegments(jog, o);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(merged[0].length_m, 10.3, 1e-12);
  o.min_segment_length_m = 0;
  auto kept = ChunkSegments(jog, o);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_EQ(kept[1].turn, Turn::kLeft);
  EXPECT_EQ(kept[2].turn, Turn::kRight);
}

TEST(ChunkSegments, JogIntoTheNextAisleStaysTwoTurns) {
  // 2 m along the cross aisle between two aisles: above the 1 m minimum.
  const std::vector<Vector2d> path = {{0, 0}, {0, 6}, {2, 6}, {2, 10}};
  auto s = ChunkSegments(path, RouteOptions{});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[1].turn, Turn::kRight);
  EXPECT_EQ(s[2].turn, Turn::kLeft);
}

TEST(ChunkSegments, SlowDriftStillEndsASegment) {
  // Legs of 2 m turning 22° each (under the threshold one by one): 88° in
  // all, which must not read as one straight walk.
  std::vector<Vector2d> path = {{0, 0}};
  for (int k = 0; k < 5; ++k) {
    const double a = k * 22.0 * std::numbers::pi / 180.0;
    path.push_back(path.back() + 2.0 * Vector2d(std::cos(a), std::sin(a)));
  }
  auto s = ChunkSegments(path, RouteOptions{});
  ASSERT_GE(s.size(), 2u);
  double turned = 0;
  for (size_t k = 1; k < s.size(); ++k) {
    EXPECT_EQ(s[k].turn, Turn::kLeft);
    turned += s[k].turn_angle_deg;
  }
  EXPECT_GT(turned, 60.0);
}

TEST(ChunkSegments, ZeroLengthLegsAreIgnored) {
  const std::vector<Vector2d> path = {
      {0, 0}, {0, 0}, {3, 0}, {3, 0}, {3, 0}, {3, 4}, {3, 4}};
  auto s = ChunkSegments(path, RouteOptions{});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0].length_m + s[1].length_m, 7.0, 1e-12);
  EXPECT_EQ(s[0].first_point, 0);
  EXPECT_EQ(s[1].last_point, 6);
  EXPECT_TRUE(ChunkSegments({{1, 1}, {1, 1}}, RouteOptions{}).empty());
  EXPECT_TRUE(ChunkSegments({}, RouteOptions{}).empty());
}

// ---------------------------------------------------------------------------
// Outcomes and errors

TEST(RouteOutcome, EmptyGraph) {
  const map::OccupancyGrid grid = FreeGrid();
  Graph g;
  auto r = Route(g, grid, {1, 1}, {2, 2});
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, RouteStatus::kEmptyGraph);
  EXPECT_FALSE(r->ok());
  g.AddNode({1, 1}, NodeKind::kEndpoint);  // nodes without edges: still empty
  EXPECT_EQ(Route(g, grid, {1, 1}, {2, 2})->status, RouteStatus::kEmptyGraph);
}

TEST(RouteOutcome, StartOrGoalOutsideTheMap) {
  const Graph g = LGraph();
  const map::OccupancyGrid grid = FreeGrid();
  auto start = Route(g, grid, {-5, 0}, {2, 0});
  ASSERT_TRUE(start.has_value());
  EXPECT_EQ(start->status, RouteStatus::kStartOutsideMap);
  EXPECT_NE(start->message.find("(-5.00, 0.00)"), std::string::npos)
      << start->message;
  auto goal = Route(g, grid, {2, 0}, {2, 30});
  EXPECT_EQ(goal->status, RouteStatus::kGoalOutsideMap);
  auto far = Route(g, grid, {1e12, -1e15}, {2, 0});  // no int overflow
  EXPECT_EQ(far->status, RouteStatus::kStartOutsideMap);
}

TEST(RouteOutcome, StartInAnObstacleButGoalOnAShelfIsFine) {
  const Graph g = LGraph();
  map::OccupancyGrid grid = FreeGrid();
  grid.FillBox({1.5, 1.0}, {3.5, 2.0}, map::Cell::kOccupied);  // a shelf
  // 0.5 m from the shelf's nearest face: beyond a 0.4 m snap radius.
  RouteOptions strict;
  strict.start_snap_radius_m = 0.4;
  auto start = Route(g, grid, {2.5, 1.5}, {8, 0}, strict);
  ASSERT_TRUE(start.has_value());
  EXPECT_EQ(start->status, RouteStatus::kStartInObstacle);
  EXPECT_NE(start->message.find("occupied"), std::string::npos);
  EXPECT_NE(start->message.find("within 0.40 m"), std::string::npos)
      << start->message;
  auto goal = Route(g, grid, {8, 0}, {2.5, 1.5});
  ASSERT_TRUE(goal.has_value());
  EXPECT_EQ(goal->status, RouteStatus::kOk) << goal->message;
  EXPECT_EQ(goal->goal_side, GoalSide::kRight);  // walking −x, +y is right
}

TEST(RouteOutcome, StartInASmearedWallMovesToTheNearestFreeCell) {
  const Graph g = LGraph();
  map::OccupancyGrid grid = FreeGrid();
  // A wall smeared 0.4 m into the aisle below the x axis; the start is 0.25 m
  // inside it. The nearest free cell is above it (rows at y >= 0.0), not the
  // unknown cells further down.
  grid.FillBox({-1.0, -0.4}, {10.0, 0.0}, map::Cell::kOccupied);
  grid.FillBox({-1.0, -1.0}, {10.0, -0.4}, map::Cell::kUnknown);
  auto r = Route(g, grid, {1.02, -0.25}, {8, 0});
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->status, RouteStatus::kOk) << r->message;
  EXPECT_NEAR(r->start_moved_m, 0.30, 0.06);
  EXPECT_NE(r->message.find("was in an occupied cell, moved 0.30 m"),
            std::string::npos)
      << r->message;
  ASSERT_FALSE(r->path_m.empty());
  const Eigen::Vector2i first = grid.CellOf(r->path_m.front());
  EXPECT_EQ(grid.at(first.x(), first.y()), map::Cell::kFree);
  EXPECT_EQ(ToJson(*r).at("start_moved_m").get<double>(), r->start_moved_m);

  // A walkable start does not move; radius 0 keeps the strict check.
  EXPECT_EQ(Route(g, grid, {1.0, 0.5}, {8, 0})->start_moved_m, 0.0);
  RouteOptions strict;
  strict.start_snap_radius_m = 0.0;
  EXPECT_EQ(Route(g, grid, {1.02, -0.25}, {8, 0}, strict)->status,
            RouteStatus::kStartInObstacle);
  // Only unknown cells within reach: the start moves onto unscanned floor.
  map::OccupancyGrid dark = FreeGrid();
  dark.FillBox({-1.0, -1.0}, {10.0, 0.6}, map::Cell::kUnknown);
  dark.FillBox({0.5, -0.5}, {1.5, 0.0}, map::Cell::kOccupied);
  auto onto_unknown = Route(g, dark, {1.0, -0.2}, {8, 0});
  ASSERT_EQ(onto_unknown->status, RouteStatus::kOk) << onto_unknown->message;
  EXPECT_NEAR(onto_unknown->start_moved_m, 0.25, 0.03);
}

TEST(RouteOutcome, UnknownStartCellIsWalkable) {
  const Graph g = LGraph();
  map::OccupancyGrid grid(220, 190, 0.1, {-1, -1}, map::Cell::kUnknown);
  EXPECT_EQ(Route(g, grid, {1, 0}, {8, 0})->status, RouteStatus::kOk);
}

TEST(RouteOutcome, DisconnectedComponentsAreNoPath) {
  Graph g = LGraph();
  const int a = g.AddNode({1, 10}, NodeKind::kEndpoint);
  const int b = g.AddNode({8, 10}, NodeKind::kEndpoint);
  g.AddEdge(a, b);
  for (bool virtual_nodes : {true, false}) {
    RouteOptions o;
    o.use_virtual_nodes = virtual_nodes;
    auto r = Route(g, FreeGrid(), {1, 0.2}, {4, 10.5}, o);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->status, RouteStatus::kNoPath);
    EXPECT_TRUE(r->path_m.empty());
    EXPECT_TRUE(r->goal_binding.has_value());  // bound, but unreachable
    EXPECT_EQ(FormatRoute(*r).rfind("no route (no_path): ", 0), 0u);
  }
}

TEST(RouteError, InvalidOptionsAreNamed) {
  RouteOptions o;
  o.turn_threshold_deg = 200;
  auto r = Route(LGraph(), FreeGrid(), {1, 0}, {2, 0}, o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().message,
            "route.turn_threshold_deg = 200: must be in (0, 180)");
}

TEST(RouteError, NonFinitePointsAndAnEmptyGridAreErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto start = Route(LGraph(), FreeGrid(), {nan, 0}, {2, 0});
  ASSERT_FALSE(start.has_value());
  EXPECT_NE(start.error().message.find("from_m"), std::string::npos);
  auto goal = Route(LGraph(), FreeGrid(), {1, 0}, {2, kInf});
  ASSERT_FALSE(goal.has_value());
  EXPECT_NE(goal.error().message.find("to_m"), std::string::npos);
  auto grid = Route(LGraph(), map::OccupancyGrid(), {1, 0}, {2, 0});
  ASSERT_FALSE(grid.has_value());
  EXPECT_NE(grid.error().message.find("grid is empty"), std::string::npos);
}

TEST(RouteResult, DefaultSaysRouteWasNotCalled) {
  const RouteResult r;
  EXPECT_EQ(r.status, RouteStatus::kNotRun);
  EXPECT_EQ(r.message, "Route was not called.");
  EXPECT_FALSE(r.ok());
}

TEST(RouteResult, NamesAreDistinct) {
  std::set<std::string_view> names;
  for (RouteStatus s : {RouteStatus::kNotRun,
                        RouteStatus::kOk,
                        RouteStatus::kEmptyGraph,
                        RouteStatus::kStartOutsideMap,
                        RouteStatus::kGoalOutsideMap,
                        RouteStatus::kStartInObstacle,
                        RouteStatus::kNoPath}) {
    names.insert(RouteStatusName(s));
  }
  EXPECT_EQ(names.size(), 7u);
  EXPECT_EQ(RouteStatusName(RouteStatus::kNoPath), "no_path");
  EXPECT_EQ(TurnName(Turn::kAround), "around");
  EXPECT_EQ(GoalSideName(GoalSide::kLeft), "left");
  EXPECT_EQ(SideName(Side::kRight), "right");
}

// ---------------------------------------------------------------------------
// JSON

TEST(RouteOptions, DefaultsValidate) {
  EXPECT_TRUE(RouteOptions{}.Validate().has_value());
}

TEST(RouteOptions, JsonRoundTripKeepsEveryField) {
  RouteOptions o;
  o.use_virtual_nodes = false;
  o.turn_threshold_deg = 40;
  o.around_threshold_deg = 160;
  o.min_segment_length_m = 0.5;
  o.ahead_distance_m = 0.3;
  o.start_snap_radius_m = 0.9;
  auto back = RouteOptionsFromJson(ToJson(o), "route");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto defaults = RouteOptionsFromJson(ToJson(RouteOptions{}), "route");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(RouteOptions{}));
  EXPECT_TRUE(RouteOptionsFromJson(nlohmann::json::object(), "route")
                  ->use_virtual_nodes);
}

TEST(RouteOptions, UnknownKeyIsRejectedByName) {
  auto r = RouteOptionsFromJson({{"turn_treshold_deg", 30}}, "route");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().message, "route.turn_treshold_deg: unknown key");
}

TEST(RouteOptions, WrongTypesAndRangesAreNamed) {
  auto type = RouteOptionsFromJson({{"use_virtual_nodes", 1}}, "route");
  ASSERT_FALSE(type.has_value());
  EXPECT_EQ(type.error().message,
            "route.use_virtual_nodes: must be true or false");
  auto around = RouteOptionsFromJson(
      {{"turn_threshold_deg", 60}, {"around_threshold_deg", 50}}, "cfg");
  ASSERT_FALSE(around.has_value());
  EXPECT_EQ(around.error().message.rfind("cfg.around_threshold_deg = 50", 0),
            0u);
  auto length = RouteOptionsFromJson({{"min_segment_length_m", -1}}, "route");
  ASSERT_FALSE(length.has_value());
  EXPECT_EQ(length.error().message,
            "route.min_segment_length_m = -1: must be in [0, 10]");
  auto snap = RouteOptionsFromJson({{"start_snap_radius_m", 6}}, "route");
  ASSERT_FALSE(snap.has_value());
  EXPECT_EQ(snap.error().message,
            "route.start_snap_radius_m = 6: must be in [0, 5]");
}

TEST(RouteJson, CarriesStatusLengthsSegmentsAndSide) {
  auto r = Route(LGraph(), FreeGrid(), {0.5, 0}, {5.5, 3});
  ASSERT_TRUE(r.has_value() && r->ok());
  const nlohmann::json j = ToJson(*r);
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_EQ(j.at("turn_count"), 1);
  EXPECT_EQ(j.at("goal_side"), "right");
  EXPECT_NEAR(j.at("length_m").get<double>(), 7.5, 1e-12);
  EXPECT_EQ(j.at("segments").size(), 2u);
  EXPECT_EQ(j.at("segments")[1].at("turn"), "left");
  EXPECT_EQ(j.at("path_m").size(), r->path_m.size());
  EXPECT_EQ(j.at("goal_binding").at("side"), "right");
  const nlohmann::json failed = ToJson(RouteResult{});
  EXPECT_EQ(failed.at("status"), "not_run");
  EXPECT_TRUE(failed.at("start_binding").is_null());
}

}  // namespace
}  // namespace gist::routing
