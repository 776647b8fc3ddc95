#include "gist/map/scan_matching.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gist/map/pose_graph_2d.h"

namespace gist::map {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An L-shaped room corner with a pillar and a shelf run, sampled every
// 2.5 cm: structure in both directions, no symmetry.
std::vector<Eigen::Vector2f> World() {
  std::vector<Eigen::Vector2f> w;
  for (double x = 0; x <= 6; x += 0.025) w.emplace_back(x, 0);
  for (double y = 0; y <= 5; y += 0.025) w.emplace_back(0, y);
  for (double x = 0; x <= 2; x += 0.025) w.emplace_back(x, 5);
  for (double a = 0; a < 2 * kPi; a += 0.05)
    w.emplace_back(3 + 0.3 * std::cos(a), 2 + 0.3 * std::sin(a));
  for (double y = 1; y <= 4; y += 0.025) w.emplace_back(5, y);
  return w;
}

// The world's points within `range` of the pose, in the pose's frame.
std::vector<Eigen::Vector2f> ScanFrom(const Pose2& pose, double range) {
  std::vector<Eigen::Vector2f> scan;
  const Pose2 inv = pose.Inverse();
  for (const auto& p : World()) {
    const Eigen::Vector2d d = p.cast<double>() - pose.translation();
    if (d.norm() <= range)
      scan.push_back((inv * p.cast<double>()).cast<float>());
  }
  return scan;
}

TEST(Pose2, ComposesAndInverts) {
  const Pose2 a{1, 2, 0.5}, b{-0.3, 0.7, -1.2};
  const Pose2 ab = a * b;
  const Pose2 back = a.Inverse() * ab;
  EXPECT_NEAR(back.x, b.x, 1e-12);
  EXPECT_NEAR(back.y, b.y, 1e-12);
  EXPECT_NEAR(back.yaw, b.yaw, 1e-12);
  const Eigen::Vector2d p(0.4, -0.9);
  EXPECT_TRUE(((a * b) * p).isApprox(a * (b * p)));
  EXPECT_NEAR(WrapAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-kPi / 2 - 2 * kPi), -kPi / 2, 1e-12);
}

TEST(LikelihoodField, IsOneOnPointsAndFallsOffWithDistance) {
  const std::vector<Eigen::Vector2f> pts = {{0, 0}, {1, 0}};
  const LikelihoodField f = LikelihoodField::Build(pts, {0.05, 0.05, 0.5});
  ASSERT_FALSE(f.empty());
  EXPECT_NEAR(f.Score({{0, 0}}, {}), 1.0, 1e-6);
  const double near = f.Score({{0.0f, 0.05f}}, {});
  const double far = f.Score({{0.0f, 0.2f}}, {});
  EXPECT_NEAR(near, std::exp(-0.5), 0.02);
  EXPECT_LT(far, 0.01);
  EXPECT_EQ(f.Score({{50.0f, 50.0f}}, {}), 0.0);  // outside
}

TEST(MatchScan, RecoversAnOffsetWithinTheWindow) {
  const Pose2 truth{2.0, 1.5, 0.3};
  const LikelihoodField field =
      LikelihoodField::Build(World(), LikelihoodFieldOptions{});
  const std::vector<Eigen::Vector2f> scan = ScanFrom(truth, 4.0);
  const Pose2 predicted{truth.x + 0.07, truth.y - 0.06, truth.yaw + 0.02};
  const ScanMatch m = MatchScan(field, scan, predicted, {0.15, 0.04}, {});
  EXPECT_NEAR(m.pose.x, truth.x, 0.02);
  EXPECT_NEAR(m.pose.y, truth.y, 0.02);
  EXPECT_NEAR(m.pose.yaw, truth.yaw, 0.005);
  EXPECT_GT(m.score, 0.9);
  EXPECT_GE(m.score, m.search_score);
  EXPECT_GT(m.candidates, 100);
}

TEST(MatchScan, RefinementBeatsTheGridBetweenCells) {
  // The truth sits between cells: the search alone is off by up to half a
  // cell; the refinement does no worse and stays within the field's own
  // quantisation (its points are binned to 5 cm cells).
  const Pose2 truth{2.013, 1.538, 0.3};
  const LikelihoodField field =
      LikelihoodField::Build(World(), LikelihoodFieldOptions{});
  const std::vector<Eigen::Vector2f> scan = ScanFrom(truth, 4.0);
  ScanMatchOptions coarse;
  coarse.refine = false;
  const Pose2 predicted{2.0, 1.5, 0.3};
  const ScanMatch a = MatchScan(field, scan, predicted, {0.1, 0.02}, coarse);
  const ScanMatch b = MatchScan(field, scan, predicted, {0.1, 0.02}, {});
  const double ea = (a.pose.translation() - truth.translation()).norm();
  const double eb = (b.pose.translation() - truth.translation()).norm();
  EXPECT_LT(eb, 0.03);
  EXPECT_LE(eb, ea + 1e-9);
}

TEST(SearchScan, FindsTheExhaustiveSearchesBestInAWideWindow) {
  const Pose2 truth{2.5, 2.5, -0.4};
  const LikelihoodField field =
      LikelihoodField::Build(World(), LikelihoodFieldOptions{});
  const std::vector<Eigen::Vector2f> scan = ScanFrom(truth, 4.0);
  const Pose2 predicted{truth.x - 0.8, truth.y + 0.6, truth.yaw + 0.08};
  ScanMatchOptions o;
  o.refine = false;
  const CorrelativeWindow w{1.2, 0.12};
  const ScanMatch bnb = SearchScan(field, scan, predicted, w, o);
  const ScanMatch full = MatchScan(field, scan, predicted, w, o);
  EXPECT_NEAR(bnb.search_score, full.search_score, 1e-6);
  EXPECT_LT(bnb.candidates, full.candidates / 5);  // the bound prunes
  EXPECT_NEAR(bnb.pose.x, truth.x, 0.05);
  EXPECT_NEAR(bnb.pose.y, truth.y, 0.05);
  EXPECT_LT(bnb.runner_up, bnb.score);
}

TEST(SearchScan, ARepetitiveWorldHasARunnerUpAsGoodAsTheBest) {
  // Parallel walls 2 m apart: shifted by one pitch the scan fits as well,
  // which is what the caller's margin check rejects.
  std::vector<Eigen::Vector2f> rows;
  for (int r = 0; r < 6; ++r)
    for (double x = 0; x <= 12; x += 0.025) rows.emplace_back(x, 2.0 * r);
  const LikelihoodField field =
      LikelihoodField::Build(rows, LikelihoodFieldOptions{});
  std::vector<Eigen::Vector2f> scan;
  for (double x = -2; x <= 2; x += 0.05) {
    scan.emplace_back(x, -1.0);
    scan.emplace_back(x, 1.0);
  }
  const ScanMatch m =
      SearchScan(field, scan, Pose2{6, 5, 0}, {2.5, 0.05}, ScanMatchOptions{});
  EXPECT_GT(m.score, 0.9);
  EXPECT_GT(m.runner_up, m.score - 0.05);
}

TEST(VoxelFilter, KeepsOnePointPerCellInInputOrder) {
  const std::vector<Eigen::Vector2f> pts = {
      {0.01f, 0.01f}, {0.02f, 0.02f}, {0.3f, 0.0f}, {0.04f, 0.01f}};
  const auto out = VoxelFilter(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], pts[0]);
  EXPECT_EQ(out[1], pts[2]);
}

TEST(PoseGraph2d, LoopClosureSpreadsTheDriftOverTheLoop) {
  // A square loop of 40 nodes; the odometry turns 1° too little at each
  // node, so the chain does not close. A closure from the last node to the
  // first pulls it shut.
  const int n = 40;
  std::vector<Pose2> truth;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    truth.push_back({5 * std::cos(a), 5 * std::sin(a), WrapAngle(a + kPi / 2)});
  }
  PoseGraph2d g;
  g.AddNode(truth[0]);
  for (int i = 1; i < n; ++i) {
    Pose2 rel = truth[i - 1].Inverse() * truth[i];
    rel.yaw -= 1.0 * kPi / 180;
    g.AddNode(g.pose(i - 1) * rel);
    g.AddConstraint({i - 1, i, rel, 0.05, 0.02, false});
  }
  const double before =
      (g.pose(n - 1).translation() - truth[n - 1].translation()).norm();
  g.AddConstraint(
      {0, n - 1, truth[0].Inverse() * truth[n - 1], 0.02, 0.005, true});
  const PoseGraphSummary s = g.Optimize({});
  const double after =
      (g.pose(n - 1).translation() - truth[n - 1].translation()).norm();
  EXPECT_GT(before, 2.0);
  EXPECT_LT(after, 0.3);
  EXPECT_LT(s.final_cost, s.initial_cost);
  EXPECT_EQ(g.pose(0).x, truth[0].x);  // node 0 is held
}

TEST(PoseGraph2d, OneFalseClosureDoesNotFoldTheGraph) {
  // A straight corridor walked with exact odometry and a wrong closure that
  // claims the last node is where the first is.
  PoseGraph2d g;
  g.AddNode({0, 0, 0});
  for (int i = 1; i < 30; ++i) {
    g.AddNode({0.5 * i, 0, 0});
    g.AddConstraint({i - 1, i, {0.5, 0, 0}, 0.02, 0.005, false});
  }
  // Closures between consecutive pairs keep their truth; one is false.
  for (int i = 2; i < 30; i += 3)
    g.AddConstraint({i - 2, i, {1.0, 0, 0}, 0.05, 0.01, true});
  g.AddConstraint({0, 29, {0.3, 0, 0}, 0.05, 0.01, true});
  g.Optimize({});
  EXPECT_NEAR(g.pose(29).x, 14.5, 0.3);
  EXPECT_GT(g.Residual(static_cast<int>(g.constraints().size()) - 1), 3.0);
}

TEST(PoseGraph2d, InactiveConstraintsAreLeftOut) {
  PoseGraph2d g;
  g.AddNode({0, 0, 0});
  g.AddNode({1, 0, 0});
  g.AddConstraint({0, 1, {1, 0, 0}, 0.02, 0.005, false});
  g.AddConstraint({0, 1, {3, 0, 0}, 0.02, 0.005, false});
  g.set_active(1, false);
  g.Optimize({});
  EXPECT_NEAR(g.pose(1).x, 1.0, 1e-6);
  EXPECT_GT(g.Residual(1), 50.0);  // still computed, for the caller's check
  g.set_active(1, true);
  g.Optimize({});
  EXPECT_NEAR(g.pose(1).x, 2.0, 1e-3);  // the two averaged
}

TEST(PoseGraph2d, AxisConstraintsRemoveAHeadingDrift) {
  // A straight corridor along a wall at 20° in the map frame; the odometry
  // turns 0.1° too far at every node. Each node sees the wall at
  // 20° − its true heading, which the axis constraints turn into an absolute
  // heading (modulo a quarter turn), whatever the first node's heading.
  const double wall = 20 * kPi / 180;
  const int n = 60;
  PoseGraph2d g;
  std::vector<Pose2> truth;
  for (int i = 0; i < n; ++i)
    truth.push_back({0.3 * i * std::cos(wall),
                     0.3 * i * std::sin(wall),
                     wall + 0.1 * std::sin(0.3 * i)});
  g.AddNode(truth[0]);
  for (int i = 1; i < n; ++i) {
    Pose2 rel = truth[i - 1].Inverse() * truth[i];
    rel.yaw += 0.1 * kPi / 180;
    g.AddNode(g.pose(i - 1) * rel);
    g.AddConstraint({i - 1, i, rel, 0.01, 0.002, false});
  }
  const double before =
      std::abs(WrapAngle(g.pose(n - 1).yaw - truth[n - 1].yaw));
  EXPECT_FALSE(g.axis().has_value());
  // The local direction is seen modulo a quarter turn: +90° is the same.
  for (int i = 0; i < n; ++i)
    g.AddAxisConstraint({i,
                         WrapAngle(wall - truth[i].yaw + (i % 2) * kPi / 2),
                         0.3 * kPi / 180});
  ASSERT_TRUE(g.axis().has_value());
  g.Optimize({});
  const double after =
      std::abs(WrapAngle(g.pose(n - 1).yaw - truth[n - 1].yaw));
  EXPECT_GT(before, 5 * kPi / 180);
  EXPECT_LT(after, 0.5 * kPi / 180) << after * 180 / kPi << "°";
  EXPECT_NEAR(*g.axis(), wall, 0.5 * kPi / 180);
  for (int k = 0; k < n; ++k) EXPECT_LT(std::abs(g.AxisError(k)), 0.01);
  EXPECT_NEAR(g.pose(0).yaw, truth[0].yaw, 1e-12);  // node 0 is held
}

// A walk whose odometry turns 0.1°/s too far: 30 s down a corridor no
// closure reaches, then two laps of a circle, the second closing on the
// first. Returns the corridor's end heading error (rad) after optimising,
// with or without the yaw-rate bias estimated.
double CorridorHeadingErrorAfterLaps(bool estimate_bias, double* bias) {
  const double rate = 0.1 * kPi / 180;  // rad/s, one node a second
  std::vector<Pose2> truth;
  for (int i = 0; i < 30; ++i) truth.push_back({0.5 * i, 0, 0});
  const Pose2 centre{15, 5, 0};
  for (int i = 0; i < 80; ++i) {
    const double a = -kPi / 2 + 2 * kPi * (i % 40) / 40;
    truth.push_back({centre.x + 5 * std::cos(a),
                     centre.y + 5 * std::sin(a),
                     WrapAngle(a + kPi / 2)});
  }
  PoseGraph2d g;
  if (estimate_bias) g.EnableYawRateBias(1 * kPi / 180);  // a loose prior
  g.AddNode(truth[0]);
  const int n = static_cast<int>(truth.size());
  for (int i = 1; i < n; ++i) {
    Pose2 rel = truth[static_cast<size_t>(i) - 1].Inverse() *
                truth[static_cast<size_t>(i)];
    rel.yaw += rate;
    g.AddNode(g.pose(i - 1) * rel);
    g.AddConstraint({i - 1, i, rel, 0.02, 0.003, false, true, 1.0});
  }
  for (int i = 70; i < n; i += 2)
    g.AddConstraint({i - 40,
                     i,
                     truth[static_cast<size_t>(i) - 40].Inverse() *
                         truth[static_cast<size_t>(i)],
                     0.02,
                     0.002,
                     true});
  g.Optimize({});
  *bias = g.yaw_rate_bias();
  return std::abs(WrapAngle(g.pose(29).yaw - truth[29].yaw));
}

TEST(PoseGraph2d, TheYawRateBiasTurnsBackTheWalkNoClosureReaches) {
  double bias = 0;
  const double without = CorridorHeadingErrorAfterLaps(false, &bias);
  EXPECT_EQ(bias, 0.0);
  const double with = CorridorHeadingErrorAfterLaps(true, &bias);
  EXPECT_NEAR(without, 29 * 0.1 * kPi / 180, 0.2 * kPi / 180);
  EXPECT_LT(with, 0.3 * kPi / 180) << with * 180 / kPi << "°";
  EXPECT_NEAR(bias, 0.1 * kPi / 180, 0.02 * kPi / 180);
}

TEST(PoseGraph2d, TheYawRateBiasCorrectsOnlyOdometryConstraints) {
  // Odometry over 2 s says the node turned 0.05 rad, a scan match (dt 0,
  // the heading itself) says it did not: the bias explains part of the
  // difference, against its prior, and corrects the odometry alone.
  PoseGraph2d g;
  g.EnableYawRateBias(0.01);
  g.AddNode({0, 0, 0});
  g.AddNode({1, 0, 0});
  g.AddConstraint({0, 1, {1, 0, 0.05}, 0.02, 0.01, false, true, 2.0});
  g.AddConstraint({0, 1, {1, 0, 0.0}, 0.02, 0.01, false});
  g.Optimize({});
  const double b = g.yaw_rate_bias();
  EXPECT_GT(b, 0.005);
  EXPECT_LT(b, 0.025);
  EXPECT_NEAR(g.Corrected(g.constraints()[0]).yaw, 0.05 - 2 * b, 1e-12);
  EXPECT_EQ(g.Corrected(g.constraints()[1]).yaw, 0.0);
}

TEST(PoseGraph2d, AGraphOfAxisConstraintsAloneOptimises) {
  PoseGraph2d g;
  g.AddNode({0, 0, 0});
  g.AddNode({1, 0, 0.1});
  g.AddAxisConstraint({1, 0.0, 0.01});
  g.Optimize({});
  EXPECT_NEAR(g.AxisError(0), 0.0, 1e-6);
  EXPECT_NEAR(g.pose(0).yaw, 0.0, 0.0);
}

}  // namespace
}  // namespace gist::map
