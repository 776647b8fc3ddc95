#include "gist/metrics/localization_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace gist::metrics {
namespace {

using localize::Hypothesis;
using localize::Pose2d;

Hypothesis H(double x, double y, double heading) {
  Hypothesis h;
  h.p_m = {x, y};
  h.heading_rad = heading;
  return h;
}

TEST(ScoreQuery, TopKIsTheBestOfTheKAndZonesCompare) {
  const Pose2d truth{{0, 0}, 0};
  const std::vector<Hypothesis> top = {
      H(3, 4, 0), H(0, 2, 0), H(6, 8, 0), H(0.5, 0, 0), H(1, 0, 0)};
  LocalizedFrame f = ScoreQuery(7,
                                truth,
                                top,
                                4,
                                "dairy",
                                "dairy",
                                {1, 2},
                                {5},
                                LocalizationScoreOptions{});
  EXPECT_TRUE(f.has_labels);
  EXPECT_DOUBLE_EQ(f.error_top1_m, 5.0);
  EXPECT_DOUBLE_EQ(f.error_top3_m, 2.0);
  EXPECT_DOUBLE_EQ(f.error_top5_m, 0.5);
  EXPECT_TRUE(f.zone_correct);
  EXPECT_TRUE(f.top1_error);  // 5 m > 2 m
  EXPECT_FALSE(f.mirrored);   // nothing seen in common
  EXPECT_FALSE(f.repeated);
  // No zone at the truth is never "correct".
  EXPECT_FALSE(ScoreQuery(7, truth, top, 4, "", "", {}, {}, {}).zone_correct);
}

TEST(ScoreQuery, MirroredNeedsOppositeHeadingAndSharedProducts) {
  const Pose2d truth{{0, 0}, 0};
  const LocalizationScoreOptions o;
  // Across the aisle, looking back at the same shelf stretch.
  auto m = ScoreQuery(1,
                      truth,
                      {H(0, 3, std::numbers::pi)},
                      3,
                      "a",
                      "a",
                      {1, 2, 3},
                      {2, 3, 4},
                      o);
  EXPECT_NEAR(m.overlap, 0.5, 1e-12);
  EXPECT_NEAR(m.heading_error_deg, 180.0, 1e-9);
  EXPECT_TRUE(m.mirrored);
  // Same products, same heading, far away: repeated, not mirrored.
  auto r = ScoreQuery(1, truth, {H(5, 0, 0.1)}, 3, "a", "b", {1, 2}, {1, 2}, o);
  EXPECT_TRUE(r.repeated);
  EXPECT_FALSE(r.mirrored);
  // Opposite heading but near: not an error at all.
  auto n = ScoreQuery(
      1, truth, {H(1, 0, std::numbers::pi)}, 3, "a", "a", {1}, {1}, o);
  EXPECT_FALSE(n.top1_error);
  EXPECT_FALSE(n.mirrored);
}

TEST(SummariseOneShot, MeansSdsZoneAccuracyAndMirroredShare) {
  const Pose2d truth{{0, 0}, 0};
  std::vector<LocalizedFrame> rows;
  rows.push_back(ScoreQuery(0, truth, {H(1, 0, 0)}, 2, "z", "z", {}, {}, {}));
  rows.push_back(ScoreQuery(1, truth, {H(3, 0, 0)}, 2, "z", "y", {}, {}, {}));
  rows.push_back(ScoreQuery(
      2, truth, {H(0, 5, std::numbers::pi)}, 2, "z", "z", {1}, {1}, {}));
  rows.push_back(
      ScoreQuery(3, truth, {}, 0, "z", "", {}, {}, {}));  // no labels
  const OneShotTable t = SummariseOneShot(rows);
  EXPECT_EQ(t.frames, 4);
  EXPECT_EQ(t.no_labels, 1);
  EXPECT_EQ(t.top1.n, 3);
  EXPECT_DOUBLE_EQ(t.top1.mean, 3.0);
  EXPECT_DOUBLE_EQ(t.top1.sd, 2.0);         // sample sd of 1, 3, 5
  EXPECT_DOUBLE_EQ(t.top1_zone.mean, 3.0);  // frames 0 and 2: 1 and 5
  EXPECT_DOUBLE_EQ(t.zone_accuracy, 2.0 / 3.0);
  EXPECT_EQ(t.top1_errors, 2);  // 3 m and 5 m
  EXPECT_EQ(t.mirrored, 1);
  EXPECT_DOUBLE_EQ(t.mirrored_share, 0.5);
  const nlohmann::json j = ToJson(t, &rows);
  EXPECT_DOUBLE_EQ(j["top1_m"].get<double>(), 3.0);
  EXPECT_EQ(j["rows"].size(), 4u);
  EXPECT_TRUE(ToJson(SummariseOneShot({}))["top1_m"].is_null());
}

TEST(ShelfFacingFrames, LooksIntoAStockedFaceWithinRange) {
  scenes::Scene scene;
  scenes::Fixture f;
  f.id = "F1";
  scenes::ShelfFace face;
  face.a = {0, 2};
  face.b = {4, 2};
  face.normal = {0, -1};  // the aisle is below (y < 2)
  f.faces.push_back(face);
  scene.fixtures.push_back(f);
  scenes::Placement p;
  p.fixture_id = "F1";
  scene.placements.push_back(p);
  const double up = std::numbers::pi / 2;
  const std::vector<Pose2d> poses = {
      {{2, 0.5}, up},        // facing it, 1.5 m
      {{2, 0.5}, -up},       // back to it
      {{2, -3}, up},         // 5 m away
      {{2, 0.5}, up + 1.2},  // 69° off the normal
      {{6, 0.5}, up}};       // past the face's end
  EXPECT_EQ(ShelfFacingFrames(scene, poses, {}), std::vector<int>{0});
  scene.placements.clear();  // an empty face is not a shelf to face
  EXPECT_TRUE(ShelfFacingFrames(scene, poses, {}).empty());
}

TEST(SampleFrames, SeededSortedWithoutReplacement) {
  std::vector<int> c(100);
  for (int i = 0; i < 100; ++i) c[i] = 3 * i;
  const auto a = SampleFrames(c, 20, 1);
  EXPECT_EQ(a.size(), 20u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 20u);
  EXPECT_EQ(a, SampleFrames(c, 20, 1));
  EXPECT_NE(a, SampleFrames(c, 20, 2));
  EXPECT_EQ(SampleFrames(c, 500, 1), c);
}

TEST(ScoreFilter, ConvergenceTimeFinalErrorAndComparison) {
  std::vector<Pose2d> truth, one_shot;
  std::vector<double> t;
  std::vector<localize::ParticleStep> steps;
  std::vector<bool> has;
  for (int i = 0; i < 50; ++i) {
    truth.push_back({{0.1 * i, 0}, 0});
    t.push_back(10.0 + 0.25 * i);
    localize::ParticleStep s;
    // 4 m off until frame 20, then 0.2 m; one blip at frame 10 below 1 m.
    const double err = (i >= 20 || i == 10) ? 0.2 : 4.0;
    s.estimate = {{0.1 * i, err}, 0};
    s.converged = i >= 20;
    steps.push_back(s);
    one_shot.push_back({{0.1 * i + 3.0, 0}, 0});
    has.push_back(i % 2 == 0);
  }
  const FilterScore s =
      ScoreFilter(truth, t, steps, one_shot, has, LocalizationScoreOptions{});
  EXPECT_EQ(s.frames, 50);
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.converge_frame, 20);  // the blip at 10 does not hold for 2 s
  EXPECT_DOUBLE_EQ(s.time_to_converge_s, 5.0);
  EXPECT_NEAR(s.final_error_m, 0.2, 1e-12);
  EXPECT_TRUE(s.final_flag);
  EXPECT_NEAR(s.one_shot.mean, 3.0, 1e-12);
  EXPECT_EQ(s.one_shot.n, 25);
  EXPECT_NEAR(s.filter_within_1m, 31.0 / 50, 1e-12);
  EXPECT_EQ(ToJson(s)["error_over_time"].size(), 50u);
}

}  // namespace
}  // namespace gist::metrics
