#include "bench/bench_seeds.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gist::harness::bench {
namespace {

using nlohmann::json;

TEST(ParseSeedList, ListsRangesAndMixes) {
  EXPECT_EQ(*ParseSeedList("1,2,3"), (std::vector<uint64_t>{1, 2, 3}));
  EXPECT_EQ(*ParseSeedList("1-5"), (std::vector<uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(*ParseSeedList("4-5,1"), (std::vector<uint64_t>{4, 5, 1}));
  EXPECT_EQ(*ParseSeedList("7"), (std::vector<uint64_t>{7}));
}

TEST(ParseSeedList, RejectsWhatIsNotAListOfDistinctSeeds) {
  for (const char* bad : {"",
                          ",",
                          "1,,2",
                          "a",
                          "1-",
                          "-3",
                          "3-1",
                          "1,2,1",
                          "1-3,2",
                          "1.5",
                          "0-100",
                          "99999999999999999999"}) {
    auto r = ParseSeedList(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find("--seeds"), std::string::npos) << bad;
  }
  EXPECT_TRUE(ParseSeedList("0-99"));  // 100 seeds: the limit
}

TEST(StudentT975, TabledQuantiles) {
  EXPECT_DOUBLE_EQ(StudentT975(1), 12.706);
  EXPECT_DOUBLE_EQ(StudentT975(2), 4.303);
  EXPECT_DOUBLE_EQ(StudentT975(30), 2.042);
  EXPECT_DOUBLE_EQ(StudentT975(1000), 1.960);
  EXPECT_TRUE(std::isnan(StudentT975(0)));
}

json Results(double iou, json recall) {
  return {{"occupancy", {{"iou_occupied", iou}}},
          {"search", {{"success_rate", recall}}}};
}

const json& Row(const json& summary, const std::string& key) {
  for (const json& r : summary["headline"])
    if (r["key"] == key) return r;
  static const json none;
  ADD_FAILURE() << "no row " << key;
  return none;
}

TEST(SummariseSeeds, MeanSampleSdAndStudentInterval) {
  const json s = SummariseSeeds("ci-small",
                                {{1, "seed-1", Results(0.5, 0.6)},
                                 {2, "seed-2", Results(0.6, nullptr)},
                                 {3, "seed-3", Results(0.7, 0.8)}});
  EXPECT_EQ(s["seeds"], json({1, 2, 3}));
  EXPECT_EQ(s["runs"][1]["dir"], "seed-2");
  const json& iou = Row(s, "occupancy.iou_occupied");
  EXPECT_EQ(iou["n"], 3);
  EXPECT_NEAR(iou["mean"].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(iou["sd"].get<double>(), 0.1, 1e-12);
  const double half = 4.303 * 0.1 / std::sqrt(3.0);
  EXPECT_NEAR(iou["ci95"][0].get<double>(), 0.6 - half, 1e-12);
  EXPECT_NEAR(iou["ci95"][1].get<double>(), 0.6 + half, 1e-12);
  // A seed without the figure is left out of it, and says so.
  const json& search = Row(s, "search.success_rate");
  EXPECT_EQ(search["n"], 2);
  EXPECT_EQ(search["values"], json({0.6, nullptr, 0.8}));
  EXPECT_NEAR(search["mean"].get<double>(), 0.7, 1e-12);
  // Nobody has it: no mean, no interval.
  const json& loc = Row(s, "localization.headline.top1_m");
  EXPECT_EQ(loc["n"], 0);
  EXPECT_TRUE(loc["mean"].is_null());
  EXPECT_TRUE(loc["ci95"].is_null());
}

TEST(SummariseSeeds, OneSeedHasAMeanButNoInterval) {
  const json s = SummariseSeeds("ci-small", {{4, "seed-4", Results(0.5, 0.6)}});
  const json& iou = Row(s, "occupancy.iou_occupied");
  EXPECT_NEAR(iou["mean"].get<double>(), 0.5, 1e-12);
  EXPECT_TRUE(iou["sd"].is_null());
  EXPECT_TRUE(iou["ci95"].is_null());
}

TEST(SeedsTable, OneColumnPerSeedAndTheIntervalBesideTheMean) {
  const json s = SummariseSeeds(
      "ci-small",
      {{1, "seed-1", Results(0.5, 0.6)}, {2, "seed-2", Results(0.7, 0.8)}});
  const auto t = SeedsTable(s);
  ASSERT_EQ(t.columns.size(), 6u);
  EXPECT_EQ(t.columns[4], "Seed 1");
  EXPECT_EQ(t.columns[5], "Seed 2");
  ASSERT_FALSE(t.rows.empty());
  EXPECT_EQ(t.rows[0][0], "Occupancy IoU (occupied)");
  // 0.6 ± 12.706 · 0.1414 / √2 = 0.6 ± 1.271.
  EXPECT_EQ(t.rows[0][1], "0.600 [-0.671, 1.871]");
  EXPECT_EQ(t.rows[0][4], "0.500");
  const std::string md = SeedsReportMarkdown(s, t);
  EXPECT_NE(md.find("[seed 2](seed-2/report.md)"), std::string::npos) << md;
}

}  // namespace
}  // namespace gist::harness::bench
