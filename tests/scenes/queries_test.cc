#include "gist/scenes/queries.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <map>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/scenes/embedded_data.h"

namespace gist::scenes {
namespace {

TEST(QuerySet, TheGrocerySetCoversEveryTypeWithAtLeast150Queries) {
  auto set = EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value()) << set.error().message;
  EXPECT_GE(set->queries.size(), 150u);
  std::map<std::string, int> by_type;
  for (const auto& q : set->queries) ++by_type[q.type];
  for (const auto& t : QueryTypes()) EXPECT_GT(by_type[t], 0) << t;
  // The paper's two examples and its two bottom-shelf probe items are in it.
  std::set<std::string> texts;
  for (const auto& q : set->queries) texts.insert(q.text);
  for (const char* t : {"vegan protein", "biryani ingredients", "Ragi", "Gud"})
    EXPECT_TRUE(texts.count(t)) << t;
}

// The split rule of scenes/queries.h, recomputed from ids, types and texts
// in file order, holds for every query of the shipped set; and it splits each
// type other than shopper in half (within one), the shopper queries 10 dev,
// the rest test.
TEST(QuerySet, EveryQueryIsInTheSplitTheRuleGivesIt) {
  auto set = EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value()) << set.error().message;
  std::map<std::string, std::string> split_of_text;          // lower-cased text
  std::map<std::string, int> new_texts;                      // per type
  std::map<std::string, std::map<std::string, int>> counts;  // type, split
  for (const auto& q : set->queries) {
    std::string text = q.text;
    for (char& c : text) c = static_cast<char>(std::tolower(c));
    std::string want;
    if (auto it = split_of_text.find(text); it != split_of_text.end()) {
      want = it->second;
    } else {
      const int n = new_texts[q.type]++;
      want = q.type == "shopper" ? (n < 10 ? "dev" : "test")
                                 : (n % 2 == 0 ? "dev" : "test");
      split_of_text[text] = want;
    }
    EXPECT_EQ(q.split, want) << q.id << " \"" << q.text << "\"";
    ++counts[q.type][q.split];
  }
  for (const auto& [type, by_split] : counts) {
    const int dev = by_split.count("dev") ? by_split.at("dev") : 0;
    const int test = by_split.count("test") ? by_split.at("test") : 0;
    if (type == "shopper") {
      EXPECT_EQ(dev, 10);
      EXPECT_GE(test, 50);
    } else {
      // Repeated texts follow their first query, so allow one more each.
      EXPECT_LE(std::abs(dev - test), 2) << type;
    }
  }
}

TEST(QuerySet, ShopperQueriesAreShopperWrittenAndMostlyTest) {
  auto set = EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value());
  int shopper = 0;
  for (const auto& q : set->queries) {
    if (q.type != "shopper") continue;
    ++shopper;
    EXPECT_EQ(q.source, "shopper-written") << q.id;
    EXPECT_FALSE(q.targets.front().zones.empty()) << q.id;
  }
  EXPECT_GE(shopper, 60);
}

// Every answer names things the catalogue source has: a product type of its
// category, a brand it lists, a zone of zones.json. A typo in the query set
// would otherwise make a query unanswerable and count against the search.
TEST(QuerySet, AnswersNameWhatTheCatalogueSourceHas) {
  auto set = EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value());
  auto src = ParseJson(*EmbeddedFile("catalogue/grocery.json"), "grocery.json");
  auto zones = ParseJson(*EmbeddedFile("zones.json"), "zones.json");
  ASSERT_TRUE(src.has_value() && zones.has_value());
  std::set<std::string> types, brands, categories, zone_ids, variants;
  for (const auto& c : (*src)["categories"]) {
    categories.insert(c["id"].get<std::string>());
    for (const auto& t : c["types"])
      types.insert(t.is_string() ? t.get<std::string>()
                                 : t["name"].get<std::string>());
    for (const auto& v : c.value("variants", nlohmann::json::array()))
      variants.insert(v["name"].get<std::string>());
  }
  for (const auto& b : (*src)["brands"])
    brands.insert(b["name"].get<std::string>());
  // The paper's scenario and probe targets join the catalogue as they are.
  auto paper = ParseJson(*EmbeddedFile("scenarios/paper.json"), "paper.json");
  ASSERT_TRUE(paper.has_value());
  for (const char* list : {"scenarios", "probes"}) {
    for (const auto& s : (*paper)[list]) {
      types.insert(s["product_type"].get<std::string>());
      if (!s["brand"].get<std::string>().empty())
        brands.insert(s["brand"].get<std::string>());
    }
  }
  for (const auto& z : (*zones)["zones"])
    zone_ids.insert(z["id"].get<std::string>());
  int answers = 0;
  for (const auto& q : set->queries) {
    ASSERT_FALSE(q.targets.empty()) << q.id;
    for (const auto& t : q.targets) {
      for (const auto& z : t.zones)
        EXPECT_TRUE(zone_ids.count(z)) << q.id << " " << z;
      for (const auto& a : t.answers) {
        ++answers;
        if (a.product_type) {
          EXPECT_TRUE(types.count(*a.product_type))
              << q.id << " " << *a.product_type;
        }
        if (a.brand) {
          EXPECT_TRUE(brands.count(*a.brand)) << q.id << " " << *a.brand;
        }
        if (a.category) {
          EXPECT_TRUE(categories.count(*a.category))
              << q.id << " " << *a.category;
        }
        if (a.variant) {
          EXPECT_TRUE(variants.count(*a.variant)) << q.id << " " << *a.variant;
        }
      }
    }
  }
  EXPECT_GT(answers, 200);
}

TEST(SkuPredicate, EveryFieldSetMustMatch) {
  Sku sku;
  sku.brand = "Laxmi";
  sku.product_type = "Chana Dal";
  sku.category = "lentils";
  sku.organic = false;
  SkuPredicate p;
  p.product_type = "Chana Dal";
  EXPECT_TRUE(p.Matches(sku));
  p.brand = "Laxmi";
  EXPECT_TRUE(p.Matches(sku));
  p.organic = true;
  EXPECT_FALSE(p.Matches(sku));
  EXPECT_EQ(p.ToString(), "brand=Laxmi product_type=Chana Dal organic=true");
  SkuPredicate q;
  q.brand = "Swad";
  EXPECT_FALSE(q.Matches(sku));
}

TEST(QuerySet, MalformedSetsAreErrorsNamingTheQuery) {
  auto parse = [](const char* text) {
    auto j = ParseJson(text, "q.json");
    EXPECT_TRUE(j.has_value());
    return QuerySetFromJson(*j, "q.json");
  };
  const char* ok =
      R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "dev", "text": "x", "answers": [{"brand": "B"}]}]})";
  EXPECT_TRUE(parse(ok).has_value());
  struct Case {
    const char* text;
    const char* message_part;
  };
  for (
      const Case& c : {
          Case{R"({"format_version": 2, "queries": []})", "format_version 2"},
          Case{R"({"format_version": 1, "queries": []})", "non-empty"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "weird", "split": "dev", "text": "x", "answers": [{"brand": "B"}]}]})",
              "(a): unknown type 'weird'"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "dev", "text": "x", "answers": []}]})",
              "(a).answers: must be a non-empty array"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "dev", "text": "x", "answers": [{}]}]})",
              "at least one field"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "dev", "text": "x", "answers": [{"brnad": "B"}]}]})",
              "brnad"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "dev", "text": "x", "answers": [{"brand": "B"}]}, {"id": "a", "type": "exact", "split": "dev", "text": "y", "answers": [{"brand": "B"}]}]})",
              "repeated"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "d", "type": "dish", "split": "test", "text": "x", "answers": [{"brand": "B"}]}]})",
              "a dish has ingredients"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "d", "type": "dish", "split": "test", "text": "x", "ingredients": [{"label": "rice"}]}]})",
              "answers"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "text": "x", "answers": [{"brand": "B"}]}]})",
              "q.json.queries[0] (a).split: required key is missing"},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": "train", "text": "x", "answers": [{"brand": "B"}]}]})",
              "q.json.queries[0] (a): split 'train' must be \"dev\" or "
              "\"test\""},
          Case{
              R"({"format_version": 1, "queries": [{"id": "a", "type": "exact", "split": 1, "text": "x", "answers": [{"brand": "B"}]}]})",
              "(a).split"},
      }) {
    auto s = parse(c.text);
    ASSERT_FALSE(s.has_value()) << c.text;
    EXPECT_NE(s.error().message.find(c.message_part), std::string::npos)
        << s.error().message;
  }
  EXPECT_FALSE(EmbeddedQuerySet("no-such-kind").has_value());
}

}  // namespace
}  // namespace gist::scenes
