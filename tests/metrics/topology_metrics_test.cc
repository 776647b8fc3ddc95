#include "gist/metrics/topology_metrics.h"

#include <gtest/gtest.h>

#include <numbers>

#include "common/cached_store.h"
#include "gist/topology/topology_builder.h"

namespace gist::metrics {
namespace {

// The graph built from the generator's own occupancy raster: what the
// topology stage gives on a perfect map.
const topology::Topology& TruthTopology(const std::string& preset) {
  static std::map<std::string, topology::Topology> cache;
  auto it = cache.find(preset);
  if (it == cache.end()) {
    auto topo = topology::BuildTopology(
        test_support::CachedStore(preset).occupancy, {});
    GIST_CHECK(topo.has_value(), topo ? "" : topo.error().message);
    it = cache.emplace(preset, *std::move(topo)).first;
  }
  return it->second;
}

TEST(ScoreTopology, GraphOfAPerfectMapCoversTheAislesAndCrossesNoShelf) {
  for (const std::string preset : {"ci-small", "paper-grocery"}) {
    const auto& store = test_support::CachedStore(preset);
    const TopologyScore s = ScoreTopology(
        TruthTopology(preset).graph, store.scene.aisle_graph, store.occupancy);
    EXPECT_GT(s.truth_length_m, 10.0) << preset;
    // Measured 2026-12: ci-small and paper-grocery ≥ 0.97.
    EXPECT_GE(s.coverage, 0.95) << preset;
    EXPECT_EQ(s.edges_through_obstacles, 0) << preset;
    // Edges away from every ground-truth aisle: paths along perimeter walls
    // and around the checkouts that the aisle graph does not list (measured
    // 20 % of the length on paper-grocery).
    EXPECT_LE(s.spurious_length_m, 0.3 * s.graph_length_m) << preset;
  }
}

TEST(ScoreTopology, AGraphMissingAnAisleLosesItsShareOfCoverage) {
  const auto& store = test_support::CachedStore("ci-small");
  const topology::Graph& full = TruthTopology("ci-small").graph;
  // Keep every other edge.
  topology::Graph half;
  for (const auto& n : full.nodes()) half.AddNode(n.position_m, n.kind);
  for (const auto& e : full.edges()) {
    if (e.id % 2 == 0) half.AddEdge(e.a, e.b);
  }
  const double all =
      ScoreTopology(full, store.scene.aisle_graph, store.occupancy).coverage;
  const double some =
      ScoreTopology(half, store.scene.aisle_graph, store.occupancy).coverage;
  EXPECT_LT(some, all - 0.1);
}

TEST(ScoreTopology, AnEdgeThroughAShelfIsCounted) {
  const auto& store = test_support::CachedStore("ci-small");
  topology::Graph g;
  // Straight across the whole store: crosses every gondola.
  const Eigen::Vector2d lo = store.scene.min_m(), hi = store.scene.max_m();
  const double y = 0.5 * (lo.y() + hi.y());
  g.AddEdge(g.AddNode({lo.x() + 0.5, y}, topology::NodeKind::kEndpoint),
            g.AddNode({hi.x() - 0.5, y}, topology::NodeKind::kEndpoint));
  const TopologyScore s =
      ScoreTopology(g, store.scene.aisle_graph, store.occupancy);
  EXPECT_EQ(s.edges_through_obstacles, 1);
  EXPECT_GT(s.obstacle_cells_crossed, 10);
}

TEST(MovedGraph, TurnsAndShiftsTheGraphOnTheFloorAndKeepsItsEdges) {
  topology::Graph g;
  const int a = g.AddNode({1, 0}, topology::NodeKind::kEndpoint);
  const int b = g.AddNode({1, 2}, topology::NodeKind::kJunction);
  g.AddEdge(a, b);
  // A quarter turn about world +y takes world +x to −z, so map +x to +y;
  // world (0.5, 0, −1) is map (0.5, 1).
  Eigen::Isometry3d gauge = Eigen::Isometry3d::Identity();
  gauge.linear() =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  gauge.translation() = Eigen::Vector3d(0.5, 0, -1);
  const topology::Graph m = MovedGraph(g, gauge);
  ASSERT_EQ(m.num_nodes(), 2);
  ASSERT_EQ(m.num_edges(), 1);
  EXPECT_TRUE(m.node(0).position_m.isApprox(Eigen::Vector2d(0.5, 2)));
  EXPECT_TRUE(m.node(1).position_m.isApprox(Eigen::Vector2d(-1.5, 2)));
  EXPECT_EQ(m.node(1).kind, topology::NodeKind::kJunction);
  EXPECT_NEAR(m.edge(0).length_m, 2.0, 1e-12);
  // The identity gauge moves nothing: the aligned score of a drift-free map
  // is its score.
  const auto& store = test_support::CachedStore("ci-small");
  const topology::Graph& truth = TruthTopology("ci-small").graph;
  const TopologyScore same =
      ScoreTopology(truth, store.scene.aisle_graph, store.occupancy);
  const TopologyScore moved =
      ScoreTopology(MovedGraph(truth, Eigen::Isometry3d::Identity()),
                    store.scene.aisle_graph,
                    store.occupancy);
  EXPECT_EQ(moved.coverage, same.coverage);
  EXPECT_EQ(moved.edges_through_obstacles, same.edges_through_obstacles);
}

TEST(ScoreScenarios, VirtualNodesEndRoutesBesideTheProductInItsAisle) {
  const auto& store = test_support::CachedStore("paper-grocery");
  const auto rows = ScoreScenarios(
      TruthTopology("paper-grocery").graph, store.occupancy, store.scene);
  ASSERT_EQ(rows.size(), 15u);
  const ScenarioSummary s = Summarise(rows);
  EXPECT_EQ(s.routed, 15);
  // With virtual nodes a route ends on the aisle's centre line abreast of
  // the product, so the reach is the product's distance from that line:
  // half an aisle (0.6–0.8 m here; the paper's 0.1–0.5 m implies narrower
  // aisles). Snapping to graph nodes instead is worse on average.
  EXPECT_LE(s.max_reach_m, 1.0);
  EXPECT_GT(s.mean_reach_no_virtual_m, s.mean_reach_m + 0.2);
  // Measured 11 of 15: products within ~1 m of an aisle's end bind to the
  // cross aisle's edge (it is nearer), so those routes end round the corner.
  EXPECT_GE(s.side_correct, 11);
  for (const auto& r : rows) {
    // Aisles are > 2 m apart centre to centre: this is the product's aisle.
    EXPECT_LT(r.end_to_goal_m, 1.5) << r.id << " ends in another aisle";
  }
}

}  // namespace
}  // namespace gist::metrics
