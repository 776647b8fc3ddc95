#include "sweep/sweep_merge.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>

#include "gist/reports/sweep_figure.h"

namespace gist::harness::sweep {
namespace {

using nlohmann::json;

SweepPlan TwoByTwoTwoSeeds() {
  const json j = json::parse(R"({
    "format_version": 1, "name": "t", "presets": ["ci-small"], "seeds": [1, 2],
    "grid": {"topology.turn_threshold_deg": [30, 90],
             "semantic.keyframes.similarity_threshold": [0.75, 0.9]}})");
  auto spec = SweepSpecFromJson(j, "t.json");
  EXPECT_TRUE(spec.has_value());
  auto plan = PlanSweep(*spec, j, "t.json", "test");
  EXPECT_TRUE(plan.has_value()) << plan.error().message;
  return *plan;
}

// A results.json as bench writes it, its figures made up from the job.
json FakeResults(const SweepJob& job) {
  const double threshold = job.values[0].get<double>();
  const double turn = job.values[1].get<double>();
  return {{"format_version", 1},
          {"preset", job.preset},
          {"seed", job.seed},
          {"config", {{"map", {{"x", 1}}}}},
          {"timings_s", {{"total", 10.0 + job.id}}},
          {"run", {{"wall_s", 3.0 * job.id}}},
          {"keyframes", {{"keyframes", threshold > 0.8 ? 40 + job.seed : 20}}},
          {"topology", {{"turns", turn / 10 + job.seed}, {"ok", true}}},
          {"store", {{"skus", 100 * job.seed}}},
          {"search", {{"query_p99_ms", 0.1 * job.id}, {"queries", nullptr}}},
          {"semantic_map", {{"recall_by_level", {{{"recall", 0.25}}}}}}};
}

std::map<int, json> AllResults(const SweepPlan& plan) {
  std::map<int, json> out;
  for (const auto& job : plan.jobs) out[job.id] = FakeResults(job);
  return out;
}

TEST(SweepMerge, OneRowPerJobMetricColumnsInKeyOrder) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  auto m = MergeSweep(plan, AllResults(plan));
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->rows.size(), 8u);
  EXPECT_EQ(m->metrics,
            (std::vector<std::string>{"keyframes.keyframes",
                                      "semantic_map.recall_by_level[0].recall",
                                      "store.skus",
                                      "topology.ok",
                                      "topology.turns"}));
  const std::string csv = MergedCsv(*m);
  const std::string head = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(head,
            "job,preset,seed,semantic.keyframes.similarity_threshold,"
            "topology.turn_threshold_deg,keyframes.keyframes,"
            "semantic_map.recall_by_level[0].recall,store.skus,topology.ok,"
            "topology.turns");
  EXPECT_NE(csv.find("\n1,ci-small,1,0.75,90,20,0.25,100,1,10\n"),
            std::string::npos)
      << csv;
  // Timings and wall times differ between runners: not in the table.
  EXPECT_EQ(csv.find("timings"), std::string::npos);
  EXPECT_EQ(csv.find("wall"), std::string::npos);
  EXPECT_EQ(csv.find("query_p99_ms"), std::string::npos);
}

TEST(SweepMerge, MovedMetricsAreThoseTheParametersChange) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  auto m = MergeSweep(plan, AllResults(plan));
  ASSERT_TRUE(m.has_value());
  // store.skus changes with the seed only; arrays are not plotted.
  EXPECT_EQ(
      m->moved,
      (std::vector<std::string>{"keyframes.keyframes", "topology.turns"}));
  const auto figures = SweepFigures(*m);
  ASSERT_EQ(figures.size(), 4u);  // 2 moved metrics × 2 parameters
  const SweepFigure& f = figures[0];
  EXPECT_EQ(f.file,
            "keyframes.keyframes--semantic.keyframes.similarity_threshold.png");
  // One series per value of the other parameter; mean and spread over seeds.
  ASSERT_EQ(f.series.size(), 2u);
  EXPECT_EQ(f.series[0].x, (std::vector<double>{0.75, 0.9}));
  EXPECT_DOUBLE_EQ(f.series[0].mean[1], 41.5);
  EXPECT_DOUBLE_EQ(f.series[0].low[1], 41);
  EXPECT_DOUBLE_EQ(f.series[0].high[1], 42);
  const std::string md = SweepSummaryMarkdown(*m, figures);
  EXPECT_NE(md.find("8 of 8 jobs have results"), std::string::npos) << md;
  EXPECT_NE(md.find("| `keyframes.keyframes` | 20 | 41.5 |"), std::string::npos)
      << md;
}

// A tiny noisy count with a large relative range (mirrored views: 2 in one
// run of eight, 0 otherwise) ranks below a small effect every seed agrees
// on, and is marked within noise.
TEST(SweepMerge, EffectsAreRankedAgainstTheSpreadBetweenRuns) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  std::map<int, json> results;
  for (const auto& job : plan.jobs) {
    json r = FakeResults(job);
    const double threshold = job.values[0].get<double>();
    const double turn = job.values[1].get<double>();
    r["localization"] = {
        {"mirrored", threshold < 0.8 && turn == 30 && job.seed == 1 ? 2 : 0}};
    r["occupancy"] = {{"iou_occupied",
                       0.5 + (threshold > 0.8 ? 0.01 : 0.0) + 1e-4 * job.seed}};
    results[job.id] = r;
  }
  auto m = MergeSweep(plan, results);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  const std::string md = SweepSummaryMarkdown(*m, SweepFigures(*m));
  const size_t table = md.find("semantic.keyframes.similarity_threshold");
  ASSERT_NE(table, std::string::npos) << md;
  const size_t iou = md.find("`occupancy.iou_occupied`", table);
  const size_t mirrored = md.find("`localization.mirrored`", table);
  ASSERT_NE(iou, std::string::npos) << md;
  ASSERT_NE(mirrored, std::string::npos) << md;
  EXPECT_LT(iou, mirrored) << md;
  const std::string mirrored_row =
      md.substr(mirrored, md.find('\n', mirrored) - mirrored);
  EXPECT_NE(mirrored_row.find("100.0 % | within noise |"), std::string::npos)
      << mirrored_row;
  const std::string iou_row = md.substr(iou, md.find('\n', iou) - iou);
  EXPECT_EQ(iou_row.find("within noise"), std::string::npos) << iou_row;
}

// Too many combinations of the other parameters to draw one line each: the
// lines collapse to the preset, except the spec's series parameter, which
// stays apart (raw against refined in a drift sweep).
TEST(SweepMerge, TheSeriesParameterStaysApartWhenTheOthersCollapse) {
  const json j = json::parse(R"({
    "format_version": 1, "name": "drift", "presets": ["ci-small"],
    "seeds": [1], "series": "pose_refinement.enabled",
    "grid": {"render.trajectory.drift_translation_fraction": [0, 0.01, 0.03],
             "render.trajectory.drift_yaw_deg_per_min": [0.5, 1, 2],
             "render.trajectory.relocalization_rate_per_min": [0, 1],
             "pose_refinement.enabled": [false, true]}})");
  auto spec = SweepSpecFromJson(j, "drift.json");
  ASSERT_TRUE(spec.has_value()) << spec.error().message;
  auto plan = PlanSweep(*spec, j, "drift.json", "test");
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  const size_t enabled = static_cast<size_t>(
      std::ranges::find(plan->parameters, "pose_refinement.enabled") -
      plan->parameters.begin());
  ASSERT_LT(enabled, plan->parameters.size());
  std::map<int, json> results;
  for (const auto& job : plan->jobs) {
    const bool refined = job.values[enabled].get<bool>();
    results[job.id] = {{"format_version", 1},
                       {"preset", job.preset},
                       {"seed", job.seed},
                       {"occupancy", {{"iou_occupied", refined ? 0.7 : 0.4}}}};
  }
  auto m = MergeSweep(*plan, results);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  int drawn = 0;
  for (const SweepFigure& f : SweepFigures(*m)) {
    if (f.parameter == "pose_refinement.enabled") {
      ASSERT_EQ(f.series.size(), 1u);  // its own axis: one line
      continue;
    }
    ++drawn;
    ASSERT_EQ(f.series.size(), 2u) << f.file;
    EXPECT_EQ(f.series[0].label, "enabled=false");
    EXPECT_EQ(f.series[1].label, "enabled=true");
    for (double v : f.series[0].mean) EXPECT_DOUBLE_EQ(v, 0.4);
    for (double v : f.series[1].mean) EXPECT_DOUBLE_EQ(v, 0.7);
  }
  EXPECT_EQ(drawn, 3);

  json unswept = j;
  unswept["series"] = "occupancy.resolution_m";
  auto bad = SweepSpecFromJson(unswept, "drift.json");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("drift.json.series"), std::string::npos)
      << bad.error().message;
}

TEST(SweepMerge, MissingJobsAreListedAndNullsLeaveEmptyCells) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  auto results = AllResults(plan);
  results.erase(5);
  results[2]["keyframes"]["keyframes"] = nullptr;
  auto m = MergeSweep(plan, results);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->missing, (std::vector<int>{5}));
  const std::string csv = MergedCsv(*m);
  EXPECT_NE(csv.find("\n2,ci-small,1,0.9,30,,0.25,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n5,"), std::string::npos);
  EXPECT_NE(SweepSummaryMarkdown(*m, SweepFigures(*m)).find("missing: jobs 5"),
            std::string::npos);
}

TEST(SweepMerge, SameResultsGiveTheSameBytes) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  auto a = MergeSweep(plan, AllResults(plan));
  auto b = MergeSweep(plan, AllResults(plan));
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(MergedCsv(*a), MergedCsv(*b));
  const auto fa = SweepFigures(*a), fb = SweepFigures(*b);
  ASSERT_EQ(fa.size(), fb.size());
  const cv::Mat ia = reports::DrawSweepPlot(fa[0].axes, fa[0].series);
  const cv::Mat ib = reports::DrawSweepPlot(fb[0].axes, fb[0].series);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
}

TEST(SweepMerge, ResultsOfAnotherJobAreAnError) {
  const SweepPlan plan = TwoByTwoTwoSeeds();
  auto results = AllResults(plan);
  results[3]["seed"] = 9;
  auto m = MergeSweep(plan, results);
  ASSERT_FALSE(m.has_value());
  EXPECT_NE(m.error().message.find("jobs/0003/results.json"), std::string::npos)
      << m.error().message;
}

TEST(SweepFigure, DrawsSeriesAndSpreadOnAWhiteCanvas) {
  reports::PlotSeries s{"a", {30, 60, 90}, {1, 2, 3}, {0.5, 2, 2}, {1.5, 2, 4}};
  const cv::Mat img =
      reports::DrawSweepPlot({"metric", "sub", "x", "y", {}}, {s});
  ASSERT_EQ(img.rows, 460);
  ASSERT_EQ(img.cols, 760);
  // Something besides white and the ink was drawn: the series colour.
  int coloured = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      if (p[0] > 150 && p[2] < 80) ++coloured;  // tableau blue (BGR 180,119,31)
    }
  EXPECT_GT(coloured, 200);
  // No points: still a figure.
  const cv::Mat empty = reports::DrawSweepPlot({"m", "", "x", "y", {}}, {});
  EXPECT_EQ(empty.rows, 460);
}

}  // namespace
}  // namespace gist::harness::sweep
