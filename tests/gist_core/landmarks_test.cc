#include "gist/instructions/landmarks.h"

#include <gtest/gtest.h>

#include "gist/routing/route.h"
#include "gist/topology/graph.h"

namespace gist::instructions {
namespace {

using Eigen::Vector2d;

map::OccupancyGrid FreeGrid() {
  return map::OccupancyGrid(200, 100, 0.1, {0.0, 0.0}, map::Cell::kFree);
}

// A straight route along y = 5 from x = 1 to x = 11 (one segment, midpoint
// (6, 5), heading +x: left is +y).
routing::RouteResult StraightRoute(const map::OccupancyGrid& grid) {
  topology::Graph g;
  const int a = g.AddNode({1, 5}, topology::NodeKind::kEndpoint);
  const int b = g.AddNode({11, 5}, topology::NodeKind::kEndpoint);
  g.AddEdge(a, b);
  auto r = routing::Route(g, grid, {1, 5}, {11, 5.5}, {});
  EXPECT_TRUE(r && r->ok());
  return *r;
}

semantic::Product At(double x, double y, bool sharp = true) {
  semantic::Product p;
  p.position_m = {x, y};
  p.sharp = sharp;
  return p;
}

TEST(Landmarks, SideIsTheCrossProductWithTheHeading) {
  const auto grid = FreeGrid();
  const auto route = StraightRoute(grid);
  auto marks = FindLandmarks(
      route, grid, {At(6, 6.5), At(7, 4.0)}, {"Pickles", "Tea"}, {});
  ASSERT_TRUE(marks);
  ASSERT_EQ(marks->size(), 2u);
  EXPECT_EQ((*marks)[0].category, "Pickles");
  EXPECT_EQ((*marks)[0].side, routing::Side::kLeft);
  EXPECT_EQ((*marks)[1].category, "Tea");
  EXPECT_EQ((*marks)[1].side, routing::Side::kRight);
  EXPECT_NEAR((*marks)[0].along_m, 5.0, 1e-9);  // x = 6 from x = 1
  EXPECT_NEAR((*marks)[1].distance_m, std::hypot(1.0, 1.0), 1e-9);
}

TEST(Landmarks, OnlyWithinTheRadiusOfTheMidpoint) {
  const auto grid = FreeGrid();
  const auto route = StraightRoute(grid);
  // 2.4 m and 2.6 m from (6, 5).
  auto marks =
      FindLandmarks(route, grid, {At(6, 7.4), At(6, 2.4)}, {"Near", "Far"}, {});
  ASSERT_TRUE(marks);
  ASSERT_EQ(marks->size(), 1u);
  EXPECT_EQ((*marks)[0].category, "Near");
  LandmarkOptions wide;
  wide.radius_m = 3.0;
  marks = FindLandmarks(
      route, grid, {At(6, 7.4), At(6, 2.4)}, {"Near", "Far"}, wide);
  ASSERT_TRUE(marks);
  EXPECT_EQ(marks->size(), 2u);
}

TEST(Landmarks, AWallBetweenHidesAProductItsOwnShelfDoesNot) {
  auto grid = FreeGrid();
  // A wall along y = 6 (cells of row 60), between the path and y = 7.
  for (int c = 0; c < grid.width(); ++c) grid.set(c, 60, map::Cell::kOccupied);
  const auto route = StraightRoute(grid);
  auto marks = FindLandmarks(route, grid, {At(6, 7.0)}, {"Hidden"}, {});
  ASSERT_TRUE(marks);
  EXPECT_TRUE(marks->empty());
  // The product on the wall itself (its shelf) is visible.
  marks = FindLandmarks(route, grid, {At(6, 6.05)}, {"Shelf"}, {});
  ASSERT_TRUE(marks);
  EXPECT_EQ(marks->size(), 1u);
  EXPECT_FALSE(LineOfSight(grid, {6, 5}, {6, 7}, 0.3));
  EXPECT_TRUE(LineOfSight(grid, {6, 5}, {6, 6.05}, 0.3));
  EXPECT_FALSE(LineOfSight(grid, {6, 5}, {60, 5}, 0.3));  // outside the grid
}

TEST(Landmarks, DeduplicatedByCategoryKeepingTheNearest) {
  const auto grid = FreeGrid();
  const auto route = StraightRoute(grid);
  auto marks = FindLandmarks(route,
                             grid,
                             {At(4.5, 6.0), At(6.2, 5.8), At(6, 4)},
                             {"Pickles", "Pickles", ""},
                             {});
  ASSERT_TRUE(marks);
  ASSERT_EQ(marks->size(), 1u);  // the "" category is not a landmark
  EXPECT_EQ((*marks)[0].product, 1);
}

TEST(Landmarks, BlurryProductsAreNotLandmarksByDefault) {
  const auto grid = FreeGrid();
  const auto route = StraightRoute(grid);
  auto marks = FindLandmarks(route, grid, {At(6, 6, false)}, {"Tea"}, {});
  ASSERT_TRUE(marks);
  EXPECT_TRUE(marks->empty());
  LandmarkOptions all;
  all.sharp_only = false;
  marks = FindLandmarks(route, grid, {At(6, 6, false)}, {"Tea"}, all);
  ASSERT_TRUE(marks);
  EXPECT_EQ(marks->size(), 1u);
}

TEST(Landmarks, MismatchedCategoriesAndBadOptionsAreErrors) {
  const auto grid = FreeGrid();
  const auto route = StraightRoute(grid);
  auto r = FindLandmarks(route, grid, {At(6, 6)}, {}, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("categories"), std::string::npos);
  LandmarkOptions bad;
  bad.radius_m = 0;
  r = FindLandmarks(route, grid, {}, {}, bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("landmarks.radius_m"), std::string::npos);
}

TEST(LandmarkOptions, JsonRoundTripUnknownKeysAndDefaults) {
  EXPECT_TRUE(LandmarkOptions{}.Validate());
  LandmarkOptions o;
  o.radius_m = 3.5;
  o.sharp_only = false;
  auto back = LandmarkOptionsFromJson(ToJson(o), "landmarks");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto bad = LandmarkOptionsFromJson({{"radius", 2}}, "landmarks");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("radius"), std::string::npos);
}

}  // namespace
}  // namespace gist::instructions
