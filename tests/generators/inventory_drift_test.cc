#include "gist/generators/inventory_drift.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "common/cached_store.h"
#include "gist/scenes/scene.h"

namespace gist::generators {
namespace {

const GeneratedStore& Store() { return test_support::CachedStore("ci-small"); }

TEST(InventoryDriftOptions, DefaultsValidateRoundTripAndUnknownKeys) {
  InventoryDriftOptions o;
  EXPECT_TRUE(o.Validate());
  auto back = InventoryDriftOptionsFromJson(ToJson(o), "drift");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto unknown = InventoryDriftOptionsFromJson({{"moved", 0.1}}, "drift");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("drift.moved"), std::string::npos);
  auto too_much = InventoryDriftOptionsFromJson(
      {{"moved_fraction", 0.6}, {"out_of_stock_fraction", 0.6}}, "drift");
  ASSERT_FALSE(too_much);
  EXPECT_NE(too_much.error().message.find("sum"), std::string::npos);
  DriftWalkOptions w;
  EXPECT_TRUE(w.Validate());
  auto wb = DriftWalkOptionsFromJson(ToJson(w), "walk");
  ASSERT_TRUE(wb);
  EXPECT_EQ(ToJson(*wb), ToJson(w));
  auto bad = DriftWalkOptionsFromJson({{"frames", 0}}, "walk");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("frames = 0"), std::string::npos);
}

TEST(InventoryDrift, ChangesTheRequestedSharesAndKeepsTheRest) {
  const scenes::Scene& scene = Store().scene;
  const scenes::Catalogue& cat = Store().catalogue;
  InventoryDriftOptions o;
  o.moved_fraction = 0.2;
  o.out_of_stock_fraction = 0.1;
  o.substituted_fraction = 0.1;
  auto d = ApplyInventoryDrift(scene, cat, o, 7);
  ASSERT_TRUE(d) << d.error().message;
  const int n = static_cast<int>(scene.placements.size());
  ASSERT_GT(n, 20);
  // Counts within rounding (moves come in pairs).
  EXPECT_NEAR(d->moved, 0.2 * n, 2.0);
  EXPECT_NEAR(d->substituted, 0.1 * n, 1.0);
  EXPECT_NEAR(d->out_of_stock, 0.1 * n, 1.0);
  EXPECT_EQ(static_cast<int>(d->scene.placements.size()), n - d->out_of_stock);
  // Every placement is stocked with a catalogue SKU that fits its slot.
  std::set<std::string> targets;
  for (const auto& s : scene.scenarios) targets.insert(s.sku_id);
  std::map<std::pair<std::string, double>, std::string> before;
  for (const auto& p : scene.placements)
    before[{p.fixture_id + "/" + std::to_string(p.face) + "/" +
                std::to_string(p.level),
            p.offset_m}] = p.sku_id;
  int changed = 0;
  for (const auto& p : d->scene.placements) {
    const scenes::Sku* sku = cat.Find(p.sku_id);
    ASSERT_NE(sku, nullptr);
    EXPECT_GE(p.facings, 1);
    EXPECT_NEAR(p.width_m, p.facings * sku->width_m, 1e-9);
    EXPECT_EQ(p.zone, sku->zone);
    const auto it = before.find({p.fixture_id + "/" + std::to_string(p.face) +
                                     "/" + std::to_string(p.level),
                                 p.offset_m});
    ASSERT_NE(it, before.end()) << "a placement left its slot";
    if (it->second != p.sku_id) {
      ++changed;
      EXPECT_FALSE(targets.count(it->second)) << "a scenario target changed";
    }
  }
  EXPECT_NEAR(changed, d->moved + d->substituted, 2.0);
  // Deterministic for a seed, different for another.
  auto again = ApplyInventoryDrift(scene, cat, o, 7);
  ASSERT_TRUE(again);
  EXPECT_EQ(scenes::SceneToText(again->scene), scenes::SceneToText(d->scene));
  auto other = ApplyInventoryDrift(scene, cat, o, 8);
  ASSERT_TRUE(other);
  EXPECT_NE(scenes::SceneToText(other->scene), scenes::SceneToText(d->scene));
}

TEST(InventoryDrift, NoDriftIsTheSameScene) {
  InventoryDriftOptions none;
  none.moved_fraction = none.out_of_stock_fraction = none.substituted_fraction =
      0;
  auto d = ApplyInventoryDrift(Store().scene, Store().catalogue, none, 1);
  ASSERT_TRUE(d);
  EXPECT_EQ(scenes::SceneToText(d->scene), scenes::SceneToText(Store().scene));
  EXPECT_EQ(d->moved + d->out_of_stock + d->substituted, 0);
}

}  // namespace
}  // namespace gist::generators
