#include "gist/scenes/scene.h"

#include <gtest/gtest.h>

#include "gist/scenes/embedded_data.h"

namespace gist::scenes {
namespace {

Scene SmallScene() {
  Scene s;
  s.preset = "t";
  s.seed = 9;
  s.spec = {{"format_version", 1}};
  s.outline_m = {{0, 0}, {4, 0}, {4, 3}, {0, 3}};
  s.entrance = {{1, 0.4}, 1.5707963267948966};
  s.zones = {{"spices", "Spices & masalas", {200, 40, 40}}};
  Fixture f;
  f.id = "F000";
  f.type = FixtureType::kGondola;
  f.name = "gondola 1";
  f.min_m = {1, 1};
  f.max_m = {2, 2};
  f.shelf_heights_m = {0.1, 0.5};
  f.faces = {{{1, 1}, {1, 2}, {-1, 0}, "spices"}};
  s.fixtures = {f};
  s.placements = {
      {"sku-000001", "F000", 0, 1, 0.2, 2, 0.14, {1, 1.27, 0.6}, "spices"}};
  s.clutter = {{"C000",
                ClutterType::kCart,
                {3, 1},
                {0.9, 0.55},
                0.3,
                1.0,
                {1, 2, 3},
                true}};
  s.aisle_graph.nodes = {{0, {1, 0.4}, "entrance"}, {1, {1, 2.5}, "end"}};
  s.aisle_graph.edges = {{0, 1, 2.1}};
  Scenario sc;
  sc.id = "s01";
  sc.target = "Laxmi Chana Dal";
  sc.route_m = {{1, 0.4}, {1, 2}};
  s.scenarios = {sc};
  s.probes = {{"Ragi", "sku-000002", true, true}};
  return s;
}

TEST(Scene, JsonRoundTripIsExact) {
  const Scene s = SmallScene();
  const std::string text = SceneToText(s);
  auto back = SceneFromJson(nlohmann::json::parse(text), "mem");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(SceneToText(*back), text);
  EXPECT_EQ(back->fixtures[0].type, FixtureType::kGondola);
  EXPECT_EQ(back->placements[0].position_m.y(), 1.27);
  EXPECT_EQ(back->min_m(), Eigen::Vector2d(0, 0));
  EXPECT_EQ(back->max_m(), Eigen::Vector2d(4, 3));
}

TEST(Scene, WrongFormatVersionIsRejected) {
  nlohmann::json j = SceneToJson(SmallScene());
  j["format_version"] = 99;
  auto back = SceneFromJson(j, "scene.json");
  ASSERT_FALSE(back.has_value());
  EXPECT_NE(back.error().message.find("scene.json: format_version must be 1"),
            std::string::npos);
}

TEST(Scene, MissingFieldIsAParseErrorNamingTheSource) {
  nlohmann::json j = SceneToJson(SmallScene());
  j.erase("fixtures");
  auto back = SceneFromJson(j, "scene.json");
  ASSERT_FALSE(back.has_value());
  EXPECT_EQ(back.error().code, ErrorCode::kParse);
  EXPECT_NE(back.error().message.find("scene.json"), std::string::npos);
}

TEST(Catalogue, RoundTripAndDuplicateIdsRejected) {
  Catalogue c;
  Sku a;
  a.id = "sku-1";
  a.name = "Okra";
  a.packaging = Packaging::kLoose;
  c.skus = {a};
  auto back = CatalogueFromJson(CatalogueToJson(c), "c.json");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->skus[0].packaging, Packaging::kLoose);
  EXPECT_EQ(back->Find("sku-1")->name, "Okra");
  c.skus.push_back(a);
  auto dup = CatalogueFromJson(CatalogueToJson(c), "c.json");
  ASSERT_FALSE(dup.has_value());
  EXPECT_NE(dup.error().message.find("duplicate id 'sku-1'"),
            std::string::npos);
}

TEST(EmbeddedData, HoldsPresetsZonesAndScenarios) {
  for (const char* f : {"presets/paper-grocery.json",
                        "presets/ci-small.json",
                        "presets/warehouse.json",
                        "zones.json",
                        "scenarios/paper.json",
                        "catalogue/grocery.json"}) {
    EXPECT_TRUE(EmbeddedFile(f).has_value()) << f;
  }
  const auto zones = nlohmann::json::parse(*EmbeddedFile("zones.json"));
  EXPECT_EQ(zones["zones"].size(), 18u);
  const auto paper =
      nlohmann::json::parse(*EmbeddedFile("scenarios/paper.json"));
  EXPECT_EQ(paper["scenarios"].size(), 15u);
  EXPECT_EQ(paper["probes"].size(), 10u);
  EXPECT_FALSE(EmbeddedFile("nope.json").has_value());
}

}  // namespace
}  // namespace gist::scenes

namespace gist::scenes {
namespace {

TEST(Scene, TypeNamesMatchTheirJsonSpelling) {
  for (auto t :
       {FixtureType::kWallShelf, FixtureType::kEndCap, FixtureType::kRail}) {
    EXPECT_EQ(nlohmann::json(FixtureTypeName(t)), SceneToJson([&] {
                Scene s;
                Fixture f;
                f.type = t;
                s.fixtures = {f};
                return s;
              }())["fixtures"][0]["type"]);
  }
  EXPECT_EQ(ClutterTypeName(ClutterType::kCrateStack), "crate_stack");
  EXPECT_EQ(ClutterTypeName(ClutterType::kPromoDisplay), "promo_display");
}

}  // namespace
}  // namespace gist::scenes
