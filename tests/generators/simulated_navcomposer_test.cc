#include "gist/generators/simulated_navcomposer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/cached_store.h"

namespace gist::generators {
namespace {

using instructions::ActionFrame;
using instructions::NavAction;

// A frame 1.6 m from a point, looking at it, from a direction whose sight
// line is free floor on the truth grid.
ActionFrame Facing(const generators::GeneratedStore& store,
                   const Eigen::Vector2d& p) {
  ActionFrame f;
  f.action = NavAction::kForward;
  for (int k = 0; k < 16; ++k) {
    const double a = k * M_PI / 8.0;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    bool free = true;
    for (double t = 0.6; t <= 1.6 && free; t += 0.05) {
      const Eigen::Vector2i c = store.occupancy.CellOf(p + t * d);
      free = store.occupancy.Contains(c.x(), c.y()) &&
             store.occupancy.at(c.x(), c.y()) == map::Cell::kFree;
    }
    if (!free) continue;
    f.position_m = p + 1.6 * d;
    f.heading_rad = std::atan2(-d.y(), -d.x());
    return f;
  }
  ADD_FAILURE() << "no free direction";
  return f;
}

TEST(ColourName, NearestNamedColour) {
  EXPECT_EQ(ColourName({200, 40, 40}), "red");
  EXPECT_EQ(ColourName({230, 180, 20}), "yellow");
  EXPECT_EQ(ColourName({40, 80, 200}), "blue");
}

TEST(SimulatedFrameDescriber, NamesTheCartItLooksAt) {
  const auto& store = test_support::CachedStore("ci-small", 1);
  auto vlm = SimulatedFrameDescriber::Create(store.scene, store.catalogue, {});
  ASSERT_TRUE(vlm) << vlm.error().message;
  int cart = -1;
  for (size_t i = 0; i < store.scene.clutter.size(); ++i)
    if (store.scene.clutter[i].type == scenes::ClutterType::kCart)
      cart = static_cast<int>(i);
  ASSERT_GE(cart, 0);
  const ActionFrame f = Facing(store, store.scene.clutter[cart].center_m);
  auto seen = (*vlm)->Describe({f}, "no such product");
  ASSERT_TRUE(seen) << seen.error().message;
  ASSERT_EQ(seen->size(), 1u);
  ASSERT_FALSE((*seen)[0].empty());
  EXPECT_EQ((*seen)[0][0].phrase, "shopping cart");
  EXPECT_LT(std::abs((*seen)[0][0].image_x), 0.5);  // in the middle
  for (const auto& o : (*seen)[0]) EXPECT_FALSE(o.is_target);
  // Deterministic.
  auto again = (*vlm)->Describe({f}, "no such product");
  ASSERT_TRUE(again);
  ASSERT_EQ(again->at(0).size(), seen->at(0).size());
  for (size_t i = 0; i < seen->at(0).size(); ++i) {
    EXPECT_EQ(again->at(0)[i].phrase, seen->at(0)[i].phrase);
    EXPECT_EQ(again->at(0)[i].salience, seen->at(0)[i].salience);
  }
}

TEST(SimulatedFrameDescriber, FlagsTheTargetProductAndPhrasesProducts) {
  const auto& store = test_support::CachedStore("ci-small", 1);
  auto vlm = SimulatedFrameDescriber::Create(store.scene, store.catalogue, {});
  ASSERT_TRUE(vlm);
  // A placement at eye height.
  const scenes::Placement* pl = nullptr;
  for (const auto& p : store.scene.placements)
    if (p.level >= 2 && p.facings >= 2) {
      pl = &p;
      break;
    }
  ASSERT_NE(pl, nullptr);
  const scenes::Sku* sku = store.catalogue.Find(pl->sku_id);
  ASSERT_NE(sku, nullptr);
  const scenes::Fixture* fx = store.scene.FindFixture(pl->fixture_id);
  ASSERT_NE(fx, nullptr);
  const auto& face = fx->faces[pl->face];
  ActionFrame f;
  f.position_m = pl->position_m.head<2>() + 1.2 * face.normal;
  f.heading_rad = std::atan2(-face.normal.y(), -face.normal.x());
  auto seen = (*vlm)->Describe({f}, sku->name);
  ASSERT_TRUE(seen);
  ASSERT_FALSE(seen->at(0).empty());
  EXPECT_TRUE(seen->at(0)[0].is_target);
  EXPECT_EQ(seen->at(0)[0].phrase, sku->name);
  const std::string phrase = (*vlm)->PhraseOf(1);  // placement 0
  EXPECT_NE(phrase.find(" of "), std::string::npos) << phrase;
  EXPECT_EQ((*vlm)->PhraseOf(kFloorId), "");
}

TEST(SimulatedDescriberOptions, JsonRoundTripAndErrors) {
  EXPECT_TRUE(SimulatedDescriberOptions{}.Validate());
  SimulatedDescriberOptions o;
  o.width = 160;
  auto back = SimulatedDescriberOptionsFromJson(ToJson(o), "vlm");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto bad = SimulatedDescriberOptionsFromJson({{"widht", 3}}, "vlm");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("widht"), std::string::npos);
  bad = SimulatedDescriberOptionsFromJson({{"max_objects", 0}}, "vlm");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("max_objects"), std::string::npos);
}

}  // namespace
}  // namespace gist::generators
