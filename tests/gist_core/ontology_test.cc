#include "gist/semantic/ontology.h"

#include <gtest/gtest.h>

#include <set>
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

std::string CategoryOf(std::string_view text) {
  const CategoryMatch m = Shipped().Resolve(text);
  return m.category >= 0 ? Shipped().categories()[m.category].id : "";
}

std::string ZoneOf(std::string_view text) {
  const CategoryMatch m = Shipped().Resolve(text);
  return m.zone >= 0 ? Shipped().zones()[m.zone].id : "";
}

// A minimal valid ontology for the misuse tests.
nlohmann::json Minimal() {
  return nlohmann::json::parse(R"({
    "format_version": 1,
    "zones": [{"id": "lentils_beans_pulses", "name": "Lentils, beans & pulses"}],
    "attributes": [{"id": "vegan"}],
    "categories": [{"id": "lentils", "name": "Lentils & dals",
                    "zone": "lentils_beans_pulses", "synonyms": ["dal"],
                    "attributes": ["vegan"], "product_types": ["Toor Dal"]}],
    "dishes": [{"id": "dal_tadka", "name": "Dal tadka",
                "ingredients": ["toor dal"]}]
  })");
}

TEST(Ontology, ShippedFileLoadsWithEighteenZones) {
  const Ontology& o = Shipped();
  EXPECT_EQ(o.zones().size(), 18u);
  // The store catalogue's 51 categories (scenes/data/catalogue/grocery.json).
  EXPECT_EQ(o.categories().size(), 51u);
  EXPECT_GE(o.dishes().size(), 13u);
  EXPECT_GE(o.attributes().size(), 12u);
}

TEST(Ontology, EveryCategoryIsConsistent) {
  const Ontology& o = Shipped();
  std::set<std::string> zones_used;
  for (size_t i = 0; i < o.categories().size(); ++i) {
    const OntologyCategory& c = o.categories()[i];
    ASSERT_GE(c.zone, 0) << c.id;
    ASSERT_LT(c.zone, static_cast<int>(o.zones().size())) << c.id;
    zones_used.insert(o.zones()[c.zone].id);
    // Its own name, id and every synonym and product type resolve to it (or,
    // for a shared word, at least to its zone).
    EXPECT_EQ(o.Resolve(c.name).category, static_cast<int>(i)) << c.name;
    for (const auto& s : c.synonyms)
      EXPECT_EQ(o.Resolve(s).zone, c.zone) << c.id << ": " << s;
    for (const auto& t : c.product_types)
      EXPECT_EQ(o.Resolve(t.name).category, static_cast<int>(i))
          << c.id << ": " << t.name;
    for (int a : c.attributes)
      EXPECT_LT(a, static_cast<int>(o.attributes().size()));
  }
  // Every zone but Organic (where organic variants of any category stand)
  // has a category.
  EXPECT_EQ(zones_used.size(), 17u);
  EXPECT_EQ(zones_used.count("organic"), 0u);
}

TEST(Ontology, CatalogueSpellingsResolve) {
  EXPECT_EQ(CategoryOf("Lentils & Pulses"), "lentils");
  EXPECT_EQ(CategoryOf("lentils and pulses"), "lentils");
  EXPECT_EQ(CategoryOf("dal"), "lentils");
  EXPECT_EQ(ZoneOf("Pulses"), "lentils_beans_pulses");
  EXPECT_EQ(ZoneOf("SPICES"), "spices");
  EXPECT_EQ(ZoneOf("masala"), "spices");
  EXPECT_EQ(CategoryOf("Namkeen"), "namkeen");
  EXPECT_EQ(CategoryOf("Biscuits and Cookies"), "biscuits");
  EXPECT_EQ(CategoryOf("COOKIES"), "biscuits");
  EXPECT_EQ(CategoryOf("cookie"), "biscuits");
  EXPECT_EQ(ZoneOf("Frozen"), "frozen");
}

TEST(Ontology, TransliterationsResolve) {
  EXPECT_EQ(CategoryOf("daal"), "lentils");
  EXPECT_EQ(CategoryOf("dhal"), "lentils");
  EXPECT_EQ(Shipped().Resolve("daal").kind, MatchKind::kTransliteration);
  EXPECT_EQ(CategoryOf("channa dal"), "lentils");
  EXPECT_EQ(CategoryOf("kabuli channa"), "beans");
  EXPECT_EQ(CategoryOf("gud"), "sugar_jaggery");
  EXPECT_EQ(CategoryOf("gur"), "sugar_jaggery");
  EXPECT_EQ(CategoryOf("jaggery"), "sugar_jaggery");
  EXPECT_EQ(CategoryOf("aata"), "flours");
  // Not in the variant list: the phonetic key meets it (aa → a, dh → d).
  EXPECT_EQ(CategoryOf("moong dhaal"), "lentils");
  EXPECT_EQ(CategoryOf("zeera"), "whole_spices");
}

TEST(Ontology, ProductTypeWordsImplyTheCategory) {
  EXPECT_EQ(CategoryOf("chana dal"), "lentils");
  EXPECT_EQ(CategoryOf("basmati"), "rice");
  EXPECT_EQ(CategoryOf("digestive"), "biscuits");
  EXPECT_EQ(CategoryOf("Laxmi Extra Long Basmati Rice"), "rice");
  EXPECT_EQ(Shipped().Resolve("Laxmi Toor Dal").kind, MatchKind::kContained);
}

TEST(Ontology, MisspellingsResolveByEditDistance) {
  const CategoryMatch m = Shipped().Resolve("basmtai");
  EXPECT_EQ(m.kind, MatchKind::kFuzzy);
  ASSERT_GE(m.category, 0);
  EXPECT_EQ(Shipped().categories()[m.category].id, "rice");
  ASSERT_EQ(m.corrections.size(), 1u);
  EXPECT_EQ(m.corrections[0].first, "basmtai");
  EXPECT_EQ(m.corrections[0].second, "basmati");
  EXPECT_EQ(CategoryOf("pickels"), "pickles");
  // Too far from anything: unresolved, not a wild guess.
  EXPECT_EQ(Shipped().Resolve("xqzvbnm").kind, MatchKind::kNone);
  EXPECT_EQ(Shipped().Resolve("").kind, MatchKind::kNone);
}

TEST(EditDistance, CountsTranspositionsAsOne) {
  EXPECT_EQ(EditDistance("basmati", "basmtai", 3), 1);  // at ↔ ta
  EXPECT_EQ(EditDistance("abcd", "abdc", 3), 1);
  EXPECT_EQ(EditDistance("kitten", "sitting", 5), 3);
  EXPECT_EQ(EditDistance("same", "same", 0), 0);
  EXPECT_EQ(EditDistance("a", "abcdef", 2), 3);  // stops early: max + 1
}

TEST(Ontology, AttributesAndDishes) {
  const Ontology& o = Shipped();
  const auto words = o.CanonicalWords("high protein plant based");
  const auto spans = o.FindAttributes(words);
  ASSERT_EQ(spans.size(), 2u);
  EXPECT_EQ(o.attributes()[spans[0].index].id, "protein");
  EXPECT_EQ(o.attributes()[spans[1].index].id, "vegan");
  const int lentils = o.FindCategory("lentils");
  const auto attrs = o.AttributesOf(lentils, -1);
  EXPECT_NE(std::find(attrs.begin(), attrs.end(), o.FindAttribute("vegan")),
            attrs.end());
  const int biryani = o.ResolveDish(o.CanonicalWords("biryani"));
  ASSERT_GE(biryani, 0);
  EXPECT_EQ(o.dishes()[biryani].id, "biryani");
  EXPECT_EQ(o.ResolveDish(o.CanonicalWords("biriyani")), biryani);
  EXPECT_EQ(o.dishes()[o.ResolveDish(o.CanonicalWords("paav bhaji"))].id,
            "pav_bhaji");
  for (const char* id : {"biryani",
                         "pav_bhaji",
                         "dal_tadka",
                         "chai",
                         "pani_puri",
                         "aloo_paratha",
                         "chole",
                         "sambar",
                         "khichdi",
                         "kheer",
                         "poha",
                         "upma",
                         "paneer_butter_masala"}) {
    bool found = false;
    for (const Dish& d : o.dishes()) {
      if (d.id != id) continue;
      found = true;
      EXPECT_GE(d.ingredients.size(), 4u) << id;
      EXPECT_EQ(d.ingredients.size(), d.ingredient_categories.size());
    }
    EXPECT_TRUE(found) << id;
  }
  EXPECT_FALSE(
      o.FindDishCues(o.CanonicalWords("what do I need for pav bhaji")).empty());
}

TEST(ZoneAssigner, CategoryTextFirstThenName) {
  auto assigner = MakeOntologyZoneAssigner(Shipped());
  ProductLabel l;
  l.name = "Laxmi Chana Dal";
  l.brand = "Laxmi";
  l.category = "Lentils & Pulses";
  EXPECT_EQ(assigner->ZoneOf(l), "lentils_beans_pulses");
  // Category text a zone only; the name says which.
  l = {};
  l.name = "Haldiram's Aloo Bhujia";
  l.category = "Snacks";
  EXPECT_EQ(assigner->ZoneOf(l), "snacks");
  // Unreadable category: the name's product-type words.
  l = {};
  l.name = "Daawat Basmati Rice";
  EXPECT_EQ(assigner->ZoneOf(l), "rice_flours");
  // Organic SKUs stand in the Organic section.
  l = {};
  l.name = "24 Mantra Organic Toor Dal";
  l.category = "dal";
  EXPECT_EQ(assigner->ZoneOf(l), "organic");
  l = {};
  l.name = "Qwzx";
  EXPECT_EQ(assigner->ZoneOf(l), "");
}

TEST(OntologyLoad, MinimalLoads) {
  auto o = Ontology::FromJson(Minimal(), "mini.json");
  ASSERT_TRUE(o.has_value()) << o.error().message;
  EXPECT_EQ(o->Resolve("toor dal").category, 0);
}

TEST(OntologyLoad, MissingFileNamesIt) {
  auto o = Ontology::Load("/nonexistent/ontology.json");
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.error().message.find("/nonexistent/ontology.json"),
            std::string::npos);
}

TEST(OntologyLoad, ErrorsNameTheFileAndEntry) {
  auto expect_error = [](nlohmann::json j, const std::string& what) {
    auto o = Ontology::FromJson(j, "mini.json");
    ASSERT_FALSE(o.has_value()) << what;
    EXPECT_NE(o.error().message.find("mini.json"), std::string::npos)
        << o.error().message;
    EXPECT_NE(o.error().message.find(what), std::string::npos)
        << o.error().message;
  };
  nlohmann::json j = Minimal();
  j["colour"] = 1;
  expect_error(j, "colour: unknown key");
  j = Minimal();
  j["format_version"] = 2;
  expect_error(j, "format_version = 2");
  j = Minimal();
  j["categories"][0]["zone"] = "nowhere";
  expect_error(j, "categories[0] (lentils).zone: unknown zone 'nowhere'");
  j = Minimal();
  j["categories"][0]["attributes"] = {"keto"};
  expect_error(j, "unknown attribute 'keto'");
  j = Minimal();
  j["categories"].push_back({{"id", "beans"},
                             {"name", "Beans"},
                             {"zone", "lentils_beans_pulses"},
                             {"product_types", {"toor dal"}}});
  expect_error(
      j,
      "categories[1] (beans).product_types[0] 'toor dal': phrase 'toor dal' "
      "already belongs to category lentils");
  j = Minimal();
  j["dishes"][0]["ingredients"] = {"unobtainium"};
  expect_error(j, "dishes[0] (dal_tadka).ingredients[0] 'unobtainium'");
  j = Minimal();
  j["zones"].push_back(j["zones"][0]);
  expect_error(j, "zones[1]: duplicate zone id");
}

}  // namespace
}  // namespace gist::semantic
