#include "gist/semantic/search_route.h"

#include <gtest/gtest.h>

namespace gist::semantic {
namespace {

using Eigen::Vector2d;

const Ontology& Shipped() {
  static const Ontology* o = [] {
    auto loaded = Ontology::Load(Ontology::DefaultPath());
    if (!loaded) std::abort();
    return new Ontology(std::move(*loaded));
  }();
  return *o;
}

Product At(int id, const char* name, const char* brand, double x) {
  Product p;
  p.id = id;
  p.label.name = name;
  p.label.brand = brand;
  p.label.category = "Lentils";
  p.position_m = {x, 0.8};
  p.access_m = {x, 0.0};
  p.sharp = true;
  p.count = 1;
  return p;
}

// A 20 m corridor along y = 0 with a shelf above it; the same product at
// x = 17 m (listed first) and x = 3 m.
struct Corridor {
  map::OccupancyGrid grid{220, 40, 0.1, {-1.0, -1.0}, map::Cell::kFree};
  topology::Graph graph;
  Corridor() {
    grid.FillBox({-1.0, 0.6}, {21.0, 3.0}, map::Cell::kOccupied);
    for (int i = 0; i <= 4; ++i)
      graph.AddNode({5.0 * i, 0.0}, topology::NodeKind::kJunction);
    for (int i = 0; i < 4; ++i) graph.AddEdge(i, i + 1);
  }
};

TEST(RouteToTargets, TheNearestOfEqualHitsIsTheTarget) {
  const Corridor c;
  ProductSearch search(Shipped(),
                       {At(0, "Laxmi Chana Dal", "Laxmi", 17.0),
                        At(1, "Laxmi Chana Dal", "Laxmi", 3.0)});
  auto answer = search.Search("laxmi chana dal");
  ASSERT_TRUE(answer.has_value());
  ASSERT_EQ(answer->targets.size(), 1u);
  // From the left end the one at 3 m; from the right end the one at 17 m.
  SearchAnswer left = *answer;
  auto r = RouteToTargets(&left, c.graph, c.grid, {0.0, 0.0}, {});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_NEAR(left.targets[0].position_m.x(), 3.0, 1e-9);
  ASSERT_TRUE(r->plan.has_value());
  EXPECT_TRUE(r->plan->ok());
  EXPECT_LT(r->plan->length_m, 4.0);
  SearchAnswer right = *answer;
  ASSERT_TRUE(RouteToTargets(&right, c.graph, c.grid, {20.0, 0.0}, {}));
  EXPECT_NEAR(right.targets[0].position_m.x(), 17.0, 1e-9);
  // A different product of the same brand never replaces the target.
  ProductSearch mixed(Shipped(),
                      {At(0, "Laxmi Chana Dal", "Laxmi", 17.0),
                       At(1, "Laxmi Toor Dal", "Laxmi", 3.0)});
  auto m = mixed.Search("laxmi chana dal");
  ASSERT_TRUE(m.has_value());
  ASSERT_TRUE(RouteToTargets(&*m, c.graph, c.grid, {0.0, 0.0}, {}));
  EXPECT_NEAR(m->targets[0].position_m.x(), 17.0, 1e-9);
}

TEST(DefaultStartNode, TheLargestComponentsFirstNode) {
  topology::Graph g;
  const int a = g.AddNode({0, 0}, topology::NodeKind::kEndpoint);
  const int b = g.AddNode({1, 0}, topology::NodeKind::kEndpoint);
  const int c = g.AddNode({10, 0}, topology::NodeKind::kEndpoint);
  const int d = g.AddNode({20, 0}, topology::NodeKind::kEndpoint);
  g.AddEdge(a, b);
  g.AddEdge(c, d);
  EXPECT_EQ(DefaultStartNode(g), c);
  EXPECT_EQ(DefaultStartNode(topology::Graph()), -1);
}

}  // namespace
}  // namespace gist::semantic
