#include "gist/semantic/search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace gist::semantic {
namespace {

const Ontology& Shipped() {
  static const Ontology* o = [] {
    auto loaded = Ontology::Load(Ontology::DefaultPath());
    if (!loaded) {
      ADD_FAILURE() << loaded.error().message;
      std::abort();
    }
    return new Ontology(std::move(*loaded));
  }();
  return *o;
}

Product MakeProduct(int id,
                    std::string name,
                    std::string brand,
                    std::string category,
                    double x,
                    double y,
                    bool sharp = true) {
  Product p;
  p.id = id;
  p.label.name = std::move(name);
  p.label.brand = std::move(brand);
  p.label.category = std::move(category);
  p.position_m = {x, y};
  p.access_m = {x, y - 0.5};
  p.sharp = sharp;
  p.count = 1;
  return p;
}

// A small store: labels spelt as a VLM might.
std::vector<Product> Store() {
  return {
      MakeProduct(0, "Laxmi Basmati Rice", "Laxmi", "Rice", 1, 1),
      MakeProduct(1, "Laxmi Chana Dal", "Laxmi", "Lentils & Pulses", 2, 1),
      MakeProduct(2, "Swad Toor Dal", "Swad", "dal", 3, 1),
      MakeProduct(3, "Deep Kabuli Chana", "Deep", "Beans", 4, 1),
      MakeProduct(4, "MDH Garam Masala", "MDH", "masala", 5, 3),
      MakeProduct(5, "Everest Chilli Powder", "Everest", "SPICES", 6, 3),
      MakeProduct(6, "Haldiram's Aloo Bhujia", "Haldiram's", "Namkeen", 7, 5),
      MakeProduct(7, "Haldiram's Soan Papdi", "Haldiram's", "Sweets", 8, 5),
      MakeProduct(8, "Britannia Good Day", "Britannia", "Biscuits", 9, 7),
      MakeProduct(9, "McVitie's Digestives", "McVitie's", "Cookies", 10, 7),
      MakeProduct(10, "Amul Paneer", "Amul", "Dairy", 11, 9),
      MakeProduct(11, "Dhampure Gud", "Dhampure", "Sugar & jaggery", 12, 1),
      MakeProduct(12, "Fortune Mustard Oil", "Fortune", "Cooking oils", 13, 3),
      MakeProduct(13, "Maggi Masala Noodles", "Maggi", "Noodles", 14, 5),
      MakeProduct(14, "Blurry Thing", "", "Rice", 15, 5, /*sharp=*/false),
  };
}

SearchAnswer Ask(const ProductSearch& s,
                 std::string_view q,
                 SearchOptions o = {}) {
  auto a = s.Search(q, o);
  EXPECT_TRUE(a.has_value()) << a.error().message;
  // Every answer serialises (valid UTF-8 even for absurd input).
  EXPECT_NO_THROW((void)ToJson(*a).dump());
  return a.has_value() ? *a : SearchAnswer{};
}

const SearchHit* FindHit(const SearchAnswer& a, std::string_view name) {
  for (const auto& h : a.hits)
    if (h.name == name) return &h;
  return nullptr;
}

TEST(ProductSearch, ExactNameMatchIsTheTarget) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "Laxmi Basmati Rice");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.status, SearchStatus::kFound);
  EXPECT_EQ(a.hits[0].name, "Laxmi Basmati Rice");
  EXPECT_EQ(a.hits[0].hit_class, HitClass::kExact);
  EXPECT_EQ(a.hits[0].reason, "exact name match");
  ASSERT_EQ(a.targets.size(), 1u);
  EXPECT_EQ(a.targets[0].kind, TargetKind::kProduct);
  EXPECT_EQ(a.targets[0].position_m, Eigen::Vector2d(1, 1));
}

TEST(ProductSearch, OnlySharpProductsAreTargets) {
  ProductSearch s(Shipped(), Store());
  EXPECT_EQ(s.products().size(), 14u);  // the blurry one is left out
  EXPECT_EQ(FindHit(Ask(s, "blurry thing"), "Blurry Thing"), nullptr);
  // With no sharp product at all, every product is searched.
  std::vector<Product> blurry = {
      MakeProduct(0, "Blurry Thing", "", "Rice", 0, 0, false)};
  ProductSearch s2(Shipped(), blurry);
  EXPECT_NE(FindHit(Ask(s2, "blurry thing"), "Blurry Thing"), nullptr);
}

TEST(ProductSearch, MisspeltNamesFindTheProduct) {
  ProductSearch s(Shipped(), Store());
  SearchAnswer a = Ask(s, "basmtai rice");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Laxmi Basmati Rice");
  EXPECT_EQ(a.hits[0].hit_class, HitClass::kExact);
  EXPECT_EQ(a.hits[0].reason, "fuzzy match for 'basmtai'");
  a = Ask(s, "garam masaal");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "MDH Garam Masala");
  a = Ask(s, "digestvies");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "McVitie's Digestives");
}

TEST(ProductSearch, TransliterationsFindTheProduct) {
  ProductSearch s(Shipped(), Store());
  SearchAnswer a = Ask(s, "channa daal");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Laxmi Chana Dal");
  EXPECT_EQ(a.hits[0].hit_class, HitClass::kExact);
  a = Ask(s, "jaggery");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Dhampure Gud");
  a = Ask(s, "gur");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Dhampure Gud");
}

TEST(ProductSearch, BrandOnlyQueryListsTheBrand) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "haldirams");
  EXPECT_EQ(a.intent, SearchIntent::kBrand);
  ASSERT_EQ(a.hits.size(), 2u);
  for (const auto& h : a.hits) {
    EXPECT_EQ(h.brand, "Haldiram's");
    EXPECT_EQ(h.hit_class, HitClass::kExact);
    EXPECT_EQ(h.reason, "brand match: Haldiram's");
  }
}

TEST(ProductSearch, SameProductOtherBrandIsTheAlternative) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "Laxmi toor dal");
  const SearchHit* swad = FindHit(a, "Swad Toor Dal");
  ASSERT_NE(swad, nullptr);
  EXPECT_EQ(swad->hit_class, HitClass::kAlternative);
  EXPECT_EQ(swad->reason, "same product, different brand");
  ASSERT_EQ(a.targets.size(), 1u);
  EXPECT_EQ(a.targets[0].kind, TargetKind::kProduct);
  EXPECT_EQ(a.hits[a.targets[0].hit].name, "Swad Toor Dal");
  // Another product of the same brand is at most an alternative.
  const SearchHit* rice = FindHit(a, "Laxmi Basmati Rice");
  ASSERT_NE(rice, nullptr);
  EXPECT_EQ(rice->hit_class, HitClass::kRelated);
  EXPECT_EQ(rice->reason, "same brand, different product");
}

TEST(ProductSearch, CategoryOnlyQueries) {
  ProductSearch s(Shipped(), Store());
  SearchAnswer a = Ask(s, "dal");
  EXPECT_EQ(a.intent, SearchIntent::kCategory);
  EXPECT_EQ(a.category, "lentils");
  const SearchHit* chana = FindHit(a, "Laxmi Chana Dal");
  ASSERT_NE(chana, nullptr);
  EXPECT_EQ(chana->hit_class, HitClass::kExact);
  const SearchHit* toor = FindHit(a, "Swad Toor Dal");
  ASSERT_NE(toor, nullptr);
  EXPECT_EQ(toor->hit_class, HitClass::kExact);
  // Beans share the zone, not the category.
  const SearchHit* beans = FindHit(a, "Deep Kabuli Chana");
  ASSERT_NE(beans, nullptr);
  EXPECT_EQ(beans->hit_class, HitClass::kRelated);
  a = Ask(s, "spices");
  EXPECT_EQ(a.zone, "spices");
  ASSERT_NE(FindHit(a, "MDH Garam Masala"), nullptr);
  ASSERT_NE(FindHit(a, "Everest Chilli Powder"), nullptr);
  EXPECT_EQ(FindHit(a, "Everest Chilli Powder")->hit_class, HitClass::kExact);
  EXPECT_EQ(FindHit(a, "Laxmi Basmati Rice"), nullptr);
}

TEST(ProductSearch, VeganProteinResolvesThroughAttributes) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "vegan protein");
  EXPECT_EQ(a.intent, SearchIntent::kAttribute);
  EXPECT_EQ(a.attributes, (std::vector<std::string>{"vegan", "protein"}));
  EXPECT_EQ(a.zone, "lentils_beans_pulses");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].hit_class, HitClass::kAlternative);
  EXPECT_EQ(a.hits[0].reason, "attribute: vegan + protein");
  EXPECT_EQ(a.hits[0].zone, "lentils_beans_pulses");
  // Paneer has protein but is not vegan: related at most.
  const SearchHit* paneer = FindHit(a, "Amul Paneer");
  ASSERT_NE(paneer, nullptr);
  EXPECT_EQ(paneer->hit_class, HitClass::kRelated);
  EXPECT_EQ(paneer->reason, "attribute: protein");
  EXPECT_EQ(FindHit(a, "Britannia Good Day"), nullptr);
  EXPECT_EQ(a.targets[0].kind, TargetKind::kProduct);
}

TEST(ProductSearch, SomethingSpicy) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "something spicy");
  EXPECT_EQ(a.intent, SearchIntent::kAttribute);
  EXPECT_EQ(a.attributes, std::vector<std::string>{"spicy"});
  ASSERT_NE(FindHit(a, "Everest Chilli Powder"), nullptr);
  EXPECT_EQ(FindHit(a, "Britannia Good Day"), nullptr);
}

TEST(ProductSearch, BiryaniIngredientsDecompose) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "biryani ingredients");
  EXPECT_EQ(a.intent, SearchIntent::kDish);
  EXPECT_EQ(a.dish, "biryani");
  const Dish* dish = nullptr;
  for (const Dish& d : Shipped().dishes())
    if (d.id == "biryani") dish = &d;
  ASSERT_NE(dish, nullptr);
  ASSERT_EQ(a.targets.size(), dish->ingredients.size());
  bool rice = false, zone_estimate = false;
  for (const SearchTarget& t : a.targets) {
    if (t.label == "basmati rice") {
      rice = true;
      ASSERT_EQ(t.kind, TargetKind::kProduct);
      EXPECT_EQ(a.hits[t.hit].name, "Laxmi Basmati Rice");
      EXPECT_EQ(a.hits[t.hit].ingredient, "basmati rice");
    }
    // No ghee on this map, but the oils zone has mustard oil.
    if (t.label == "ghee") {
      EXPECT_EQ(t.zone, "oils_ghee");
      EXPECT_NE(t.kind, TargetKind::kNone);
      zone_estimate = zone_estimate || t.kind == TargetKind::kZone;
    }
  }
  EXPECT_TRUE(rice);
  EXPECT_TRUE(zone_estimate);
  EXPECT_NE(a.status, SearchStatus::kNotFound);
}

TEST(ProductSearch, WhatDoINeedForPavBhaji) {
  ProductSearch s(Shipped(), Store());
  const SearchAnswer a = Ask(s, "what do I need for pav bhaji?");
  EXPECT_EQ(a.intent, SearchIntent::kDish);
  EXPECT_EQ(a.dish, "pav_bhaji");
  EXPECT_GE(a.targets.size(), 5u);
}

TEST(ProductSearch, ZoneFallbackWhenTheProductIsNotMapped) {
  ZoneMap zones;
  zones.zone_ids = {"lentils_beans_pulses"};
  ZoneSummary z;
  z.id = "lentils_beans_pulses";
  z.has_fallback = true;
  z.fallback_m = {5.5, 2.5};
  zones.zones.push_back(z);
  // No moong dal on the map; the lentils zone is.
  ProductSearch s(Shipped(), Store(), &zones);
  const SearchAnswer a = Ask(s, "moong dal");
  EXPECT_EQ(a.zone, "lentils_beans_pulses");
  ASSERT_EQ(a.targets.size(), 1u);
  EXPECT_EQ(a.targets[0].kind, TargetKind::kZone);
  EXPECT_EQ(a.targets[0].position_m, Eigen::Vector2d(5.5, 2.5));
  EXPECT_EQ(a.targets[0].reason,
            "not on the map; its zone Lentils, beans & pulses is here");
  EXPECT_EQ(a.status, SearchStatus::kZoneEstimate);
  // Without a zone map: the nearest same-category product stands in.
  ProductSearch bare(Shipped(), Store());
  const SearchAnswer b = Ask(bare, "moong dal");
  EXPECT_EQ(b.targets[0].kind, TargetKind::kProduct);
  // Nothing of the zone mapped at all: the ontology still names the zone.
  std::vector<Product> only_rice = {
      MakeProduct(0, "Laxmi Basmati Rice", "Laxmi", "Rice", 1, 1)};
  ProductSearch rice(Shipped(), only_rice);
  const SearchAnswer c = Ask(rice, "frozen samosa");
  EXPECT_EQ(c.zone, "frozen");
  EXPECT_EQ(c.targets[0].kind, TargetKind::kNone);
  EXPECT_EQ(c.status, SearchStatus::kNotFound);
}

TEST(ProductSearch, AbsurdInputIsACleanAnswer) {
  ProductSearch s(Shipped(), Store());
  SearchAnswer a = Ask(s, "");
  EXPECT_EQ(a.status, SearchStatus::kInvalidQuery);
  EXPECT_TRUE(a.hits.empty());
  EXPECT_EQ(a.message, "empty query: nothing to search for");
  a = Ask(s, "   \t ");
  EXPECT_EQ(a.status, SearchStatus::kInvalidQuery);
  a = Ask(s, "!!!???");
  EXPECT_EQ(a.status, SearchStatus::kInvalidQuery);
  // 10 kB: truncated to 256 characters, and said so.
  std::string big;
  while (big.size() < 10240) big += "basmati rice ";
  a = Ask(s, big);
  EXPECT_TRUE(a.truncated);
  EXPECT_EQ(a.query.size(), 256u);
  ASSERT_FALSE(a.notes.empty());
  EXPECT_EQ(a.notes[0], "query truncated to 256 of 10244 characters");
  // Control characters are blanks.
  a = Ask(s, std::string("\x01\x02toor\ndal\x7f", 12));
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Swad Toor Dal");
  // Non-ASCII letters are ignored; alone they leave nothing.
  a = Ask(s, "\xe0\xa4\xa6\xe0\xa4\xbe\xe0\xa4\xb2");  // "दाल"
  EXPECT_EQ(a.status, SearchStatus::kInvalidQuery);
  EXPECT_NE(
      std::find(a.notes.begin(), a.notes.end(), "non-ASCII characters ignored"),
      a.notes.end());
  a = Ask(s, "toor dal \xe2\x9c\x93");
  ASSERT_FALSE(a.hits.empty());
  EXPECT_EQ(a.hits[0].name, "Swad Toor Dal");
  // Invalid UTF-8 does not break the JSON.
  a = Ask(s, "\xff\xfe dal");
  EXPECT_FALSE(a.hits.empty());
  // Nothing like it anywhere.
  a = Ask(s, "xqzvbnm");
  EXPECT_EQ(a.status, SearchStatus::kNotFound);
  EXPECT_TRUE(a.hits.empty());
}

TEST(SearchOptions, ValidateNamesTheField) {
  EXPECT_TRUE(SearchOptions{}.Validate().has_value());
  SearchOptions o;
  o.max_results = 0;
  auto s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message, "search.max_results = 0: must be in [1, 1000]");
  ProductSearch search(Shipped(), Store());
  EXPECT_FALSE(search.Search("dal", o).has_value());
}

TEST(SearchOptions, JsonRoundTripAndUnknownKeys) {
  SearchOptions o;
  auto back = SearchOptionsFromJson(ToJson(o), "search");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto bad = SearchOptionsFromJson({{"max_resutls", 3}}, "search");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("search.max_resutls: unknown key"),
            std::string::npos)
      << bad.error().message;
}

TEST(ProductSearch, MaxResultsCapsTheHits) {
  ProductSearch s(Shipped(), Store());
  SearchOptions o;
  o.max_results = 2;
  EXPECT_LE(Ask(s, "vegan", o).hits.size(), 2u);
}

}  // namespace
}  // namespace gist::semantic

namespace gist::semantic {
namespace {

// An organic variant stands in an aisle of its own: for the plain product the
// zone's fallback is the better target; asked for organic, it is the answer.
TEST(ProductSearch, AStandInFromAnotherZoneGivesWayToTheZoneFallback) {
  ZoneMap zones;
  zones.zone_ids = {"lentils_beans_pulses", "organic"};
  for (const auto& [id, x] :
       {std::pair<std::string, double>{"lentils_beans_pulses", 2.5},
        {"organic", 20.0}}) {
    ZoneSummary z;
    z.id = id;
    z.has_fallback = true;
    z.fallback_m = {x, 2.5};
    zones.zones.push_back(z);
  }
  std::vector<Product> store = {
      MakeProduct(0, "Laxmi Chana Dal", "Laxmi", "Lentils", 2, 1),
      MakeProduct(
          1, "24 Mantra Organic Urad Dal", "24 Mantra", "Organic", 20, 1)};
  ProductSearch s(Shipped(), store, &zones);
  ASSERT_EQ(s.ZoneOfProduct(1), "organic");
  const SearchAnswer a = Ask(s, "Laxmi urad dal");
  ASSERT_EQ(a.targets.size(), 1u);
  const SearchHit* organic = FindHit(a, "24 Mantra Organic Urad Dal");
  ASSERT_NE(organic, nullptr);
  EXPECT_EQ(organic->hit_class, HitClass::kAlternative);
  EXPECT_EQ(a.targets[0].kind, TargetKind::kZone);
  EXPECT_EQ(a.targets[0].zone, "lentils_beans_pulses");
  const SearchAnswer b = Ask(s, "organic urad dal");
  ASSERT_EQ(b.targets.size(), 1u);
  EXPECT_EQ(b.targets[0].kind, TargetKind::kProduct);
}

}  // namespace
}  // namespace gist::semantic
