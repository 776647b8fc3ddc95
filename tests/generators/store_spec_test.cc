#include "gist/generators/store_spec.h"

#include <gtest/gtest.h>

namespace gist::generators {
namespace {

TEST(StoreSpec, DefaultsValidate) {
  EXPECT_TRUE(StoreSpec{}.Validate().has_value());
}

TEST(StoreSpec, JsonRoundTripKeepsEveryField) {
  StoreSpec spec;
  spec.store.area_m2 = 410;
  spec.aisles.cross_aisle = false;
  spec.front.checkouts = 3;
  spec.catalogue.sku_count = 900;
  const nlohmann::json j = ToJson(spec);
  auto back = StoreSpecFromJson(j, "mem");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), j);
}

TEST(StoreSpec, UnknownKeysAreRejectedByName) {
  auto a = StoreSpecFromJson(
      {{"format_version", 1}, {"aisles", {{"widht_min_m", 1}}}}, "s.json");
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().message, "s.json: aisles.widht_min_m: unknown key");
  auto b =
      StoreSpecFromJson({{"format_version", 1}, {"colour", "red"}}, "s.json");
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().message, "s.json: colour: unknown key");
}

TEST(StoreSpec, OutOfRangeValuesNameTheField) {
  auto a = StoreSpecFromJson(
      {{"format_version", 1}, {"aisles", {{"width_min_m", -1}}}}, "s.json");
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().message,
            "s.json: aisles.width_min_m = -1: must be in [0.6, 4]");
  auto b =
      StoreSpecFromJson({{"format_version", 1}, {"kind", "mall"}}, "s.json");
  ASSERT_FALSE(b.has_value());
  EXPECT_NE(b.error().message.find("kind"), std::string::npos);
}

TEST(StoreSpec, FormatVersionIsRequired) {
  auto a = StoreSpecFromJson(nlohmann::json::object(), "s.json");
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().message,
            "s.json: format_version: required key is missing");
}

TEST(StoreSpec, EveryPresetLoadsAndOverridesApply) {
  const auto names = PresetNames();
  EXPECT_EQ(
      names,
      (std::vector<std::string>{"ci-small", "paper-grocery", "warehouse"}));
  for (const auto& n : names) {
    auto spec = LoadStoreSpec(n);
    ASSERT_TRUE(spec.has_value()) << n << ": " << spec.error().message;
    EXPECT_EQ(spec->name, n);
  }
  auto o = LoadStoreSpec("ci-small",
                         {"store.area_m2=90", "catalogue.sku_count=600"});
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->store.area_m2, 90);
  EXPECT_EQ(o->catalogue.sku_count, 600);
  auto bad = LoadStoreSpec("ci-small", {"store.aera_m2=90"});
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("store.aera_m2: unknown key"),
            std::string::npos);
}

TEST(StoreSpec, UnknownPresetListsTheKnownOnes) {
  auto s = LoadStoreSpec("paper-grocer");
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("paper-grocery"), std::string::npos);
}

}  // namespace
}  // namespace gist::generators
