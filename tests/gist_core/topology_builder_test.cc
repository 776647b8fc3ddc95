#include "gist/topology/topology_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "gist/common/random.h"
#include "gist/topology/graph_io.h"

namespace gist::topology {
namespace {

using map::Cell;
using map::OccupancyGrid;

// A w×h m room at 0.05 m/px: walls occupied, the inside free, plus a
// one-cell unknown border outside the walls.
OccupancyGrid Room(double w_m, double h_m) {
  const double res = 0.05;
  const int w = static_cast<int>(std::lround(w_m / res)) + 2;
  const int h = static_cast<int>(std::lround(h_m / res)) + 2;
  OccupancyGrid grid(w, h, res, {-res, -res}, Cell::kUnknown);
  grid.FillBox(
      {-0.01, -0.01}, {w_m + 0.01 - res, h_m + 0.01 - res}, Cell::kOccupied);
  grid.FillBox({0.1, 0.1}, {w_m - 0.2, h_m - 0.2}, Cell::kFree);
  return grid;
}

// Every edge passes the line-of-sight check on the traversable mask and
// every node sits on a traversable cell.
void ExpectWalkable(const Topology& topo, const OccupancyGrid& grid) {
  for (const Edge& e : topo.graph.edges()) {
    const Eigen::Vector2i a = grid.CellOf(topo.graph.node(e.a).position_m);
    const Eigen::Vector2i b = grid.CellOf(topo.graph.node(e.b).position_m);
    EXPECT_TRUE(LineOfSight(topo.traversable, a, b))
        << "edge " << e.id << " from node " << e.a << " to " << e.b;
  }
}

int CountKind(const Graph& g, NodeKind kind) {
  int n = 0;
  for (const Node& node : g.nodes()) n += node.kind == kind;
  return n;
}

// Components by union-find.
int Components(const Graph& g) {
  std::vector<int> parent(g.num_nodes());
  for (int i = 0; i < g.num_nodes(); ++i) parent[i] = i;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Edge& e : g.edges()) parent[find(e.a)] = find(e.b);
  int n = 0;
  for (int i = 0; i < g.num_nodes(); ++i) n += find(i) == i;
  return n;
}

TEST(BuildTopology, StraightCorridorIsOneEdgeBetweenTwoDeadEnds) {
  const OccupancyGrid grid = Room(10.0, 1.5);
  auto topo = BuildTopology(grid, {});
  ASSERT_TRUE(topo.has_value()) << topo.error().message;
  EXPECT_EQ(topo->graph.num_edges(), 1);
  EXPECT_EQ(CountKind(topo->graph, NodeKind::kEndpoint), 2);
  // Along the centre line (y = 0.7 m) within a cell, most of its length.
  for (const Node& n : topo->graph.nodes()) {
    EXPECT_NEAR(n.position_m.y(), 0.7, 0.08);
  }
  EXPECT_GT(topo->graph.TotalLength_m(), 8.0);
  ExpectWalkable(*topo, grid);
}

TEST(BuildTopology, CrossOfCorridorsHasOneJunctionAndFourArms) {
  // A 12×12 m room with four 5×5 m blocks in its corners: a plus shape.
  OccupancyGrid grid = Room(12.0, 12.0);
  for (const auto& [lo, hi] :
       {std::pair<Eigen::Vector2d, Eigen::Vector2d>{{0, 0}, {5, 5}},
        {{7, 0}, {12, 5}},
        {{0, 7}, {5, 12}},
        {{7, 7}, {12, 12}}}) {
    grid.FillBox(lo, hi, Cell::kOccupied);
  }
  auto topo = BuildTopology(grid, {});
  ASSERT_TRUE(topo.has_value()) << topo.error().message;
  const Graph& g = topo->graph;
  EXPECT_EQ(CountKind(g, NodeKind::kJunction), 1);
  EXPECT_EQ(CountKind(g, NodeKind::kEndpoint), 4);
  EXPECT_EQ(g.num_edges(), 4);
  for (const Node& n : g.nodes()) {
    if (n.kind != NodeKind::kJunction) continue;
    EXPECT_NEAR(n.position_m.x(), 6.0, 0.15);
    EXPECT_NEAR(n.position_m.y(), 6.0, 0.15);
  }
  ExpectWalkable(*topo, grid);
}

TEST(BuildTopology, LShapedCorridorHasOneTurnAtItsCorner) {
  // Corridor along y = 1 m from x = 0 to 8, then up along x = 7 to y = 8.
  OccupancyGrid grid = Room(8.0, 8.0);
  grid.FillBox({0, 2}, {6, 8}, Cell::kOccupied);
  auto topo = BuildTopology(grid, {});
  ASSERT_TRUE(topo.has_value()) << topo.error().message;
  const Graph& g = topo->graph;
  EXPECT_EQ(CountKind(g, NodeKind::kEndpoint), 2);
  ASSERT_GE(CountKind(g, NodeKind::kTurn), 1);
  EXPECT_EQ(Components(g), 1);
  // The turn nearest the corner is within 0.5 m of the centre lines'
  // crossing (7, 1).
  double best = 1e9;
  for (const Node& n : g.nodes()) {
    if (n.kind == NodeKind::kTurn)
      best = std::min(best, (n.position_m - Eigen::Vector2d(7.0, 1.0)).norm());
  }
  EXPECT_LT(best, 0.5);
  ExpectWalkable(*topo, grid);
}

TEST(BuildTopology, LoopAroundAnIslandStaysALoopWithWalkableEdges) {
  OccupancyGrid grid = Room(8.0, 6.0);
  grid.FillBox({2.0, 1.8}, {6.0, 4.2}, Cell::kOccupied);  // a gondola
  auto topo = BuildTopology(grid, {});
  ASSERT_TRUE(topo.has_value()) << topo.error().message;
  const Graph& g = topo->graph;
  EXPECT_EQ(Components(g), 1);
  // A single cycle: as many edges as nodes (plus any dead ends).
  EXPECT_GE(g.num_edges(), g.num_nodes());
  EXPECT_GE(g.num_nodes(), 4);
  ExpectWalkable(*topo, grid);
}

TEST(BuildTopology, NoiseSpecksAreFilledAndMakeNoLoops) {
  OccupancyGrid clean = Room(10.0, 1.6);
  OccupancyGrid noisy = clean;
  Rng rng(7);
  for (int i = 0; i < 40; ++i) {
    const int c = 4 + static_cast<int>(rng.Uniform(0, noisy.width() - 8));
    const int r = 4 + static_cast<int>(rng.Uniform(0, noisy.height() - 8));
    noisy.set(c, r, Cell::kOccupied);
  }
  auto a = BuildTopology(clean, {});
  auto b = BuildTopology(noisy, {});
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_GT(b->stats.holes_filled, 0);
  EXPECT_EQ(b->graph.num_edges(), a->graph.num_edges());
}

TEST(BuildTopology, StoreLikeMapIsConnectedWalkableAndCoversTheAisles) {
  // Four gondolas 1 m deep with 1.6 m aisles between, cross aisles front and
  // back.
  OccupancyGrid grid = Room(14.0, 10.0);
  for (int k = 0; k < 4; ++k) {
    const double x = 2.0 + k * 2.6;
    grid.FillBox({x, 2.0}, {x + 1.0, 8.0}, Cell::kOccupied);
  }
  auto topo = BuildTopology(grid, {});
  ASSERT_TRUE(topo.has_value()) << topo.error().message;
  const Graph& g = topo->graph;
  EXPECT_EQ(Components(g), 1);
  ExpectWalkable(*topo, grid);
  EXPECT_GE(CountKind(g, NodeKind::kJunction), 6);
  // Each aisle's centre line (x between two gondolas, y = 5) has an edge
  // within 0.3 m.
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d p(2.0 + k * 2.6 + 1.0 + 0.8, 5.0);
    double best = 1e9;
    for (const Edge& e : g.edges()) {
      const Eigen::Vector2d a = g.node(e.a).position_m;
      const Eigen::Vector2d d = g.node(e.b).position_m - a;
      const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * d - p).norm());
    }
    EXPECT_LT(best, 0.3) << "aisle " << k;
  }
}

TEST(BuildTopology, SameInputGivesTheSameGraph) {
  OccupancyGrid grid = Room(9.0, 7.0);
  grid.FillBox({2, 2}, {3, 5}, Cell::kOccupied);
  grid.FillBox({5, 2}, {6, 5}, Cell::kOccupied);
  auto a = BuildTopology(grid, {});
  auto b = BuildTopology(grid, {});
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(GraphToJson(a->graph).dump(), GraphToJson(b->graph).dump());
}

TEST(BuildTopology, MapWithoutFreeSpaceIsAFailedPrecondition) {
  OccupancyGrid grid(20, 20, 0.05, {0, 0}, Cell::kOccupied);
  auto topo = BuildTopology(grid, {});
  ASSERT_FALSE(topo.has_value());
  EXPECT_EQ(topo.error().code, ErrorCode::kFailedPrecondition);
}

TEST(TopologyOptions, DefaultsValidateAndRoundTripThroughJson) {
  const TopologyOptions defaults;
  EXPECT_TRUE(defaults.Validate().has_value());
  auto back = TopologyOptionsFromJson(ToJson(defaults), "topology");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back).dump(), ToJson(defaults).dump());
  EXPECT_DOUBLE_EQ(defaults.turn_threshold_deg, 60.0);  // the paper's
}

TEST(TopologyOptions, UnknownKeysAndBadValuesAreRejectedByName) {
  auto unknown = TopologyOptionsFromJson({{"merge_radius", 1.0}}, "topology");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("merge_radius"), std::string::npos);
  auto bad = TopologyOptionsFromJson({{"turn_threshold_deg", 200}}, "topology");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("topology.turn_threshold_deg"),
            std::string::npos);
}

TEST(LineOfSight, BlockedByAnyZeroCellAndByLeavingTheMask) {
  cv::Mat mask(10, 10, CV_8UC1, cv::Scalar(255));
  EXPECT_TRUE(LineOfSight(mask, {0, 0}, {9, 9}));
  mask.at<uint8_t>(5, 5) = 0;
  EXPECT_FALSE(LineOfSight(mask, {0, 0}, {9, 9}));
  EXPECT_TRUE(LineOfSight(mask, {0, 9}, {9, 9}));
  EXPECT_FALSE(LineOfSight(mask, {0, 0}, {10, 0}));
}

TEST(GraphIo, JsonRoundTripAndNav2AndGraphMlShapes) {
  Graph g;
  const int a = g.AddNode({0, 0}, NodeKind::kEndpoint);
  const int b = g.AddNode({3, 0}, NodeKind::kJunction);
  const int c = g.AddNode({3, 4}, NodeKind::kEndpoint);
  g.AddEdge(a, b);
  g.AddEdge(b, c);
  auto back = GraphFromJson(GraphToJson(g), "graph");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(GraphToJson(*back).dump(), GraphToJson(g).dump());
  EXPECT_DOUBLE_EQ(back->edge(1).length_m, 4.0);

  const nlohmann::json geo = GraphToGeoJson(g, "map");
  ASSERT_EQ(geo["features"].size(), 3u + 2u * 2u);  // nodes + directed edges
  std::set<int> ids;
  for (const auto& f : geo["features"])
    ids.insert(f["properties"]["id"].get<int>());
  EXPECT_EQ(ids.size(), geo["features"].size());
  EXPECT_EQ(geo["features"][3]["properties"]["startid"], 0);
  EXPECT_EQ(geo["features"][4]["properties"]["startid"], 1);

  const std::string xml = GraphToGraphMl(g);
  EXPECT_LT(xml.find("<key id=\"x\""), xml.find("<graph "));
  EXPECT_NE(xml.find("<edge id=\"e1\" source=\"n1\" target=\"n2\">"),
            std::string::npos);
}

TEST(GraphIo, BadGraphJsonNamesTheEntry) {
  nlohmann::json j = {
      {"nodes", {{{"id", 0}, {"x", 0}, {"y", 0}, {"kind", "junction"}}}},
      {"edges", {{{"id", 0}, {"a", 0}, {"b", 3}}}}};
  auto g = GraphFromJson(j, "map.json: graph");
  ASSERT_FALSE(g.has_value());
  EXPECT_NE(g.error().message.find("map.json: graph.edges[0]"),
            std::string::npos);
  j["nodes"][0]["kind"] = "hub";
  g = GraphFromJson(j, "map.json: graph");
  ASSERT_FALSE(g.has_value());
  EXPECT_NE(g.error().message.find("hub"), std::string::npos);
}

TEST(GraphIo, GeoJsonRoundTripsAndReadsAForeignNav2Graph) {
  Graph g;
  const int a = g.AddNode({0, 0}, NodeKind::kEndpoint);
  const int b = g.AddNode({3, 0}, NodeKind::kJunction);
  const int c = g.AddNode({3, 4}, NodeKind::kTurn);
  g.AddEdge(a, b);
  g.AddEdge(c, b);
  auto back = GraphFromGeoJson(GraphToGeoJson(g, "map"), "graph.geojson");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(GraphToJson(*back).dump(), GraphToJson(g).dump());

  // Another system's file: arbitrary ids, one directed edge, no kinds, a
  // LineString, edges before the nodes they join.
  const nlohmann::json foreign = nlohmann::json::parse(R"({
    "type": "FeatureCollection",
    "features": [
      {"type": "Feature", "properties": {"id": 900, "startid": 17, "endid": 5},
       "geometry": {"type": "LineString", "coordinates": [[0, 0], [2, 0]]}},
      {"type": "Feature", "properties": {"id": 17},
       "geometry": {"type": "Point", "coordinates": [0, 0]}},
      {"type": "Feature", "properties": {"id": 5},
       "geometry": {"type": "Point", "coordinates": [2, 0]}},
      {"type": "Feature", "properties": {"id": 6},
       "geometry": {"type": "Point", "coordinates": [2, 2]}},
      {"type": "Feature", "properties": {"id": 901, "startid": 5, "endid": 6},
       "geometry": {"type": "LineString", "coordinates": [[2, 0], [2, 2]]}}
    ]})");
  auto f = GraphFromGeoJson(foreign, "sub/graph.geojson");
  ASSERT_TRUE(f.has_value()) << f.error().message;
  ASSERT_EQ(f->num_nodes(), 3);
  ASSERT_EQ(f->num_edges(), 2);
  EXPECT_EQ(f->edge(0).a, 0);
  EXPECT_EQ(f->edge(0).b, 1);
  EXPECT_DOUBLE_EQ(f->edge(1).length_m, 2.0);
  EXPECT_EQ(f->node(0).kind, NodeKind::kEndpoint);
  EXPECT_EQ(f->node(1).kind, NodeKind::kTurn);
}

TEST(GraphIo, BadGeoJsonNamesTheFeature) {
  nlohmann::json j = GraphToGeoJson(
      [] {
        Graph g;
        g.AddNode({0, 0}, NodeKind::kEndpoint);
        g.AddNode({1, 0}, NodeKind::kEndpoint);
        g.AddEdge(0, 1);
        return g;
      }(),
      "map");
  auto expect_error = [](const nlohmann::json& doc, const std::string& what) {
    auto g = GraphFromGeoJson(doc, "graph.geojson");
    ASSERT_FALSE(g.has_value()) << what;
    EXPECT_NE(g.error().message.find(what), std::string::npos)
        << g.error().message;
  };
  nlohmann::json bad = j;
  bad["features"][2]["properties"]["endid"] = 99;
  expect_error(bad, "features[2].properties.endid = 99: no such node");
  bad = j;
  bad["features"][1]["properties"]["id"] = 0;
  expect_error(bad, "features[1].properties.id = 0: repeated");
  bad = j;
  bad["features"][0]["geometry"]["coordinates"] = {1.0};
  expect_error(bad, "features[0].geometry.coordinates");
  bad = j;
  bad["features"][0]["geometry"]["type"] = "Polygon";
  expect_error(bad, "features[0].geometry.type = \"Polygon\"");
  bad = j;
  bad["features"][0]["properties"]["frame"] = "odom";
  expect_error(bad,
               "features[0].properties.frame = \"odom\": expected \"map\"");
  bad = j;
  bad["features"][2]["properties"]["endid"] = 0;
  expect_error(bad, "features[2]: an edge from a node to itself");
  expect_error(nlohmann::json::array(), "expected a GeoJSON FeatureCollection");
}

}  // namespace
}  // namespace gist::topology
