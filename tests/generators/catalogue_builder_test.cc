#include "gist/generators/catalogue_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "gist/scenes/embedded_data.h"
#include "gist/scenes/queries.h"

namespace gist::generators {
namespace {

using scenes::Catalogue;
using scenes::Packaging;
using scenes::Sku;

nlohmann::json EmbeddedJson(const std::string& path) {
  const auto text = scenes::EmbeddedFile(path);
  EXPECT_TRUE(text.has_value()) << path << " is not embedded";
  return text ? nlohmann::json::parse(*text) : nlohmann::json();
}

// The paper's scenario and probe targets (scenes/data/scenarios/paper.json).
std::vector<PinnedProduct> PaperPinned() {
  const nlohmann::json paper = EmbeddedJson("scenarios/paper.json");
  std::vector<PinnedProduct> pinned;
  for (const char* list : {"scenarios", "probes"}) {
    for (const nlohmann::json& e : paper.at(list)) {
      PinnedProduct p;
      p.name = e.at("target").get<std::string>();
      p.brand = e.at("brand").get<std::string>();
      p.product_type = e.at("product_type").get<std::string>();
      p.variant = e.value("variant", std::string());
      p.category = e.at("category").get<std::string>();
      p.organic = e.value("organic", false);
      pinned.push_back(p);
    }
  }
  return pinned;
}

std::set<std::string> ZoneIds() {
  std::set<std::string> ids;
  const nlohmann::json zones = EmbeddedJson("zones.json");
  for (const nlohmann::json& z : zones.at("zones")) {
    ids.insert(z.at("id").get<std::string>());
  }
  return ids;
}

// One default build, shared by the property tests (seed 7).
const Catalogue& DefaultCatalogue() {
  static const Catalogue catalogue = [] {
    auto result = BuildCatalogue(CatalogueOptions{}, PaperPinned(), 7);
    EXPECT_TRUE(result.has_value()) << result.error().message;
    return result ? *result : Catalogue{};
  }();
  return catalogue;
}

const Sku* FindByName(const Catalogue& c, const std::string& name) {
  for (const Sku& s : c.skus) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

TEST(CatalogueBuilder, DefaultOptionsValidate) {
  const auto status = CatalogueOptions{}.Validate();
  EXPECT_TRUE(status.has_value()) << status.error().message;
}

TEST(CatalogueBuilder, OptionsJsonRoundTrip) {
  const CatalogueOptions defaults;
  auto parsed = CatalogueOptionsFromJson(ToJson(defaults), "catalogue");
  ASSERT_TRUE(parsed.has_value()) << parsed.error().message;
  EXPECT_EQ(parsed->source, defaults.source);
  EXPECT_EQ(parsed->sku_count, defaults.sku_count);
  EXPECT_EQ(parsed->facings_zipf_s, defaults.facings_zipf_s);
  EXPECT_EQ(parsed->max_facings, defaults.max_facings);

  CatalogueOptions custom;
  custom.sku_count = 1234;
  custom.facings_zipf_s = 0.75;
  custom.max_facings = 9;
  parsed = CatalogueOptionsFromJson(ToJson(custom), "catalogue");
  ASSERT_TRUE(parsed.has_value()) << parsed.error().message;
  EXPECT_EQ(parsed->sku_count, 1234);
  EXPECT_EQ(parsed->facings_zipf_s, 0.75);
  EXPECT_EQ(parsed->max_facings, 9);
}

TEST(CatalogueBuilder, AbsentOptionsKeysKeepDefaults) {
  auto parsed =
      CatalogueOptionsFromJson(nlohmann::json{{"sku_count", 500}}, "catalogue");
  ASSERT_TRUE(parsed.has_value()) << parsed.error().message;
  EXPECT_EQ(parsed->sku_count, 500);
  EXPECT_EQ(parsed->source, CatalogueOptions{}.source);
  EXPECT_EQ(parsed->max_facings, CatalogueOptions{}.max_facings);
}

TEST(CatalogueBuilder, UnknownOptionsKeyIsRejected) {
  nlohmann::json j = ToJson(CatalogueOptions{});
  j["sku_cuont"] = 100;
  const auto parsed = CatalogueOptionsFromJson(j, "store.catalogue");
  ASSERT_FALSE(parsed.has_value());
  EXPECT_NE(parsed.error().message.find("store.catalogue.sku_cuont"),
            std::string::npos)
      << parsed.error().message;
  EXPECT_NE(parsed.error().message.find("unknown key"), std::string::npos);
}

TEST(CatalogueBuilder, OutOfRangeSkuCountIsRejected) {
  CatalogueOptions o;
  o.sku_count = 3;
  const auto status = o.Validate();
  ASSERT_FALSE(status.has_value());
  EXPECT_EQ(status.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(status.error().message,
            "catalogue.sku_count = 3: must be in [50, 100000]");

  nlohmann::json j = ToJson(CatalogueOptions{});
  j["sku_count"] = 5000000000LL;  // does not fit an int: reported, not narrowed
  const auto parsed = CatalogueOptionsFromJson(j, "catalogue");
  ASSERT_FALSE(parsed.has_value());
  EXPECT_NE(parsed.error().message.find("catalogue.sku_count = 5000000000"),
            std::string::npos)
      << parsed.error().message;

  const auto wrong_type =
      CatalogueOptionsFromJson(nlohmann::json{{"sku_count", "many"}}, "c");
  ASSERT_FALSE(wrong_type.has_value());
  EXPECT_EQ(wrong_type.error().message, "c.sku_count: must be an integer");
}

TEST(CatalogueBuilder, OtherOutOfRangeOptionsNameTheirField) {
  CatalogueOptions o;
  o.facings_zipf_s = 0;
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_NE(o.Validate().error().message.find("catalogue.facings_zipf_s = 0"),
            std::string::npos);
  o = CatalogueOptions{};
  o.max_facings = 21;
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_NE(o.Validate().error().message.find("catalogue.max_facings = 21"),
            std::string::npos);
  o = CatalogueOptions{};
  o.source = "no_such_source";
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_EQ(o.Validate().error().code, ErrorCode::kNotFound);
  EXPECT_NE(o.Validate().error().message.find("catalogue/no_such_source.json"),
            std::string::npos);
}

TEST(CatalogueBuilder,
     DefaultBuildHasDistinctSkusUniqueIdsAndEveryPinnedNameOnce) {
  const Catalogue& c = DefaultCatalogue();
  ASSERT_GE(c.skus.size(), 3000u);
  EXPECT_EQ(c.skus.size(), static_cast<size_t>(CatalogueOptions{}.sku_count));
  EXPECT_EQ(c.format_version, scenes::kCatalogueFormatVersion);

  std::set<std::string> ids;
  std::set<std::pair<std::string, std::string>> name_sizes;
  for (size_t i = 0; i < c.skus.size(); ++i) {
    const Sku& s = c.skus[i];
    char expected_id[32];
    std::snprintf(expected_id, sizeof(expected_id), "sku-%06zu", i + 1);
    EXPECT_EQ(s.id, expected_id);
    EXPECT_TRUE(ids.insert(s.id).second) << s.id;
    // Distinct SKUs share a name only with a different size.
    EXPECT_TRUE(name_sizes.emplace(s.name, s.size).second)
        << s.name << " " << s.size;
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.size.empty());
    EXPECT_GT(s.width_m, 0);
    EXPECT_GT(s.height_m, 0);
    EXPECT_GT(s.depth_m, 0);
    EXPECT_GE(s.facings, 1);
  }

  const std::vector<PinnedProduct> pinned = PaperPinned();
  for (size_t i = 0; i < pinned.size(); ++i) {
    const PinnedProduct& p = pinned[i];
    // Pinned products come first, in the given order.
    EXPECT_EQ(c.skus[i].name, p.name);
    const auto count =
        std::count_if(c.skus.begin(), c.skus.end(), [&](const Sku& s) {
          return s.name == p.name;
        });
    EXPECT_EQ(count, 1) << p.name;
    EXPECT_EQ(c.skus[i].brand, p.brand);
    EXPECT_EQ(c.skus[i].product_type, p.product_type);
    EXPECT_EQ(c.skus[i].variant, p.variant);
    EXPECT_EQ(c.skus[i].category, p.category);
    EXPECT_EQ(c.skus[i].organic, p.organic);
  }
  ASSERT_NE(c.Find("sku-000001"), nullptr);
  EXPECT_EQ(c.Find("sku-000001")->name, pinned.front().name);
}

TEST(CatalogueBuilder, PinnedProductsTakeTheirCategorysZoneAndPackaging) {
  const Catalogue& c = DefaultCatalogue();
  const Sku* chana = FindByName(c, "Laxmi Chana Dal");
  ASSERT_NE(chana, nullptr);
  EXPECT_EQ(chana->zone, "lentils_beans_pulses");
  EXPECT_EQ(chana->packaging, Packaging::kBag);
  EXPECT_EQ(chana->size, "2 lb");
  EXPECT_FALSE(chana->organic);

  // Pinned as organic: the organic zone, its category kept.
  const Sku* urad = FindByName(c, "Swad Organic Urad Dal");
  ASSERT_NE(urad, nullptr);
  EXPECT_EQ(urad->zone, "organic");
  EXPECT_EQ(urad->category, "lentils");
  EXPECT_TRUE(urad->organic);

  const Sku* okra = FindByName(c, "Okra");
  ASSERT_NE(okra, nullptr);
  EXPECT_EQ(okra->brand, "");
  EXPECT_EQ(okra->packaging, Packaging::kLoose);
  EXPECT_EQ(okra->zone, "produce");

  const Sku* chilli = FindByName(c, "Guntur Chilli Powder");
  ASSERT_NE(chilli, nullptr);
  EXPECT_EQ(chilli->zone, "spices");
  EXPECT_EQ(chilli->look_alike_family, "red-spice-box");

  // A bulky, heavy product is marked so.
  const auto bulky = std::count_if(
      c.skus.begin(), c.skus.end(), [](const Sku& s) { return s.bulky; });
  EXPECT_GT(bulky, 0);
}

TEST(CatalogueBuilder, EveryZoneIsAGroundTruthZoneAndAllZonesAreUsed) {
  const std::set<std::string> zones = ZoneIds();
  ASSERT_EQ(zones.size(), 18u);
  std::set<std::string> used;
  for (const Sku& s : DefaultCatalogue().skus) {
    EXPECT_TRUE(zones.contains(s.zone)) << s.name << ": " << s.zone;
    used.insert(s.zone);
  }
  EXPECT_EQ(used, zones);
}

TEST(CatalogueBuilder, AllPackagingTypesOccur) {
  std::set<Packaging> used;
  for (const Sku& s : DefaultCatalogue().skus) {
    used.insert(s.packaging);
    // Loose produce is unbranded.
    if (s.packaging == Packaging::kLoose) {
      EXPECT_EQ(s.brand, "") << s.name;
    }
  }
  EXPECT_EQ(used.size(), 8u);
}

TEST(CatalogueBuilder,
     LookAlikeFamiliesSpanCategoriesWithOnePackagingAndColour) {
  std::map<std::string, std::vector<const Sku*>> families;
  for (const Sku& s : DefaultCatalogue().skus) {
    if (!s.look_alike_family.empty())
      families[s.look_alike_family].push_back(&s);
  }
  EXPECT_GE(families.size(), 3u);
  for (const auto& [family, members] : families) {
    std::set<std::string> categories;
    for (const Sku* s : members) {
      categories.insert(s->category);
      EXPECT_EQ(s->packaging, members.front()->packaging)
          << family << ": " << s->name;
      EXPECT_EQ(s->base_color, members.front()->base_color)
          << family << ": " << s->name;
    }
    EXPECT_GE(categories.size(), 2u) << family;
  }
}

TEST(CatalogueBuilder, FacingsAreLongTailed) {
  const Catalogue& c = DefaultCatalogue();
  std::vector<int> facings;
  for (const Sku& s : c.skus) facings.push_back(s.facings);
  std::sort(facings.begin(), facings.end());
  EXPECT_EQ(facings[facings.size() / 2], 1);  // median
  EXPECT_EQ(facings.front(), 1);
  EXPECT_EQ(facings.back(), CatalogueOptions{}.max_facings);
  // With zipf_s = 1.1: f > 1 needs 0.5·x^-1.1 >= 1.5, i.e. x <= 3^(-1/1.1) =
  // 0.368, so 36.8% of SKUs (±1% for rounding at this size).
  const double share_multi =
      std::count_if(
          facings.begin(), facings.end(), [](int f) { return f > 1; }) /
      static_cast<double>(facings.size());
  EXPECT_NEAR(share_multi, 0.368, 0.01);

  CatalogueOptions steep;
  steep.facings_zipf_s = 2.0;
  steep.max_facings = 8;
  auto wide = BuildCatalogue(steep, {}, 7);
  ASSERT_TRUE(wide.has_value()) << wide.error().message;
  int max_facings = 0;
  for (const Sku& s : wide->skus)
    max_facings = std::max(max_facings, s.facings);
  EXPECT_EQ(max_facings, 8);
}

TEST(CatalogueBuilder, OrganicShareAndSpread) {
  const Catalogue& c = DefaultCatalogue();
  std::set<std::string> categories;
  size_t organic = 0;
  for (const Sku& s : c.skus) {
    if (s.organic) {
      ++organic;
      categories.insert(s.category);
      EXPECT_EQ(s.zone, "organic") << s.name;
    } else {
      EXPECT_NE(s.zone, "organic") << s.name;
    }
  }
  const double share = static_cast<double>(organic) / c.skus.size();
  EXPECT_GE(share, 0.04);
  EXPECT_LE(share, 0.10);
  EXPECT_GE(categories.size(), 4u);
}

TEST(CatalogueBuilder, SameSeedGivesAnIdenticalCatalogue) {
  const auto pinned = PaperPinned();
  auto a = BuildCatalogue(CatalogueOptions{}, pinned, 42);
  auto b = BuildCatalogue(CatalogueOptions{}, pinned, 42);
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(scenes::CatalogueToJson(*a).dump(),
            scenes::CatalogueToJson(*b).dump());
}

TEST(CatalogueBuilder, DifferentSeedsGiveDifferentCatalogues) {
  const auto pinned = PaperPinned();
  auto a = BuildCatalogue(CatalogueOptions{}, pinned, 1);
  auto b = BuildCatalogue(CatalogueOptions{}, pinned, 2);
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_NE(scenes::CatalogueToJson(*a).dump(),
            scenes::CatalogueToJson(*b).dump());
  std::set<std::pair<std::string, std::string>> names_a, names_b;
  for (const Sku& s : a->skus) names_a.emplace(s.name, s.size);
  for (const Sku& s : b->skus) names_b.emplace(s.name, s.size);
  EXPECT_NE(names_a, names_b);  // the selections differ, not only the facings
}

TEST(CatalogueBuilder, PropertiesHoldAcrossSeeds) {
  const auto pinned = PaperPinned();
  for (uint64_t seed : {3u, 11u, 12345u}) {
    auto c = BuildCatalogue(CatalogueOptions{}, pinned, seed);
    ASSERT_TRUE(c.has_value()) << c.error().message;
    std::set<std::string> zones;
    std::map<std::string, std::set<std::string>> family_categories;
    for (const Sku& s : c->skus) {
      zones.insert(s.zone);
      if (!s.look_alike_family.empty())
        family_categories[s.look_alike_family].insert(s.category);
    }
    EXPECT_EQ(zones.size(), 18u) << "seed " << seed;
    for (const auto& [family, categories] : family_categories) {
      EXPECT_GE(categories.size(), 2u) << family << " seed " << seed;
    }
  }
}

TEST(CatalogueBuilder, BuildsTwelveThousandSkus) {
  CatalogueOptions o;
  o.sku_count = 12000;
  auto c = BuildCatalogue(o, PaperPinned(), 7);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  ASSERT_EQ(c->skus.size(), 12000u);
  std::set<std::pair<std::string, std::string>> name_sizes;
  size_t organic = 0;
  for (const Sku& s : c->skus) {
    EXPECT_TRUE(name_sizes.emplace(s.name, s.size).second)
        << s.name << " " << s.size;
    organic += s.organic ? 1 : 0;
  }
  EXPECT_GE(organic, 12000u * 4 / 100);
  EXPECT_LE(organic, 12000u * 10 / 100);
}

TEST(CatalogueBuilder, MoreSkusThanTheSourceCanYieldFails) {
  CatalogueOptions o;
  o.sku_count = 100000;
  auto c = BuildCatalogue(o, PaperPinned(), 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().code, ErrorCode::kFailedPrecondition);
  EXPECT_NE(c.error().message.find("catalogue/grocery.json can yield only"),
            std::string::npos)
      << c.error().message;
}

// Every answer of every query (scenes/data/queries/grocery.json, the shopper
// queries included) matches some SKU the source can yield: the catalogue
// built with every combination the source has (its yield, read from the
// error asking for more) plus the paper's pinned products. A predicate
// pairing a brand with a type it does not make, or a variant the type lacks,
// could never be answered and would count against any search.
TEST(CatalogueBuilder, EveryQueryAnswerMatchesASkuTheSourceCanYield) {
  CatalogueOptions o;
  o.sku_count = 100000;
  auto too_many = BuildCatalogue(o, PaperPinned(), 7);
  ASSERT_FALSE(too_many.has_value());
  const std::string& message = too_many.error().message;
  const std::string marker = "can yield only ";
  const size_t at = message.find(marker);
  ASSERT_NE(at, std::string::npos) << message;
  o.sku_count = std::stoi(message.substr(at + marker.size()));
  auto all = BuildCatalogue(o, PaperPinned(), 7);
  ASSERT_TRUE(all.has_value()) << all.error().message;
  auto set = scenes::EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value()) << set.error().message;
  int answers = 0;
  for (const scenes::SearchQuery& q : set->queries) {
    for (const scenes::QueryTarget& t : q.targets) {
      for (const scenes::SkuPredicate& a : t.answers) {
        ++answers;
        const bool any =
            std::any_of(all->skus.begin(), all->skus.end(), [&](const Sku& s) {
              return a.Matches(s);
            });
        EXPECT_TRUE(any) << q.id << " \"" << t.label << "\": " << a.ToString();
      }
    }
  }
  EXPECT_GT(answers, 300);
}

TEST(CatalogueBuilder, PinnedProductWithUnknownCategoryFails) {
  auto pinned = PaperPinned();
  pinned.push_back(PinnedProduct{
      "Mystery Snack", "Acme", "Snack", "", "mystery_aisle", false});
  auto c = BuildCatalogue(CatalogueOptions{}, pinned, 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(c.error().message.find("mystery_aisle"), std::string::npos)
      << c.error().message;
  EXPECT_NE(c.error().message.find("Mystery Snack"), std::string::npos)
      << c.error().message;
}

TEST(CatalogueBuilder, RepeatedPinnedProductIsEmittedOnce) {
  auto pinned = PaperPinned();
  pinned.push_back(pinned.front());
  auto c = BuildCatalogue(CatalogueOptions{}, pinned, 7);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(std::count_if(
                c->skus.begin(),
                c->skus.end(),
                [&](const Sku& s) { return s.name == pinned.front().name; }),
            1);

  pinned.back().category = "beans";  // same name, different product
  EXPECT_FALSE(BuildCatalogue(CatalogueOptions{}, pinned, 7).has_value());
}

class CatalogueSourceFile : public ::testing::Test {
 protected:
  // Writes `source` to a temporary file and returns its path.
  std::string Write(const nlohmann::json& source) {
    const std::filesystem::path dir =
        std::filesystem::path(::testing::TempDir()) / "catalogue_builder_test";
    std::filesystem::create_directories(dir);
    const std::filesystem::path path =
        dir / (::testing::UnitTest::GetInstance()->current_test_info()->name() +
               std::string(".json"));
    std::ofstream(path) << source.dump(1);
    return path.string();
  }
};

TEST_F(CatalogueSourceFile, MalformedEntryFailsNamingTheFileAndEntry) {
  nlohmann::json source = EmbeddedJson("catalogue/grocery.json");
  source["categories"][3]["sizes"][0]["width_m"] = "wide";
  CatalogueOptions o;
  o.source = Write(source);
  auto c = BuildCatalogue(o, {}, 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().message,
            o.source + ": categories[3].sizes[0].width_m: must be a number");
}

TEST_F(CatalogueSourceFile, UnknownSourceKeyIsRejected) {
  nlohmann::json source = EmbeddedJson("catalogue/grocery.json");
  source["brands"][2]["colour"] = {1, 2, 3};
  CatalogueOptions o;
  o.source = Write(source);
  auto c = BuildCatalogue(o, {}, 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().message, o.source + ": brands[2].colour: unknown key");
}

TEST_F(CatalogueSourceFile, UnknownZoneAndCategoryReferencesAreRejected) {
  nlohmann::json source = EmbeddedJson("catalogue/grocery.json");
  source["categories"][0]["zone"] = "moon";
  CatalogueOptions o;
  o.source = Write(source);
  auto c = BuildCatalogue(o, {}, 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(
      c.error().message.find("categories[0].zone = \"moon\": unknown zone"),
      std::string::npos)
      << c.error().message;

  source = EmbeddedJson("catalogue/grocery.json");
  source["brands"][0]["categories"][1] = "moon_rocks";
  o.source = Write(source);
  c = BuildCatalogue(o, {}, 7);
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find(
                "brands[0].categories[1] = \"moon_rocks\": unknown category"),
            std::string::npos)
      << c.error().message;
}

TEST_F(CatalogueSourceFile,
       ValidCopyBuildsTheSameCatalogueAsTheEmbeddedSource) {
  CatalogueOptions o;
  o.source = Write(EmbeddedJson("catalogue/grocery.json"));
  auto from_file = BuildCatalogue(o, PaperPinned(), 7);
  ASSERT_TRUE(from_file.has_value()) << from_file.error().message;
  EXPECT_EQ(scenes::CatalogueToJson(*from_file).dump(),
            scenes::CatalogueToJson(DefaultCatalogue()).dump());

  o.source = o.source + ".missing.json";
  auto missing = BuildCatalogue(o, {}, 7);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace gist::generators
