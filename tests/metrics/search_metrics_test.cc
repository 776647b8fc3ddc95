#include "gist/metrics/search_metrics.h"

#include <gtest/gtest.h>

namespace gist::metrics {
namespace {

using Eigen::Vector2d;
using semantic::TargetKind;

// A 10 m × 4 m store: zone "a" for x < 5 m, "b" for x ≥ 5 m. Laxmi Chana
// Dal (zone a) stands at (1, 1), Swad Rajma (zone b) at (8, 1); the map has
// only the chana dal.
struct Store {
  scenes::Scene scene;
  scenes::Catalogue catalogue;
  map::OccupancyGrid grid{100, 40, 0.1, Vector2d(0, 0), map::Cell::kFree};
  cv::Mat raster{40, 100, CV_8UC1, cv::Scalar(0)};
  std::vector<semantic::Product> products;
  SearchTruth truth;

  Store() {
    scene.zones = {{.id = "a", .name = "Zone A"},
                   {.id = "b", .name = "Zone B"}};
    auto sku = [&](const char* id,
                   const char* brand,
                   const char* type,
                   const char* category,
                   const char* zone) {
      scenes::Sku s;
      s.id = id;
      s.brand = brand;
      s.product_type = type;
      s.name = std::string(brand) + " " + type;
      s.category = category;
      s.zone = zone;
      catalogue.skus.push_back(s);
    };
    sku("s1", "Laxmi", "Chana Dal", "lentils", "a");
    sku("s2", "Swad", "Rajma", "beans", "b");
    sku("s3", "Swad", "Kala Chana", "beans", "b");  // not on a shelf
    auto place = [&](const char* id, double x, double y) {
      scenes::Placement p;
      p.sku_id = id;
      p.position_m = {x, y, 0.5};
      p.zone = id == std::string("s1") ? "a" : "b";
      scene.placements.push_back(p);
    };
    place("s1", 1, 1);
    place("s2", 8, 1);
    for (int r = 0; r < 40; ++r)
      for (int c = 0; c < 100; ++c) raster.at<uint8_t>(r, c) = c < 50 ? 1 : 2;
    semantic::Product p;
    p.label.name = "Laxmi Chana Dal";
    p.label.brand = "Laxmi";
    p.label.category = "Lentils";
    p.position_m = {1.3, 1.0};
    p.sharp = true;
    products.push_back(p);
    truth = {.scene = &scene,
             .catalogue = &catalogue,
             .grid = &grid,
             .zone_raster = &raster,
             .products = &products};
  }
};

scenes::SearchQuery Query(const char* id,
                          const char* type,
                          std::vector<scenes::QueryTarget> targets) {
  return {.id = id, .type = type, .text = id, .targets = std::move(targets)};
}
scenes::QueryTarget Asks(const char* brand,
                         const char* type,
                         std::vector<std::string> zones = {}) {
  scenes::SkuPredicate p;
  if (brand[0] != '\0') p.brand = brand;
  p.product_type = type;
  return {.label = type, .answers = {p}, .zones = std::move(zones)};
}
QueryRun Ran(const scenes::SearchQuery& q,
             std::vector<std::pair<TargetKind, Vector2d>> targets,
             std::optional<double> route_m = std::nullopt) {
  QueryRun r;
  r.query = &q;
  r.answer.status = semantic::SearchStatus::kFound;
  for (const auto& [kind, p] : targets)
    r.answer.targets.push_back({.kind = kind, .position_m = p});
  r.route_m = route_m;
  return r;
}

TEST(ScoreSearch, ClassifiesEachOutcome) {
  const Store s;
  const auto exact = Query("exact", "exact", {Asks("Laxmi", "Chana Dal")});
  const auto rajma = Query("rajma", "exact", {Asks("Swad", "Rajma")});
  const auto ghost = Query("ghost", "unstocked", {Asks("", "Ghost", {"b"})});
  const auto dish = Query(
      "dish", "dish", {Asks("Laxmi", "Chana Dal"), Asks("Swad", "Rajma")});
  const std::vector<QueryRun> runs = {
      Ran(exact, {{TargetKind::kProduct, {1.1, 1.2}}}, 4.0),  // hit
      Ran(rajma, {{TargetKind::kZone, {7.0, 2.0}}}, 8.0),  // unmapped, zone b
      Ran(rajma, {{TargetKind::kZone, {2.0, 2.0}}}),       // zone a: wrong
      Ran(exact, {{TargetKind::kZone, {2.0, 2.0}}}),       // mapped, yet a zone
      Ran(exact, {{TargetKind::kProduct, {8.0, 1.0}}}),    // another product
      Ran(exact, {}),                                      // nothing
      Ran(ghost, {{TargetKind::kZone, {9.0, 3.0}}}),       // not stocked
      Ran(dish,
          {{TargetKind::kZone, {6.0, 3.0}}, {TargetKind::kProduct, {1.0, 1.4}}},
          12.0),
  };
  const SearchScore score = ScoreSearch(runs, s.truth);
  ASSERT_EQ(score.rows.size(), runs.size());
  const std::vector<std::string> want = {"exact_hit",
                                         "fallback_correct",
                                         "wrong_zone",
                                         "missed_mapped",
                                         "wrong_product",
                                         "no_target",
                                         "fallback_correct",
                                         "fallback_correct"};
  for (size_t i = 0; i < want.size(); ++i)
    EXPECT_EQ(score.rows[i].outcome, want[i]) << i;
  EXPECT_TRUE(score.rows[0].targets[0].mapped);
  EXPECT_FALSE(score.rows[1].targets[0].mapped);
  EXPECT_EQ(score.rows[1].targets[0].target_zone, "b");
  EXPECT_NEAR(
      score.rows[0].targets[0].instance_distance_m, std::hypot(0.1, 0.2), 1e-9);
  EXPECT_EQ(score.rows[6].targets[0].correct_skus, 0);
  // The dish: each ingredient is met by the candidate that suits it.
  EXPECT_EQ(score.rows[7].targets_met, 2);
  EXPECT_EQ(score.rows[7].targets[0].outcome, "exact_hit");
  EXPECT_EQ(score.rows[7].targets[1].outcome, "fallback_correct");
  EXPECT_EQ(score.queries, 8);
  EXPECT_EQ(score.success, 4);
  EXPECT_EQ(score.exact_hit, 1);
  EXPECT_EQ(score.fallback_correct, 3);
  EXPECT_EQ(score.targets, 9);
  EXPECT_EQ(score.targets_met, 5);
  EXPECT_EQ(score.routed, 3);
  EXPECT_NEAR(score.mean_route_m, 8.0, 1e-12);
  // by_type in QueryTypes() order, only the types present.
  ASSERT_EQ(score.by_type.size(), 3u);
  EXPECT_EQ(score.by_type[0].type, "exact");
  EXPECT_EQ(score.by_type[0].queries, 6);
  EXPECT_EQ(score.by_type[0].success, 2);
  const nlohmann::json j = ToJson(score);
  EXPECT_NEAR(j["lenient"]["success_rate"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(j["lenient"]["failures"]["wrong_zone"], 1);
  EXPECT_EQ(j["by_type"][0]["lenient"]["failures"]["no_target"], 1);
  // Unlabelled product targets are no strict hit; the zone answers stand.
  EXPECT_EQ(score.rows[0].strict_outcome, "wrong_product");
  EXPECT_EQ(score.rows[1].strict_outcome, "fallback_correct");
  EXPECT_NEAR(j["success_rate"].get<double>(), 2.0 / 8.0, 1e-12);
}

// A product answer with its label, as the search returns it.
QueryRun RanLabelled(const scenes::SearchQuery& q,
                     TargetKind kind,
                     const Vector2d& p,
                     const char* name) {
  QueryRun r = Ran(q, {{kind, p}});
  if (kind == TargetKind::kProduct) {
    semantic::SearchHit hit;
    hit.name = name;
    r.answer.hits.push_back(hit);
    r.answer.targets[0].hit = 0;
  }
  return r;
}

// The per-split figures count each split's queries only, and add up to the
// overall ones (which count every query, whatever its split).
TEST(ScoreSearch, EachSplitIsScoredOverItsOwnQueries) {
  const Store s;
  auto query = [](const char* id, const char* type, const char* split) {
    scenes::SearchQuery q = Query(id, type, {Asks("Laxmi", "Chana Dal")});
    q.split = split;
    return q;
  };
  const auto d1 = query("d1", "exact", "dev");
  const auto d2 = query("d2", "shopper", "dev");
  const auto t1 = query("t1", "exact", "test");
  const auto t2 = query("t2", "shopper", "test");
  const auto t3 = query("t3", "shopper", "test");
  const Vector2d near(1.3, 1.0), far(8.0, 1.0);
  const std::vector<QueryRun> runs = {
      RanLabelled(d1, TargetKind::kProduct, near, "Laxmi Chana Dal"),  // hit
      RanLabelled(d2, TargetKind::kProduct, far, "Swad Rajma"),        // wrong
      RanLabelled(t1, TargetKind::kProduct, near, "Laxmi Chana Dal"),  // hit
      // Lenient only: near the chana dal, but labelled as something else.
      RanLabelled(t2, TargetKind::kProduct, near, "Swad Rajma"),
      RanLabelled(t3, TargetKind::kProduct, far, "Swad Rajma"),  // wrong
  };
  const SearchScore score = ScoreSearch(runs, s.truth);
  ASSERT_EQ(score.by_split.size(), 2u);
  const SplitSummary& dev = score.by_split[0];
  const SplitSummary& test = score.by_split[1];
  EXPECT_EQ(dev.split, "dev");
  EXPECT_EQ(test.split, "test");
  EXPECT_EQ(dev.total.queries, 2);
  EXPECT_EQ(test.total.queries, 3);
  EXPECT_EQ(dev.total.strict.success, 1);
  EXPECT_EQ(test.total.strict.success, 1);
  EXPECT_EQ(test.total.success, 2);  // lenient: t2 too
  EXPECT_EQ(score.strict.success,
            dev.total.strict.success + test.total.strict.success);
  EXPECT_EQ(score.success, dev.total.success + test.total.success);
  ASSERT_EQ(test.by_type.size(), 2u);
  EXPECT_EQ(test.by_type[0].type, "exact");
  EXPECT_EQ(test.by_type[1].type, "shopper");
  EXPECT_EQ(test.by_type[1].queries, 2);
  EXPECT_EQ(test.by_type[1].strict.success, 0);
  EXPECT_EQ(test.by_type[1].success, 1);
  const nlohmann::json j = ToJson(score);
  EXPECT_EQ(j["splits"], nlohmann::json({"dev", "test"}));
  EXPECT_EQ(j["queries"], 5);  // overall: every query
  EXPECT_EQ(j["dev"]["queries"], 2);
  EXPECT_NEAR(j["dev"]["success_rate"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["test"]["success_rate"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["test"]["exact_hit_rate"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(
      j["test"]["lenient"]["success_rate"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(j["test"]["by_type"][1]["type"], "shopper");
  EXPECT_EQ(j["test"]["failures"]["wrong_product"], 2);
  EXPECT_EQ(j["rows"][3]["split"], "test");
  // A set with one split writes only that one.
  const SearchScore only_dev = ScoreSearch({runs[0], runs[1]}, s.truth);
  EXPECT_EQ(ToJson(only_dev)["splits"], nlohmann::json({"dev"}));
  EXPECT_FALSE(ToJson(only_dev).contains("test"));
}

// Each strict rule, with a case the lenient reading accepts and the strict
// one rejects, and one both accept.
TEST(ScoreSearch, StrictScoringChecksTheLabelTheWalkAndTheKind) {
  Store s;
  const auto exact = Query("exact", "exact", {Asks("Laxmi", "Chana Dal")});
  const auto rajma = Query("rajma", "exact", {Asks("Swad", "Rajma")});
  // "lenient/strict"
  auto outcomes = [&](const QueryRun& run) {
    const SearchScore score = ScoreSearch({run}, s.truth);
    return score.rows[0].outcome + "/" + score.rows[0].strict_outcome;
  };
  // The right product, labelled right, a step away: both hit.
  EXPECT_EQ(outcomes(RanLabelled(
                exact, TargetKind::kProduct, {1.1, 1.2}, "Laxmi Chana Dal")),
            "exact_hit/exact_hit");
  // Label: another product's entry next to the chana dal.
  EXPECT_EQ(outcomes(RanLabelled(
                exact, TargetKind::kProduct, {1.1, 1.2}, "Swad Rajma")),
            "exact_hit/wrong_product");
  // Kind: the rajma is not mapped; a product target in its zone (another
  // product) is no fallback, a zone target is.
  EXPECT_EQ(outcomes(RanLabelled(
                rajma, TargetKind::kProduct, {7.0, 3.0}, "Swad Kala Chana")),
            "fallback_correct/wrong_product");
  EXPECT_EQ(outcomes(RanLabelled(rajma, TargetKind::kZone, {7.0, 3.0}, "")),
            "fallback_correct/fallback_correct");
  // Walk: a gondola between the answer and the product (0.8 m straight,
  // a walk of several metres around its end).
  for (int r = 13; r <= 16; ++r)
    for (int c = 0; c < 60; ++c) s.grid.set(c, r, map::Cell::kOccupied);
  const QueryRun across =
      RanLabelled(exact, TargetKind::kProduct, {1.0, 1.8}, "Laxmi Chana Dal");
  EXPECT_EQ(outcomes(across), "exact_hit/wrong_product");
  // With the gondola's end near, the walk is short enough.
  for (int r = 13; r <= 16; ++r)
    for (int c = 12; c < 60; ++c) s.grid.set(c, r, map::Cell::kFree);
  const SearchScore around = ScoreSearch({across}, s.truth);
  EXPECT_EQ(around.rows[0].strict_outcome, "exact_hit");
  EXPECT_GT(around.rows[0].targets[0].strict_walk_m, 0.8);
  EXPECT_LE(around.rows[0].targets[0].strict_walk_m, 1.5);
}

// A mislabelled entry near the product does not make it "mapped": a zone
// answer is then a correct fallback.
TEST(ScoreSearch, AnEntryWithTheWrongLabelDoesNotMapTheProduct) {
  Store s;
  s.products[0].label = {
      .name = "Swad Rajma", .brand = "Swad", .category = "beans"};
  const auto exact = Query("exact", "exact", {Asks("Laxmi", "Chana Dal")});
  const SearchScore score =
      ScoreSearch({Ran(exact, {{TargetKind::kZone, {3.0, 2.0}}})}, s.truth);
  EXPECT_FALSE(score.rows[0].targets[0].mapped);
  EXPECT_EQ(score.rows[0].outcome, "fallback_correct");
  // A blurry-only entry does not count either.
  s.products[0].label = {.name = "Laxmi Chana Dal", .brand = "Laxmi"};
  s.products[0].sharp = false;
  EXPECT_FALSE(
      ScoreSearch({Ran(exact, {{TargetKind::kZone, {3.0, 2.0}}})}, s.truth)
          .rows[0]
          .targets[0]
          .mapped);
}

// A product target on a shelf (no zone in its own cell) takes the nearest
// zone cell within zone_search_m.
TEST(ScoreSearch, AShelfTargetTakesTheNearestZoneCell) {
  Store s;
  for (int r = 5; r < 15; ++r)
    for (int c = 52; c < 80; ++c) s.raster.at<uint8_t>(r, c) = 0;  // a shelf
  const auto rajma = Query("rajma", "exact", {Asks("Swad", "Rajma")});
  const SearchScore score =
      ScoreSearch({Ran(rajma, {{TargetKind::kProduct, {5.8, 1.0}}})},
                  s.truth);  // 2.2 m off
  EXPECT_EQ(score.rows[0].targets[0].target_zone, "b");
  EXPECT_EQ(score.rows[0].outcome, "fallback_correct");
  s.truth.zone_search_m = 0.2;
  EXPECT_EQ(
      ScoreSearch({Ran(rajma, {{TargetKind::kProduct, {5.8, 1.0}}})}, s.truth)
          .rows[0]
          .outcome,
      "wrong_product");
}

}  // namespace
}  // namespace gist::metrics
