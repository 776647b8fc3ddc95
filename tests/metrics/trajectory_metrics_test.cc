#include "gist/metrics/trajectory_metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace gist::metrics {
namespace {

namespace fs = std::filesystem;
using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;

// A 30 m arc of radius 5 m at chest height with a 3 cm bob (non-collinear:
// the alignment is well posed), heading along the arc, the camera pitched
// 17° down. Poses 0.25 m apart.
std::vector<Isometry3d> TrajArcWalk(int poses = 121) {
  std::vector<Isometry3d> out;
  for (int k = 0; k < poses; ++k) {
    const double a = 0.05 * k;
    Isometry3d t = Isometry3d::Identity();
    t.translation() = Vector3d(
        5 * std::cos(a), 1.4 + 0.03 * std::sin(0.7 * k), 5 * std::sin(a));
    t.linear() = (AngleAxisd(-a, Vector3d::UnitY()) *
                  AngleAxisd(-0.3, Vector3d::UnitX()))
                     .toRotationMatrix();
    out.push_back(t);
  }
  return out;
}

Isometry3d TrajRigid(double angle_rad,
                     const Vector3d& axis,
                     const Vector3d& t) {
  Isometry3d g = Isometry3d::Identity();
  g.linear() = AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  g.translation() = t;
  return g;
}

TrajectoryError TrajScore(const std::vector<Isometry3d>& est,
                          const std::vector<Isometry3d>& truth,
                          const TrajectoryErrorOptions& options = {}) {
  Result<TrajectoryError> e = ScoreTrajectory(est, truth, options);
  EXPECT_TRUE(e.has_value()) << (e ? "" : e.error().message);
  return e ? *e : TrajectoryError{};
}

TEST(ScoreTrajectory, IdenticalTrajectoriesScoreZero) {
  const auto walk = TrajArcWalk();
  const TrajectoryError e = TrajScore(walk, walk);
  // Tolerance 1e-9: only rounding of the closed-form alignment.
  EXPECT_EQ(e.poses, 121);
  EXPECT_FALSE(e.alignment_degenerate);
  EXPECT_NEAR(e.ate_rmse_m, 0, 1e-9);
  EXPECT_NEAR(e.ate_mean_m, 0, 1e-9);
  EXPECT_NEAR(e.ate_median_m, 0, 1e-9);
  EXPECT_NEAR(e.ate_max_m, 0, 1e-9);
  EXPECT_EQ(e.end_error_m, 0);
  EXPECT_NEAR(e.yaw_rmse_deg, 0, 1e-6);
  EXPECT_GT(e.rpe_pairs, 0);
  EXPECT_NEAR(e.rpe_rmse_m, 0, 1e-9);
  EXPECT_NEAR(e.rpe_rotation_rmse_deg, 0, 1e-6);
}

TEST(ScoreTrajectory, RigidMotionOfTheEstimateIsAlignedAwayButNotTheEndError) {
  const auto truth = TrajArcWalk();
  const Isometry3d g =
      TrajRigid(35 * kDeg, Vector3d(1, 2, 3), Vector3d(0.7, -0.2, 1.5));
  std::vector<Isometry3d> est;
  for (const auto& t : truth) est.push_back(g * t);
  const TrajectoryError e = TrajScore(est, truth);
  // Tolerances: rounding (1e-9 m, 1e-6 deg).
  EXPECT_NEAR(e.ate_rmse_m, 0, 1e-9);
  EXPECT_NEAR(e.ate_max_m, 0, 1e-9);
  EXPECT_NEAR(e.yaw_rmse_deg, 0, 1e-6);
  EXPECT_NEAR(e.rpe_rmse_m, 0, 1e-9);  // relative motion is frame-free
  EXPECT_NEAR(e.rpe_rotation_rmse_deg, 0, 1e-6);
  EXPECT_TRUE(e.truth_T_estimate.isApprox(g.inverse(), 1e-9));
  // Unaligned: the last position as g moved it.
  const Vector3d p = truth.back().translation();
  EXPECT_NEAR(e.end_error_m, (g * p - p).norm(), 1e-12);
  EXPECT_GT(e.end_error_m, 1.0);
}

TEST(ScoreTrajectory, KnownNoisePatternGivesItsRmseMeanMedianMax) {
  // Truth: 8 poses on an ellipse (4 m × 2 m) in the floor plane. Estimate:
  // each position offset vertically by a period-4 pattern summing to 0.
  // Over the 8 poses Σ a_k·(cos φ_k, sin φ_k) = 0 too (φ_{k+4} = φ_k + π),
  // so the cross-covariance stays the truth's own (symmetric, distinct
  // singular values) and the optimal alignment is the identity: the
  // residuals are |a_k| = {0, .1, .2, .3} twice.
  //   RMSE = sqrt((0 + .01 + .04 + .09) / 4) = sqrt(0.035)
  //   mean = median = 0.15, max = 0.3, end error = |a_7| = 0.3.
  const double pattern[4] = {0.0, 0.1, 0.2, -0.3};
  std::vector<Isometry3d> truth, est;
  for (int k = 0; k < 8; ++k) {
    const double phi = 2 * std::numbers::pi * k / 8;
    Isometry3d t = Isometry3d::Identity();
    t.translation() = Vector3d(4 * std::cos(phi), 0, 2 * std::sin(phi));
    truth.push_back(t);
    t.translation().y() += pattern[k % 4];
    est.push_back(t);
  }
  const TrajectoryError e = TrajScore(est, truth);
  EXPECT_FALSE(e.alignment_degenerate);
  EXPECT_TRUE(e.truth_T_estimate.isApprox(Isometry3d::Identity(), 1e-12));
  EXPECT_NEAR(e.ate_rmse_m, std::sqrt(0.035), 1e-12);
  EXPECT_NEAR(e.ate_mean_m, 0.15, 1e-12);
  EXPECT_NEAR(e.ate_median_m, 0.15, 1e-12);
  EXPECT_NEAR(e.ate_max_m, 0.3, 1e-12);
  EXPECT_NEAR(e.end_error_m, 0.3, 1e-12);
  EXPECT_NEAR(e.yaw_rmse_deg, 0, 1e-9);

  // The same noisy estimate moved rigidly scores the same ATE (1e-9 m).
  const Isometry3d g =
      TrajRigid(-70 * kDeg, Vector3d(0.3, 1, -0.2), Vector3d(3, 1, -2));
  std::vector<Isometry3d> moved;
  for (const auto& t : est) moved.push_back(g * t);
  const TrajectoryError m = TrajScore(moved, truth);
  EXPECT_NEAR(m.ate_rmse_m, std::sqrt(0.035), 1e-9);
  EXPECT_NEAR(m.ate_median_m, 0.15, 1e-9);
  EXPECT_NEAR(m.ate_max_m, 0.3, 1e-9);
  EXPECT_GT(m.end_error_m, 1.0);
}

TEST(ScoreTrajectory, YawDriftGivesItsRmseWhateverThePitch) {
  // Positions exact (the alignment is the identity), orientations turned
  // about world +y by θ_k = 0.2°·k on top of the truth's pitched camera:
  // expected sqrt(Σ θ_k² / n). Tolerance 1e-9° (rounding).
  const auto truth = TrajArcWalk();
  std::vector<Isometry3d> est = truth;
  double sum_sq = 0;
  for (size_t k = 0; k < est.size(); ++k) {
    const double theta_deg = 0.2 * static_cast<double>(k);
    sum_sq += theta_deg * theta_deg;
    est[k].linear() =
        AngleAxisd(theta_deg * kDeg, Vector3d::UnitY()).toRotationMatrix() *
        truth[k].linear();
  }
  const TrajectoryError e = TrajScore(est, truth);
  EXPECT_NEAR(e.ate_rmse_m, 0, 1e-9);
  EXPECT_NEAR(e.yaw_rmse_deg, std::sqrt(sum_sq / est.size()), 1e-9);
  EXPECT_GT(e.yaw_rmse_deg, 10.0);

  // A drift of the opposite sign scores the same.
  for (size_t k = 0; k < est.size(); ++k) {
    est[k].linear() =
        AngleAxisd(-0.2 * k * kDeg, Vector3d::UnitY()).toRotationMatrix() *
        truth[k].linear();
  }
  EXPECT_NEAR(
      TrajScore(est, truth).yaw_rmse_deg, std::sqrt(sum_sq / est.size()), 1e-9);

  // Roll is not heading: a level camera (identity, optical axis world +z)
  // rolled 10° about its optical axis scores 0.
  std::vector<Isometry3d> level = TrajArcWalk(5), rolled = level;
  for (auto& t : level) t.linear().setIdentity();
  for (auto& t : rolled)
    t.linear() = AngleAxisd(10 * kDeg, Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(TrajScore(rolled, level).yaw_rmse_deg, 0, 1e-9);
}

TEST(ScoreTrajectory, RpeOnAStraightLineIsTheScaleErrorOverDelta) {
  // Truth: 41 poses 0.5 m apart along world x (20 m); estimate: the same
  // walk 2 % too long. Pairs start at every pose with 10 m of true path
  // after it (i = 0..20, j = i + 20); each relative translation is 10.2 m
  // for 10 m: error 0.2 m exactly (binary-exact path lengths; 1e-12).
  std::vector<Isometry3d> truth, est;
  for (int k = 0; k <= 40; ++k) {
    Isometry3d t = Isometry3d::Identity();
    t.translation() = Vector3d(0.5 * k, 1.4, 0);
    truth.push_back(t);
    t.translation().x() *= 1.02;
    est.push_back(t);
  }
  const TrajectoryError e = TrajScore(est, truth);
  EXPECT_EQ(e.rpe_delta_m, 10.0);
  EXPECT_EQ(e.rpe_pairs, 21);
  EXPECT_NEAR(e.rpe_rmse_m, 0.2, 1e-12);
  EXPECT_NEAR(e.rpe_mean_m, 0.2, 1e-12);
  EXPECT_NEAR(e.rpe_max_m, 0.2, 1e-12);
  EXPECT_NEAR(e.rpe_rotation_rmse_deg, 0, 1e-12);
  EXPECT_NEAR(e.end_error_m, 0.4, 1e-12);  // 20.4 m walked for 20 m
  // A straight line leaves the rotation about it free: no yaw.
  EXPECT_TRUE(e.alignment_degenerate);
  EXPECT_TRUE(std::isnan(e.yaw_rmse_deg));

  // Over 15 m: i = 0..10, error 0.3 m.
  const TrajectoryError e15 = TrajScore(est, truth, {.rpe_delta_m = 15});
  EXPECT_EQ(e15.rpe_pairs, 11);
  EXPECT_NEAR(e15.rpe_rmse_m, 0.3, 1e-12);

  // A delta longer than the walk: no pair, NaN, null in JSON.
  const TrajectoryError e25 = TrajScore(est, truth, {.rpe_delta_m = 25});
  EXPECT_EQ(e25.rpe_pairs, 0);
  EXPECT_TRUE(std::isnan(e25.rpe_rmse_m));
  const nlohmann::json j = ToJson(e25);
  EXPECT_EQ(j["rpe"]["pairs"], 0);
  EXPECT_TRUE(j["rpe"]["rmse_m"].is_null());
  EXPECT_TRUE(j["yaw_rmse_deg"].is_null());
  EXPECT_TRUE(j["alignment"]["degenerate"].get<bool>());
  EXPECT_NEAR(j["end_error_m"].get<double>(), 0.4, 1e-12);
}

TEST(ScoreTrajectory, ToJsonCarriesEveryScore) {
  const auto walk = TrajArcWalk();
  const nlohmann::json j = ToJson(TrajScore(walk, walk));
  EXPECT_EQ(j["poses"], 121);
  for (const char* k : {"rmse", "mean", "median", "max"})
    EXPECT_TRUE(j["ate_m"][k].is_number()) << k;
  for (const char* k :
       {"delta_m", "pairs", "rmse_m", "mean_m", "max_m", "rotation_rmse_deg"})
    EXPECT_TRUE(j["rpe"][k].is_number()) << k;
  EXPECT_TRUE(j["yaw_rmse_deg"].is_number());
  EXPECT_EQ(j["alignment"]["translation_m"].size(), 3u);
  EXPECT_FALSE(j["alignment"]["degenerate"].get<bool>());
}

TEST(ScoreTrajectory, RejectsMismatchedShortNonFiniteAndNonRigidInput) {
  const auto walk = TrajArcWalk(5);
  auto error_of = [](const std::vector<Isometry3d>& est,
                     const std::vector<Isometry3d>& truth,
                     const TrajectoryErrorOptions& o = {}) {
    Result<TrajectoryError> e = ScoreTrajectory(est, truth, o);
    EXPECT_FALSE(e.has_value());
    if (e) return std::string();
    EXPECT_EQ(e.error().code, ErrorCode::kInvalidArgument);
    return e.error().message;
  };
  EXPECT_EQ(error_of({walk.begin(), walk.end() - 1}, walk),
            "estimated has 4 poses, truth 5");
  EXPECT_EQ(error_of({walk.begin(), walk.begin() + 2},
                     {walk.begin(), walk.begin() + 2}),
            "trajectory of 2 poses: at least 3 are needed");

  auto nan_est = walk;
  nan_est[1].translation().y() = std::nan("");
  EXPECT_EQ(error_of(nan_est, walk),
            "estimated[1]: pose has a non-finite value");
  auto inf_truth = walk;
  inf_truth[3].linear()(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of(walk, inf_truth), "truth[3]: pose has a non-finite value");

  auto scaled = walk;
  scaled[2].linear() *= 1.1;
  EXPECT_NE(
      error_of(walk, scaled).find("truth[2]: linear part is not a rotation"),
      std::string::npos);
  auto mirrored = walk;
  mirrored[0].linear().col(0) *= -1;  // det −1
  EXPECT_NE(error_of(mirrored, walk)
                .find("estimated[0]: linear part is not a rotation"),
            std::string::npos);

  EXPECT_EQ(error_of(walk, walk, {.rpe_delta_m = 0}),
            "trajectory_error.rpe_delta_m = 0: must be in (0, 100000]");
}

// A closure attempt from pose `from` to pose `to` of `truth`, matched with
// the true relative floor pose displaced by (dx, dy, dyaw_deg).
map::LoopClosureAttempt TrajAttempt(const std::vector<Isometry3d>& truth,
                                    int from,
                                    int to,
                                    map::LoopClosureAttempt::Outcome outcome,
                                    double dx,
                                    double dy = 0,
                                    double dyaw_deg = 0) {
  map::LoopClosureAttempt a;
  a.from_frame = from;
  a.to_frame = to;
  a.outcome = outcome;
  const map::Pose2 t =
      map::FloorPose(truth[static_cast<size_t>(from)]).Inverse() *
      map::FloorPose(truth[static_cast<size_t>(to)]);
  a.matched = {t.x + dx, t.y + dy, t.yaw + dyaw_deg * kDeg};
  a.estimated = t;
  a.window_m = 1;
  a.window_deg = 5;
  a.active = outcome == map::LoopClosureAttempt::Outcome::kAccepted;
  return a;
}

TEST(ScoreClosures, CountsRightAndWrongClosuresByOutcome) {
  using O = map::LoopClosureAttempt::Outcome;
  const std::vector<Isometry3d> truth = TrajArcWalk();
  std::vector<map::LoopClosureAttempt> attempts = {
      TrajAttempt(truth, 0, 100, O::kAccepted, 0.02),        // right
      TrajAttempt(truth, 5, 110, O::kAccepted, 0.04, 0.03),  // right, 5 cm
      TrajAttempt(truth, 7, 111, O::kAccepted, 0.5),         // next shelf
      TrajAttempt(truth, 9, 112, O::kAccepted, 0.0, 0, 3),   // 3° off
      TrajAttempt(truth, 2, 90, O::kAmbiguous, 0.01),        // right
      TrajAttempt(truth, 3, 91, O::kAmbiguous, 0.4),
      TrajAttempt(truth, 4, 92, O::kLowScore, 0.3),
  };
  attempts[3].active = false;    // dropped as an outlier
  attempts[6].estimated.x += 2;  // the truth outside the 1 m window
  Result<ClosureScore> s = ScoreClosures(attempts, truth);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->attempts, 7);
  EXPECT_EQ(s->accepted, 4);
  EXPECT_EQ(s->accepted_wrong, 2);
  EXPECT_EQ(s->active, 3);
  EXPECT_EQ(s->active_wrong, 1);
  EXPECT_EQ(s->ambiguous, 2);
  EXPECT_EQ(s->ambiguous_right, 1);
  EXPECT_EQ(s->low_score, 1);
  EXPECT_EQ(s->low_score_right, 0);
  EXPECT_EQ(s->truth_outside_window, 1);
  // Active errors 0.02, 0.05, 0.5: the median is the middle one.
  EXPECT_NEAR(s->active_error_median_m, 0.05, 1e-9);
  EXPECT_NEAR(s->active_error_p90_m, 0.05 + 0.8 * 0.45, 1e-9);
  const nlohmann::json j = ToJson(*s);
  EXPECT_EQ(j["active_wrong"], 1);
  EXPECT_EQ(j["right_within"]["m"], 0.15);
}

TEST(ScoreClosures, NoneActiveGivesNullErrorsAndBadInputIsAnError) {
  const std::vector<Isometry3d> truth = TrajArcWalk();
  Result<ClosureScore> s = ScoreClosures({}, truth);
  ASSERT_TRUE(s.has_value());
  EXPECT_TRUE(ToJson(*s)["active_error_m"]["median"].is_null());
  auto bad =
      TrajAttempt(truth, 0, 10, map::LoopClosureAttempt::Outcome::kAccepted, 0);
  bad.to_frame = 500;
  Result<ClosureScore> e = ScoreClosures({bad}, truth);
  ASSERT_FALSE(e.has_value());
  EXPECT_NE(e.error().message.find("outside the 121 true poses"),
            std::string::npos)
      << e.error().message;
  EXPECT_FALSE(ScoreClosures({}, truth, {0, 1}).has_value());
}

TEST(TrajectoryErrorOptions, DefaultsValidateAndRoundTripThroughJson) {
  const TrajectoryErrorOptions defaults;
  EXPECT_TRUE(defaults.Validate().has_value());
  auto back =
      TrajectoryErrorOptionsFromJson(ToJson(defaults), "trajectory_error");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->rpe_delta_m, defaults.rpe_delta_m);

  auto set = TrajectoryErrorOptionsFromJson({{"rpe_delta_m", 2.5}}, "t");
  ASSERT_TRUE(set.has_value());
  EXPECT_EQ(set->rpe_delta_m, 2.5);
}

TEST(TrajectoryErrorOptions, UnknownKeysAndBadValuesAreRejectedByName) {
  auto unknown =
      TrajectoryErrorOptionsFromJson({{"rpe_delta", 5.0}}, "trajectory_error");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("trajectory_error.rpe_delta"),
            std::string::npos)
      << unknown.error().message;
  EXPECT_NE(unknown.error().message.find("unknown"), std::string::npos)
      << unknown.error().message;

  auto negative =
      TrajectoryErrorOptionsFromJson({{"rpe_delta_m", -1.0}}, "cfg.json");
  ASSERT_FALSE(negative.has_value());
  EXPECT_EQ(negative.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(
      negative.error().message,
      "cfg.json: trajectory_error.rpe_delta_m = -1: must be in (0, 100000]");
}

// ---------------------------------------------------------------------------
// ReadTumTrajectory

class TumTrajectoryReader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gist_trajectory_metrics_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  // The error of reading `text`, checked to be a ParseError.
  std::string ParseErrorOf(const std::string& text) {
    const fs::path p = Write("bad.txt", text);
    auto r = ReadTumTrajectory(p);
    EXPECT_FALSE(r.has_value()) << text;
    if (r) return "";
    EXPECT_EQ(r.error().code, ErrorCode::kParse) << r.error().message;
    return r.error().message;
  }

  fs::path dir_;
};

TEST_F(TumTrajectoryReader, ReadsPosesSkippingCommentsAndBlankLines) {
  // Line 5: 90° about +y, q = (0, sin 45°, 0, cos 45°), written to 6
  // digits (norm off 1 by < 1e-6, normalised on reading); CRLF and tabs.
  const fs::path p = Write("est.txt",
                           "# ground truth trajectory\n"
                           "# timestamp tx ty tz qx qy qz qw\n"
                           "\n"
                           "1.000 0 1.4 0 0 0 0 1\n"
                           "1.5\t2.5 1.4 -3\t0 0.707107 0 0.707107\r\n"
                           "   \n"
                           "  # indented comment\n"
                           "2.25 1e1 -1.5e-1 0 0 0 0 -1\n");
  auto r = ReadTumTrajectory(p);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].timestamp_s, 1.0);
  EXPECT_EQ((*r)[0].world_T_camera.translation(), Vector3d(0, 1.4, 0));
  EXPECT_TRUE((*r)[0].world_T_camera.linear().isApprox(
      Eigen::Matrix3d::Identity(), 1e-15));
  EXPECT_EQ((*r)[1].timestamp_s, 1.5);
  EXPECT_EQ((*r)[1].world_T_camera.translation(), Vector3d(2.5, 1.4, -3));
  const Eigen::Matrix3d ry90 =
      AngleAxisd(std::numbers::pi / 2, Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE((*r)[1].world_T_camera.linear().isApprox(ry90, 1e-6));
  // Normalised exactly: a rotation to rounding.
  const Eigen::Matrix3d r1 = (*r)[1].world_T_camera.linear();
  EXPECT_NEAR(
      (r1.transpose() * r1 - Eigen::Matrix3d::Identity()).norm(), 0, 1e-15);
  EXPECT_EQ((*r)[2].world_T_camera.translation(), Vector3d(10, -0.15, 0));
  EXPECT_TRUE((*r)[2].world_T_camera.linear().isApprox(
      Eigen::Matrix3d::Identity(), 1e-15));
}

TEST_F(TumTrajectoryReader, MalformedLinesAreErrorsNamingFileAndLine) {
  const std::string ok = "# t tx ty tz qx qy qz qw\n1 0 0 0 0 0 0 1\n";
  const std::string file = (dir_ / "bad.txt").string();
  EXPECT_EQ(ParseErrorOf(ok + "2 0 0 0 0 0 1\n"),
            file + ":3: 7 fields, expected 8 (timestamp tx ty tz qx qy qz qw)");
  EXPECT_EQ(ParseErrorOf(ok + "\n2 0 0 0 0 0 0 1 9\n"),
            file + ":4: 9 fields, expected 8 (timestamp tx ty tz qx qy qz qw)");
  EXPECT_EQ(ParseErrorOf(ok + "2 0 abc 0 0 0 0 1\n"),
            file + ":3: ty is not a number: \"abc\"");
  EXPECT_EQ(ParseErrorOf(ok + "2 0 0 0 0 0 0 1.0x\n"),
            file + ":3: qw is not a number: \"1.0x\"");
  EXPECT_EQ(ParseErrorOf(ok + "2,0,0,0,0,0,0,1\n"),
            file + ":3: timestamp is not a number: \"2,0,0,0,0,0,0,1\"");
  EXPECT_EQ(ParseErrorOf(ok + "2 0 0 +0 0 0 0 1\n"),  // no '+' either
            file + ":3: tz is not a number: \"+0\"");
  EXPECT_EQ(ParseErrorOf(ok + "2 nan 0 0 0 0 0 1\n"),
            file + ":3: tx = nan: not finite");
  EXPECT_EQ(ParseErrorOf(ok + "2 0 0 0 0 0 0 0.5\n"),
            file +
                ":3: quaternion (qx qy qz qw) has norm 0.5, expected 1 (within "
                "1e-3)");
  // 1.002 is off by more than 1e-3; 1.0009 is accepted.
  EXPECT_NE(ParseErrorOf(ok + "2 0 0 0 0 0 0 1.002\n").find(":3: quaternion"),
            std::string::npos);
  EXPECT_TRUE(
      ReadTumTrajectory(Write("near.txt", ok + "2 0 0 0 0 0 0 1.0009\n"))
          .has_value());
  EXPECT_EQ(ParseErrorOf(ok + "1 0 0 0 0 0 0 1\n"),
            file + ":3: timestamp 1 is not after the previous 1");
  EXPECT_EQ(ParseErrorOf("# only a comment\n\n"), file + ": no poses");

  auto missing = ReadTumTrajectory(dir_ / "missing.txt");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(missing.error().message,
            (dir_ / "missing.txt").string() + ": no such file");
}

}  // namespace
}  // namespace gist::metrics
