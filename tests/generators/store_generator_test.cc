#include "gist/generators/store_generator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "common/cached_store.h"

namespace gist::generators {
namespace {

using Eigen::Vector2d;

const GeneratedStore& Paper() {
  return test_support::CachedStore("paper-grocery", 1);
}

GeneratedStore Small(uint64_t seed) {
  auto spec = LoadStoreSpec("ci-small");
  GIST_CHECK(spec.has_value(), "preset");
  auto s = GenerateStore(*spec, seed);
  GIST_CHECK(s.has_value(), s.has_value() ? "" : s.error().message);
  return *std::move(s);
}

double PolylineLength(const std::vector<Vector2d>& p) {
  double len = 0;
  for (size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

int PolylineTurns(const std::vector<Vector2d>& p, Vector2d heading) {
  int turns = 0;
  for (size_t i = 1; i < p.size(); ++i) {
    const Vector2d d = (p[i] - p[i - 1]).normalized();
    if (heading.dot(d) < std::cos(30.0 * M_PI / 180)) ++turns;
    heading = d;
  }
  return turns;
}

TEST(GenerateStore, SameSeedGivesByteIdenticalScene) {
  EXPECT_EQ(scenes::SceneToText(Small(5).scene),
            scenes::SceneToText(Small(5).scene));
}

TEST(GenerateStore, DifferentSeedsGiveDifferentLayouts) {
  const auto a = Small(1), b = Small(2);
  EXPECT_NE(scenes::SceneToText(a.scene), scenes::SceneToText(b.scene));
  // Not only the stock: the floor plan itself differs.
  EXPECT_NE(a.scene.outline_m[2], b.scene.outline_m[2]);
}

TEST(GenerateStore, PaperGroceryHasPaperScaleAndLongTailCatalogue) {
  const auto& s = Paper();
  const Vector2d size = s.scene.max_m() - s.scene.min_m();
  EXPECT_NEAR(size.x() * size.y(), 325.0, 1e-6);
  EXPECT_GE(s.catalogue.skus.size(), 3000u);
  std::set<std::string> placed;
  for (const auto& p : s.scene.placements) placed.insert(p.sku_id);
  // Nearly every SKU is on a shelf (the rest are "out of stock").
  EXPECT_GE(placed.size(), 0.95 * s.catalogue.skus.size());
  std::set<std::string> zones;
  for (const auto& p : s.scene.placements) zones.insert(p.zone);
  EXPECT_EQ(zones.size(), 18u);
}

TEST(GenerateStore, RealisticAislesAndShelfLevels) {
  const auto& s = Paper();
  int gondolas = 0;
  for (const auto& f : s.scene.fixtures) {
    // Full-height aisle gondolas (the low impulse shelves by the door have 4).
    if (f.type != scenes::FixtureType::kGondola || f.faces.size() != 2 ||
        f.height_m < 1.5) {
      continue;
    }
    ++gondolas;
    ASSERT_EQ(f.shelf_heights_m.size(), 5u);
    EXPECT_NEAR(f.shelf_heights_m.front(), 0.1, 1e-9);
    EXPECT_NEAR(f.shelf_heights_m.back(), 1.8, 1e-9);
  }
  EXPECT_GE(gondolas, 4);
  // Aisle widths: the gap between neighbouring parallel gondola runs.
  std::vector<double> xs;
  for (const auto& f : s.scene.fixtures) {
    if (f.type == scenes::FixtureType::kGondola &&
        f.max_m.y() - f.min_m.y() > 3)
      xs.push_back(f.min_m.x());
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(
      std::unique(xs.begin(),
                  xs.end(),
                  [](double a, double b) { return std::abs(a - b) < 1e-6; }),
      xs.end());
  for (size_t i = 1; i < xs.size(); ++i) {
    const double aisle = xs[i] - xs[i - 1] - 1.0;  // minus the gondola depth
    EXPECT_GE(aisle, 1.0 - 1e-9);
    EXPECT_LE(aisle, 1.8 + 1e-9);
  }
}

TEST(GenerateStore, PlacementsLieOnTheirFaceWithoutOverlap) {
  const auto& s = Paper();
  std::map<std::tuple<std::string, int, int>,
           std::vector<std::pair<double, double>>>
      runs;
  for (const auto& p : s.scene.placements) {
    const auto* f = s.scene.FindFixture(p.fixture_id);
    ASSERT_NE(f, nullptr);
    const auto& face = f->faces.at(p.face);
    const double len = (face.b - face.a).norm();
    EXPECT_GE(p.offset_m, -1e-9);
    EXPECT_LE(p.offset_m + p.width_m, len + 1e-6);
    EXPECT_GE(p.level, 0);
    EXPECT_LT(p.level, static_cast<int>(f->shelf_heights_m.size()));
    runs[{p.fixture_id, p.face, p.level}].emplace_back(p.offset_m,
                                                       p.offset_m + p.width_m);
  }
  for (auto& [key, r] : runs) {
    std::sort(r.begin(), r.end());
    for (size_t i = 1; i < r.size(); ++i)
      EXPECT_LE(r[i - 1].second, r[i].first + 1e-6);
  }
}

TEST(GenerateStore, PaperScenariosMatchTheirRoutes) {
  const auto& s = Paper();
  ASSERT_EQ(s.scene.scenarios.size(), 15u);
  const Vector2d heading(std::cos(s.scene.entrance.yaw_rad),
                         std::sin(s.scene.entrance.yaw_rad));
  for (const auto& sc : s.scene.scenarios) {
    EXPECT_TRUE(sc.within_tolerance)
        << sc.id << " " << sc.target << ": " << sc.distance_m << " m, "
        << sc.turns << " turns";
    // The route is consistent with the figures reported for it.
    ASSERT_GE(sc.route_m.size(), 2u);
    EXPECT_NEAR((sc.route_m.front() - s.scene.entrance.p_m).norm(), 0.0, 1e-3);
    EXPECT_NEAR((sc.route_m.back() - sc.goal_m).norm(), 0.0, 1e-6);
    EXPECT_NEAR(PolylineLength(sc.route_m), sc.distance_m, 1e-6) << sc.id;
    EXPECT_EQ(PolylineTurns(sc.route_m, heading), sc.turns) << sc.id;
    // The target really is stocked in the store.
    bool stocked = false;
    for (const auto& p : s.scene.placements) stocked |= p.sku_id == sc.sku_id;
    EXPECT_TRUE(stocked) << sc.target;
  }
}

// ci-small's scenarios are drawn after stocking from their own random
// stream: the store is the one generated without them, each target is a
// SKU with one run, at eye level, and its route is consistent.
TEST(GenerateStore, DrawnScenariosLeaveTheStoreAsItWas) {
  auto spec = LoadStoreSpec("ci-small");
  ASSERT_TRUE(spec.has_value());
  ASSERT_EQ(spec->scenarios, "drawn");
  const GeneratedStore drawn = Small(1);
  spec->scenarios = "";
  auto plain = GenerateStore(*spec, 1);
  ASSERT_TRUE(plain.has_value()) << plain.error().message;
  ASSERT_TRUE(plain->scene.scenarios.empty());
  scenes::Scene a = drawn.scene, b = plain->scene;
  a.scenarios.clear();
  a.spec = b.spec = nlohmann::json();
  EXPECT_EQ(scenes::SceneToText(a), scenes::SceneToText(b));

  const auto& scene = drawn.scene;
  ASSERT_EQ(scene.scenarios.size(), 6u);
  const Vector2d heading(std::cos(scene.entrance.yaw_rad),
                         std::sin(scene.entrance.yaw_rad));
  std::set<std::string> skus;
  for (size_t i = 0; i < scene.scenarios.size(); ++i) {
    const auto& sc = scene.scenarios[i];
    EXPECT_TRUE(sc.drawn);
    EXPECT_EQ(sc.paper_distance_m, 0.0);
    EXPECT_EQ(sc.id, "d0" + std::to_string(i + 1));
    EXPECT_TRUE(skus.insert(sc.sku_id).second) << sc.target;
    EXPECT_GE(sc.distance_m, 2.0) << sc.id;
    ASSERT_GE(sc.route_m.size(), 2u);
    EXPECT_NEAR((sc.route_m.front() - scene.entrance.p_m).norm(), 0.0, 1e-3);
    EXPECT_NEAR(PolylineLength(sc.route_m), sc.distance_m, 1e-6) << sc.id;
    EXPECT_EQ(PolylineTurns(sc.route_m, heading), sc.turns) << sc.id;
    int runs = 0;
    for (const auto& p : scene.placements) {
      if (p.sku_id != sc.sku_id) continue;
      ++runs;
      EXPECT_EQ(p.level, 2) << sc.target;
      // The goal faces the run: within reach of its centre.
      EXPECT_LT((p.position_m.head<2>() - sc.goal_m).norm(), 2.0) << sc.id;
    }
    EXPECT_EQ(runs, 1) << sc.target;
    for (size_t j = 0; j < i; ++j)
      EXPECT_GE((scene.scenarios[j].goal_m - sc.goal_m).norm(), 1.5);
  }
}

TEST(GenerateStore, MalformedScenarioDrawIsANamedError) {
  const std::string path =
      ::testing::TempDir() + "/gist_bad_draw_scenarios.json";
  {
    std::ofstream f(path);
    f << R"({"format_version": 1, "draw": {"count": -2}})";
  }
  auto spec = LoadStoreSpec("ci-small");
  ASSERT_TRUE(spec.has_value());
  spec->scenarios = path;
  auto s = GenerateStore(*spec, 1);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find(path), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("count"), std::string::npos)
      << s.error().message;
  std::remove(path.c_str());
}

TEST(GenerateStore, IsolatedProbesSitOnTheBottomShelfAwayFromTheirZone) {
  const auto& s = Paper();
  ASSERT_EQ(s.scene.probes.size(), 10u);
  for (const auto& probe : s.scene.probes) {
    const scenes::Placement* where = nullptr;
    for (const auto& p : s.scene.placements) {
      if (p.sku_id == probe.sku_id) where = &p;
    }
    ASSERT_NE(where, nullptr) << probe.target;
    if (!probe.isolated) continue;
    EXPECT_EQ(where->level, 0) << probe.target;
    double nearest = 1e9;
    for (const auto& p : s.scene.placements) {
      const bool other_isolated =
          std::any_of(s.scene.probes.begin(),
                      s.scene.probes.end(),
                      [&](const scenes::Probe& o) {
                        return o.isolated && o.sku_id == p.sku_id;
                      });
      if (p.zone == where->zone && !other_isolated) {
        nearest = std::min(nearest,
                           (p.position_m - where->position_m).head<2>().norm());
      }
    }
    EXPECT_GE(nearest, 3.0) << probe.target << " is not isolated from its zone";
  }
}

TEST(GenerateStore, GroundTruthRastersAgreeWithFixtures) {
  const auto& s = Paper();
  for (const auto& f : s.scene.fixtures) {
    const Vector2d c = (f.min_m + f.max_m) / 2;
    const Eigen::Vector2i cell = s.occupancy.CellOf(c);
    EXPECT_EQ(s.occupancy.at(cell.x(), cell.y()), map::Cell::kOccupied)
        << f.name;
  }
  const Eigen::Vector2i e = s.occupancy.CellOf(s.scene.entrance.p_m);
  EXPECT_EQ(s.occupancy.at(e.x(), e.y()), map::Cell::kFree);
  // Every free cell in the store has a zone; occupied cells have none.
  int64_t free = 0, zoned = 0;
  for (int row = 0; row < s.occupancy.height(); ++row) {
    for (int col = 0; col < s.occupancy.width(); ++col) {
      const bool is_free = s.occupancy.at(col, row) == map::Cell::kFree;
      const bool has_zone = s.zone_raster.at<uint8_t>(row, col) != 0;
      free += is_free;
      zoned += is_free && has_zone;
      if (!is_free) {
        EXPECT_FALSE(has_zone);
      }
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_EQ(zoned, free);
}

TEST(GenerateStore, ClutterIsTransientAndOfEveryKind) {
  const auto& s = Paper();
  std::set<scenes::ClutterType> kinds;
  for (const auto& c : s.scene.clutter) {
    EXPECT_TRUE(c.transient);
    kinds.insert(c.type);
  }
  EXPECT_EQ(kinds.size(), 4u);
}

TEST(GenerateStore, AisleGraphIsConnectedAndStartsAtTheEntrance) {
  const auto& g = Paper().scene.aisle_graph;
  ASSERT_FALSE(g.nodes.empty());
  std::vector<std::vector<int>> adj(g.nodes.size());
  for (const auto& e : g.edges) {
    adj[e.a].push_back(e.b);
    adj[e.b].push_back(e.a);
    EXPECT_GT(e.length_m, 0);
  }
  int entrance = -1;
  for (const auto& n : g.nodes) {
    if (n.kind == "entrance") {
      entrance = n.id;
    }
  }
  ASSERT_GE(entrance, 0);
  std::vector<bool> seen(g.nodes.size(), false);
  std::vector<int> stack{entrance};
  seen[entrance] = true;
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    for (int m : adj[n]) {
      if (!seen[m]) {
        seen[m] = true;
        stack.push_back(m);
      }
    }
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](bool b) { return b; }));
}

TEST(GenerateStore, StoreTooSmallForItsFixturesNamesTheField) {
  auto spec = LoadStoreSpec("paper-grocery", {"store.area_m2=25"});
  ASSERT_TRUE(spec.has_value());
  auto s = GenerateStore(*spec, 1);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find(
                "store.area_m2 = 25: store too small for its fixtures"),
            std::string::npos)
      << s.error().message;
}

TEST(GenerateStore, WarehouseIsTenTimesTheGroceryWithRacks) {
  auto spec = LoadStoreSpec("warehouse");
  ASSERT_TRUE(spec.has_value());
  auto s = GenerateStore(*spec, 1);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  const Vector2d size = s->scene.max_m() - s->scene.min_m();
  EXPECT_GE(size.x() * size.y(), 10 * 325.0);
  int racks = 0;
  for (const auto& f : s->scene.fixtures)
    racks += f.type == scenes::FixtureType::kRack;
  EXPECT_GE(racks, 8);
}

TEST(RouteOracle, RoutesAreShortestOnTheGraph) {
  // Property: the oracle's length equals its polyline and is never shorter than
  // the straight line; every route starts at the entrance.
  const auto& s = Paper();
  RouteOracle oracle(s.scene);
  for (const auto& n : s.scene.aisle_graph.nodes) {
    const GroundTruthRoute r = oracle.RouteTo(n.p_m);
    ASSERT_TRUE(r.reachable);
    EXPECT_NEAR(PolylineLength(r.polyline_m), r.length_m, 1e-6);
    EXPECT_GE(r.length_m + 1e-9, (n.p_m - s.scene.entrance.p_m).norm());
  }
}

}  // namespace
}  // namespace gist::generators
