#include "gist/generators/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "common/cached_store.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

const GeneratedStore& Small() {
  return test_support::CachedStore("ci-small", 1);
}

const GeneratedStore& Paper() {
  return test_support::CachedStore("paper-grocery", 1);
}

// A shorter walk keeps the ci-small tests quick; pauses still fill it.
TrajectoryOptions SmallOptions() {
  TrajectoryOptions o;
  o.target_duration_s = 240;
  return o;
}

const Trajectory& SmallWalk() {
  static const Trajectory walk = [] {
    auto w = PlanScanWalk(Small().scene, SmallOptions(), 7);
    GIST_CHECK(w.has_value(), w.has_value() ? "" : w.error().message);
    return *std::move(w);
  }();
  return walk;
}

Vector2d Plan(const TimedPose& p) {
  const Vector3d t = p.world_T_camera.translation();
  return {t.x(), -t.z()};
}

double Height(const TimedPose& p) { return p.world_T_camera.translation().y(); }

// Horizontal optical axis in the plan frame (unit).
Vector2d PlanForward(const TimedPose& p) {
  const Vector3d z = p.world_T_camera.linear().col(2);
  return Vector2d(z.x(), -z.z()).normalized();
}

double DistanceToBox(const Vector2d& p, const scenes::Fixture& f) {
  const bool inside = (p.array() >= f.min_m.array()).all() &&
                      (p.array() <= f.max_m.array()).all();
  if (inside) return 0;
  return (f.min_m - p).cwiseMax(p - f.max_m).cwiseMax(Vector2d::Zero()).norm();
}

// Seen: some pose within `coverage_m` of a point of the face, on the side its
// normal points to, with that point within ±45° of the optical axis
// (horizontally).
bool Seen(const scenes::ShelfFace& face,
          const std::vector<TimedPose>& poses,
          double coverage_m) {
  const double len = (face.b - face.a).norm();
  const int n = std::max(2, static_cast<int>(std::ceil(len / 0.1)) + 1);
  for (const TimedPose& pose : poses) {
    const Vector2d p = Plan(pose);
    const Vector2d f = PlanForward(pose);
    for (int k = 0; k < n; ++k) {
      const Vector2d q = face.a + (face.b - face.a) * (double(k) / (n - 1));
      const Vector2d v = q - p;
      const double d = v.norm();
      if (d > coverage_m || d < 1e-9 || face.normal.dot(-v) <= 0) continue;
      if (f.dot(v) / d >= std::cos(kPi / 4)) return true;
    }
  }
  return false;
}

TEST(Trajectory, DefaultOptionsValidate) {
  EXPECT_TRUE(TrajectoryOptions{}.Validate().has_value());
}

TEST(Trajectory, OptionsJsonRoundTrip) {
  TrajectoryOptions o;
  o.frame_every = 3;
  o.target_duration_s = 123.5;
  o.drift_yaw_deg_per_min = 1.25;
  auto back = TrajectoryOptionsFromJson(ToJson(o), "trajectory");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  EXPECT_EQ(back->frame_every, 3);
  EXPECT_EQ(back->target_duration_s, 123.5);
  // Defaults → JSON → parse → equal.
  auto defaults = TrajectoryOptionsFromJson(ToJson(TrajectoryOptions{}), "");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(TrajectoryOptions{}));
  // An empty object keeps every default.
  auto empty = TrajectoryOptionsFromJson(nlohmann::json::object(), "t");
  ASSERT_TRUE(empty.has_value());
  EXPECT_EQ(ToJson(*empty), ToJson(TrajectoryOptions{}));
}

TEST(Trajectory, UnknownKeyIsRejectedByName) {
  nlohmann::json j = ToJson(TrajectoryOptions{});
  j["eye_heigth_m"] = 1.2;
  auto r = TrajectoryOptionsFromJson(j, "trajectory");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("trajectory.eye_heigth_m"),
            std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("unknown key"), std::string::npos);
}

TEST(Trajectory, OutOfRangeFieldIsNamed) {
  TrajectoryOptions o;
  o.frame_every = 0;
  auto s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message,
            "trajectory.frame_every = 0: must be in [1, 600]");

  o = TrajectoryOptions{};
  o.coverage_distance_m = 0.1;
  s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("trajectory.coverage_distance_m = 0.1"),
            std::string::npos)
      << s.error().message;

  o = TrajectoryOptions{};
  o.max_speed_m_s = 0.2;  // below min_speed_m_s
  s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("trajectory.max_speed_m_s"),
            std::string::npos);

  nlohmann::json j = ToJson(TrajectoryOptions{});
  j["pose_rate_hz"] = 1000;
  auto r = TrajectoryOptionsFromJson(j, "capture.trajectory");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().message,
            "capture.trajectory.pose_rate_hz = 1000: must be in [1, 240]");
  j = ToJson(TrajectoryOptions{});
  j["frame_every"] = 1.5;
  r = TrajectoryOptionsFromJson(j, "trajectory");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("trajectory.frame_every"),
            std::string::npos);

  // PlanScanWalk refuses invalid options with the same message.
  o = TrajectoryOptions{};
  o.frame_every = 0;
  auto w = PlanScanWalk(Small().scene, o, 1);
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().message,
            "trajectory.frame_every = 0: must be in [1, 600]");
}

TEST(Trajectory, StartsAtTheEntranceAtEyeHeight) {
  const Trajectory& w = SmallWalk();
  const TrajectoryOptions o = SmallOptions();
  ASSERT_FALSE(w.truth.empty());
  EXPECT_EQ(w.truth.front().timestamp_s, 0.0);
  EXPECT_LT((Plan(w.truth.front()) - Small().scene.entrance.p_m).norm(), 0.3);
  // Every pose at eye height ± bob (1e-9 m for rounding).
  for (const TimedPose& p : w.truth) {
    ASSERT_LE(std::abs(Height(p) - o.eye_height_m), o.bob_amplitude_m + 1e-9);
  }
  // 60 Hz timestamps.
  for (size_t i = 1; i < w.truth.size(); ++i) {
    ASSERT_NEAR(w.truth[i].timestamp_s - w.truth[i - 1].timestamp_s,
                1.0 / o.pose_rate_hz,
                1e-9);
  }
}

TEST(Trajectory, StaysInFreeSpaceAwayFromFixtures) {
  for (const auto* store : {&Small(), &Paper()}) {
    const Trajectory walk = [&] {
      auto w = PlanScanWalk(store->scene, TrajectoryOptions{}, 3);
      GIST_CHECK(w.has_value(), "walk");
      return *std::move(w);
    }();
    const map::OccupancyGrid& grid = store->occupancy;
    double min_clearance = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < walk.truth.size(); i += 3) {
      const Vector2d p = Plan(walk.truth[i]);
      const Eigen::Vector2i c = grid.CellOf(p);
      ASSERT_TRUE(grid.Contains(c.x(), c.y())) << "pose " << i;
      ASSERT_EQ(grid.at(c.x(), c.y()), map::Cell::kFree)
          << "pose " << i << " at " << p.transpose();
      for (const auto& f : store->scene.fixtures)
        min_clearance = std::min(min_clearance, DistanceToBox(p, f));
    }
    EXPECT_GE(min_clearance, 0.25) << store->scene.preset;
  }
}

TEST(Trajectory, SpeedWithinLimits) {
  const Trajectory& w = SmallWalk();
  const TrajectoryOptions o = SmallOptions();
  int paused = 0;
  for (size_t i = 1; i < w.truth.size(); ++i) {
    const double dt = w.truth[i].timestamp_s - w.truth[i - 1].timestamp_s;
    const double v = (Plan(w.truth[i]) - Plan(w.truth[i - 1])).norm() / dt;
    ASSERT_LE(v, o.max_speed_m_s * 1.1) << "pose " << i;
    if (v == 0) ++paused;
  }
  // The short route at min speed cannot fill 240 s: there are pauses.
  EXPECT_GT(paused, 60);
  // length_m is the distance walked (horizontally), ±1%.
  double walked = 0;
  for (size_t i = 1; i < w.truth.size(); ++i)
    walked += (Plan(w.truth[i]) - Plan(w.truth[i - 1])).norm();
  EXPECT_NEAR(walked, w.length_m, 0.01 * w.length_m);
  EXPECT_NEAR(w.truth.back().timestamp_s,
              o.target_duration_s,
              0.05 * o.target_duration_s);
}

TEST(Trajectory, EveryAisleEdgeIsWalked) {
  const Trajectory& w = SmallWalk();
  const auto& g = Small().scene.aisle_graph;
  std::map<int, Vector2d> node;
  for (const auto& n : g.nodes) node[n.id] = n.p_m;
  for (const auto& e : g.edges) {
    // The walk passes within 0.3 m of the edge's midpoint.
    const Vector2d mid = 0.5 * (node[e.a] + node[e.b]);
    double best = std::numeric_limits<double>::infinity();
    for (const TimedPose& p : w.truth)
      best = std::min(best, (Plan(p) - mid).norm());
    EXPECT_LT(best, 0.3) << "edge " << e.a << "-" << e.b;
  }
}

TEST(Trajectory, EveryShelfFaceIsSeenUpClose) {
  for (const auto* store : {&Small(), &Paper()}) {
    auto w = PlanScanWalk(store->scene, TrajectoryOptions{}, 1);
    ASSERT_TRUE(w.has_value());
    int faces = 0, seen = 0;
    for (const auto& f : store->scene.fixtures) {
      for (const auto& face : f.faces) {
        ++faces;
        const bool ok =
            Seen(face, w->truth, TrajectoryOptions{}.coverage_distance_m);
        seen += ok;
        EXPECT_TRUE(ok) << store->scene.preset << " " << f.id << " " << f.name;
      }
    }
    std::printf("%s: %d/%d faces seen within 1.5 m\n",
                store->scene.preset.c_str(),
                seen,
                faces);
  }
}

TEST(Trajectory, ShortCoverageDistanceAddsDetours) {
  // At 0.8 m the aisle centrelines miss faces across wide alleys; the planner
  // stops and steps toward them.
  TrajectoryOptions o = SmallOptions();
  o.coverage_distance_m = 0.8;
  auto w = PlanScanWalk(Small().scene, o, 1);
  ASSERT_TRUE(w.has_value());
  int faces = 0, seen = 0;
  for (const auto& f : Small().scene.fixtures) {
    for (const auto& face : f.faces) {
      ++faces;
      const bool ok = Seen(face, w->truth, o.coverage_distance_m);
      seen += ok;
      EXPECT_TRUE(ok) << f.id << " " << f.name;
    }
  }
  EXPECT_EQ(seen, faces);
  // The detours lengthen the walk.
  EXPECT_GT(w->length_m, SmallWalk().length_m + 0.5);
  const map::OccupancyGrid& grid = Small().occupancy;
  for (size_t i = 0; i < w->truth.size(); i += 3) {
    const Eigen::Vector2i c = grid.CellOf(Plan(w->truth[i]));
    ASSERT_EQ(grid.at(c.x(), c.y()), map::Cell::kFree) << "pose " << i;
  }
}

TEST(Trajectory, CameraAxesFollowOpenCvConvention) {
  const Trajectory& w = SmallWalk();
  int moving = 0;
  for (size_t i = 1; i + 1 < w.truth.size(); ++i) {
    const Eigen::Matrix3d r = w.truth[i].world_T_camera.linear();
    ASSERT_NEAR(
        (r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
    ASSERT_NEAR(r.determinant(), 1.0, 1e-9);
    const Eigen::Quaterniond q(r);
    ASSERT_NEAR(q.norm(), 1.0, 1e-9);
    EXPECT_LT(r.col(1).y(), -0.5) << "camera y must point down, pose " << i;
    EXPECT_LT(r.col(2).y(), 0.0) << "optical axis pitched down, pose " << i;
    const Vector2d step = Plan(w.truth[i + 1]) - Plan(w.truth[i - 1]);
    if (step.norm() < 1e-3) continue;  // standing
    ++moving;
    const Vector2d walk_dir = step.normalized();
    const Vector2d right_of_walk(walk_dir.y(), -walk_dir.x());
    const Vector3d x = r.col(0);
    EXPECT_GT(Vector2d(x.x(), -x.z()).dot(right_of_walk), 0.0) << "pose " << i;
  }
  EXPECT_GT(moving, 1000);

  // Without sweep or pitch noise, the first pose at the entrance looks into the
  // store (plan +y = world −z) with x to plan +x.
  TrajectoryOptions o = SmallOptions();
  o.sweep_amplitude_deg = 0;
  o.pitch_down_deg = 0;
  auto straight = PlanScanWalk(Small().scene, o, 1);
  ASSERT_TRUE(straight.has_value());
  const Eigen::Matrix3d r0 = straight->truth.front().world_T_camera.linear();
  EXPECT_GT(r0.col(2).dot(Vector3d(0, 0, -1)), 0.98);
  EXPECT_GT(r0.col(0).dot(Vector3d(1, 0, 0)), 0.98);
  EXPECT_GT(r0.col(1).dot(Vector3d(0, -1, 0)), 0.98);
}

TEST(Trajectory, PaperGroceryLastsAboutFourteenAndAHalfMinutes) {
  const auto t0 = std::chrono::steady_clock::now();
  auto w = PlanScanWalk(Paper().scene, TrajectoryOptions{}, 1);
  const double plan_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  ASSERT_TRUE(w.has_value());
  const double duration = w->truth.back().timestamp_s;
  const Vector3d drift = w->odometry.back().world_T_camera.translation() -
                         w->truth.back().world_T_camera.translation();
  std::printf(
      "paper-grocery seed 1: %.1f m walked, %.1f s, %zu poses, planned in "
      "%.3f s, final drift %.2f m (%.2f%%)\n",
      w->length_m,
      duration,
      w->truth.size(),
      plan_s,
      drift.norm(),
      100 * drift.norm() / w->length_m);
  EXPECT_NEAR(duration, 870, 87);
  EXPECT_NEAR(static_cast<double>(w->truth.size()), 52200, 5220);
  EXPECT_EQ(w->odometry.size(), w->truth.size());
  // Planning time is printed, not asserted: tests make no timed claims
  // (generators_benchmark measures it).
  // Walking speed in range: the route is longer than min speed × a minute.
  EXPECT_GT(w->length_m, 100);
}

TEST(Trajectory, ZeroDriftOdometryEqualsTruth) {
  TrajectoryOptions o = SmallOptions();
  o.drift_translation_fraction = 0;
  o.drift_yaw_deg_per_min = 0;
  auto w = PlanScanWalk(Small().scene, o, 5);
  ASSERT_TRUE(w.has_value());
  ASSERT_EQ(w->odometry.size(), w->truth.size());
  for (size_t i = 0; i < w->truth.size(); ++i) {
    ASSERT_EQ(w->odometry[i].timestamp_s, w->truth[i].timestamp_s);
    ASSERT_TRUE(w->odometry[i].world_T_camera.matrix() ==
                w->truth[i].world_T_camera.matrix());
  }
}

TEST(Trajectory, DefaultDriftGrowsToAboutOnePercent) {
  for (uint64_t seed : {1, 2, 3}) {
    auto w = PlanScanWalk(Paper().scene, TrajectoryOptions{}, seed);
    ASSERT_TRUE(w.has_value());
    // Odometry starts equal to truth.
    EXPECT_LT((w->odometry.front().world_T_camera.matrix() -
               w->truth.front().world_T_camera.matrix())
                  .norm(),
              1e-12);
    const Vector3d err = w->odometry.back().world_T_camera.translation() -
                         w->truth.back().world_T_camera.translation();
    EXPECT_GT(err.norm(), 0.002 * w->length_m) << "seed " << seed;
    EXPECT_LT(err.norm(), 0.03 * w->length_m) << "seed " << seed;
    // Yaw drift about world +y: about 0.5°/min × 14.5 min ≈ 7° (±60%).
    const Eigen::Matrix3d d =
        w->odometry.back().world_T_camera.linear() *
        w->truth.back().world_T_camera.linear().transpose();
    const Eigen::AngleAxisd aa(d);
    const double yaw_deg = std::abs(aa.angle()) * 180 / kPi;
    EXPECT_GT(yaw_deg, 0.4 * 7.25) << "seed " << seed;
    EXPECT_LT(yaw_deg, 1.6 * 7.25) << "seed " << seed;
    EXPECT_GT(std::abs(aa.axis().y()), 0.999);
  }
}

// Odometry error at pose i: position (odometry − truth) and yaw about world +y
// (odometry rotation ∘ truth rotation⁻¹, which drift keeps about +y).
struct OdometryError {
  Vector3d p_m;
  double yaw_rad;
};

OdometryError ErrorAt(const Trajectory& w, size_t i) {
  const Eigen::Isometry3d& odo = w.odometry[i].world_T_camera;
  const Eigen::Isometry3d& truth = w.truth[i].world_T_camera;
  const Eigen::Matrix3d d = odo.linear() * truth.linear().transpose();
  return {odo.translation() - truth.translation(),
          std::atan2(d(0, 2), d(0, 0))};
}

// A jump: from pose i − 1 to i the odometry moves differently from the truth
// by more than this. Drift alone changes the error by at most 0.3 mm per 60 Hz
// pose on these walks (the translation random walk's per-metre steps, scaled
// to 1 % over the walk, over at most 1 cm walked per pose; measured, printed
// below); the truth itself moves at most 1 cm per pose.
constexpr double kJumpM = 2e-3;

std::vector<size_t> Jumps(const Trajectory& w) {
  std::vector<size_t> jumps;
  for (size_t i = 1; i < w.truth.size(); ++i) {
    if ((ErrorAt(w, i).p_m - ErrorAt(w, i - 1).p_m).norm() > kJumpM)
      jumps.push_back(i);
  }
  return jumps;
}

// Largest change of the odometry error between consecutive poses that are
// not jumps: how continuous the odometry is between events.
double LargestSmoothStepM(const Trajectory& w) {
  double largest = 0;
  for (size_t i = 1; i < w.truth.size(); ++i) {
    const double step = (ErrorAt(w, i).p_m - ErrorAt(w, i - 1).p_m).norm();
    if (step <= kJumpM) largest = std::max(largest, step);
  }
  return largest;
}

TEST(Trajectory, RelocalizationOptionsRoundTripAndRangesAreNamed) {
  TrajectoryOptions o;
  EXPECT_EQ(o.relocalization_rate_per_min, 0.0);  // off unless asked for
  EXPECT_EQ(o.relocalization_correction_fraction, 0.7);
  o.relocalization_rate_per_min = 2.5;
  o.relocalization_correction_fraction = 0.4;
  const nlohmann::json j = ToJson(o);
  EXPECT_EQ(j.at("relocalization_rate_per_min"), 2.5);
  EXPECT_EQ(j.at("relocalization_correction_fraction"), 0.4);
  auto back = TrajectoryOptionsFromJson(j, "trajectory");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->relocalization_rate_per_min, 2.5);
  EXPECT_EQ(back->relocalization_correction_fraction, 0.4);
  EXPECT_EQ(ToJson(*back), j);

  o = TrajectoryOptions{};
  o.relocalization_rate_per_min = -1;
  auto s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message,
            "trajectory.relocalization_rate_per_min = -1: must be in [0, 60]");
  o.relocalization_rate_per_min = 61;
  s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message,
            "trajectory.relocalization_rate_per_min = 61: must be in [0, 60]");

  nlohmann::json bad = ToJson(TrajectoryOptions{});
  bad["relocalization_correction_fraction"] = 1.5;
  auto r = TrajectoryOptionsFromJson(bad, "capture.trajectory");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().message,
            "capture.trajectory.relocalization_correction_fraction = 1.5: "
            "must be in [0, 1]");
  bad["relocalization_correction_fraction"] = -0.1;
  EXPECT_FALSE(TrajectoryOptionsFromJson(bad, "t").has_value());
  bad["relocalization_correction_fraction"] = "0.5";  // strict: a number
  r = TrajectoryOptionsFromJson(bad, "t");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("t.relocalization_correction_fraction"),
            std::string::npos)
      << r.error().message;
}

TEST(Trajectory, RateZeroKeepsThePreviousOdometry) {
  // Golden values: SmallWalk()'s odometry printed (%.17g) by the code before
  // relocalisation existed (commit 979cf1d); 1e-9 m allows only rounding.
  const Trajectory& w = SmallWalk();
  ASSERT_EQ(w.odometry.size(), 14401u);
  const Vector3d p4800 = w.odometry[4800].world_T_camera.translation();
  EXPECT_NEAR(p4800.x(), 1.2723096637632059, 1e-9);
  EXPECT_NEAR(p4800.y(), 1.3259287664271575, 1e-9);
  EXPECT_NEAR(p4800.z(), -5.0443423447641926, 1e-9);
  EXPECT_NEAR(w.odometry[4800].world_T_camera.linear()(0, 2),
              0.85483823799101266,
              1e-9);
  const Vector3d p_last = w.odometry.back().world_T_camera.translation();
  EXPECT_NEAR(p_last.x(), 3.1084129616324021, 1e-9);
  EXPECT_NEAR(p_last.y(), 1.3323281569724847, 1e-9);
  EXPECT_NEAR(p_last.z(), -2.9203716255210117, 1e-9);
  EXPECT_NEAR(w.odometry.back().world_T_camera.linear()(0, 0),
              -0.45740066209174973,
              1e-9);

  // With the rate at 0 the fraction has no effect: bit-identical odometry.
  TrajectoryOptions o = SmallOptions();
  o.relocalization_rate_per_min = 0;
  o.relocalization_correction_fraction = 0.2;
  auto off = PlanScanWalk(Small().scene, o, 7);
  ASSERT_TRUE(off.has_value());
  ASSERT_EQ(off->odometry.size(), w.odometry.size());
  for (size_t i = 0; i < w.odometry.size(); ++i) {
    ASSERT_TRUE(off->odometry[i].world_T_camera.matrix() ==
                w.odometry[i].world_T_camera.matrix())
        << "pose " << i;
  }
  // And the drift alone never jumps.
  EXPECT_TRUE(Jumps(w).empty());
}

TEST(Trajectory, RelocalizationMakesRareJumpsAndIsContinuousBetween) {
  // 3 events/min over three 240 s walks: 36 expected (Poisson, sd 6); an event
  // in the first seconds removes less than kJumpM and is not seen.
  TrajectoryOptions o = SmallOptions();
  o.relocalization_rate_per_min = 3;
  size_t total = 0;
  for (uint64_t seed : {1, 2, 3}) {
    auto w = PlanScanWalk(Small().scene, o, seed);
    ASSERT_TRUE(w.has_value());
    // The truth does not depend on the odometry model.
    auto plain = PlanScanWalk(Small().scene, SmallOptions(), seed);
    ASSERT_TRUE(plain.has_value());
    ASSERT_EQ(plain->truth.size(), w->truth.size());
    // The first pose is the truth.
    EXPECT_TRUE(w->odometry.front().world_T_camera.matrix() ==
                w->truth.front().world_T_camera.matrix());
    const std::vector<size_t> jumps = Jumps(*w);
    double smallest_jump_m = std::numeric_limits<double>::infinity();
    for (size_t i : jumps) {
      const Vector3d odo_step = w->odometry[i].world_T_camera.translation() -
                                w->odometry[i - 1].world_T_camera.translation();
      const Vector3d truth_step = w->truth[i].world_T_camera.translation() -
                                  w->truth[i - 1].world_T_camera.translation();
      smallest_jump_m =
          std::min(smallest_jump_m, (odo_step - truth_step).norm());
    }
    const double smooth_m = LargestSmoothStepM(*w);
    std::printf(
        "seed %llu: %zu jumps in %.0f s, smallest %.1f mm; between jumps the "
        "error changes by at most %.3f mm per pose (%.3f mm without "
        "relocalisation)\n",
        static_cast<unsigned long long>(seed),
        jumps.size(),
        w->truth.back().timestamp_s,
        1e3 * smallest_jump_m,
        1e3 * smooth_m,
        1e3 * LargestSmoothStepM(*plain));
    // Between events the odometry is as continuous as the drift alone.
    EXPECT_LT(smooth_m, 0.5e-3) << "seed " << seed;
    EXPECT_LT(smooth_m, 2 * LargestSmoothStepM(*plain) + 1e-5)
        << "seed " << seed;
    EXPECT_GE(jumps.size(), 2u) << "seed " << seed;
    total += jumps.size();
  }
  EXPECT_GE(total, 18u);
  EXPECT_LE(total, 54u);
}

TEST(Trajectory, RelocalizationRemovesTheFractionOfTheDrift) {
  TrajectoryOptions o = SmallOptions();
  o.relocalization_rate_per_min = 3;
  o.relocalization_correction_fraction = 0.7;
  auto w = PlanScanWalk(Small().scene, o, 2);
  ASSERT_TRUE(w.has_value());
  const std::vector<size_t> jumps = Jumps(*w);
  ASSERT_GE(jumps.size(), 3u);
  for (size_t i : jumps) {
    const OdometryError before = ErrorAt(*w, i - 1);
    const OdometryError after = ErrorAt(*w, i);
    // Closer to the truth after the jump than just before it.
    EXPECT_LT(after.p_m.norm(), before.p_m.norm()) << "pose " << i;
    EXPECT_LT(std::abs(after.yaw_rad), std::abs(before.yaw_rad))
        << "pose " << i;
    // Yaw is scaled by 1 − 0.7 exactly, up to one pose's drift (~2e-6 rad).
    EXPECT_NEAR(after.yaw_rad, 0.3 * before.yaw_rad, 1e-5) << "pose " << i;
    // The position error by about 0.3 too: yaw about the start and the
    // translation offset shrink alike. ±0.01: the chord of a yaw of a few
    // degrees is not quite linear in it (measured within 0.001).
    EXPECT_NEAR(after.p_m.norm() / before.p_m.norm(), 0.3, 0.01)
        << "pose " << i;
  }

  // A full correction puts the odometry back on the truth (up to one pose's
  // drift), and drift starts again from there.
  o.relocalization_correction_fraction = 1.0;
  auto full = PlanScanWalk(Small().scene, o, 2);
  ASSERT_TRUE(full.has_value());
  const std::vector<size_t> full_jumps = Jumps(*full);
  ASSERT_FALSE(full_jumps.empty());
  for (size_t i : full_jumps) {
    const OdometryError after = ErrorAt(*full, i);
    EXPECT_LT(after.p_m.norm(), 1e-4) << "pose " << i;
    EXPECT_LT(std::abs(after.yaw_rad), 1e-5) << "pose " << i;
  }
  // Drift accumulates again after the event: 10 s later (if no event came in
  // between) the yaw error, which only grows between events, is larger.
  for (size_t k = 0; k < full_jumps.size(); ++k) {
    const size_t i = full_jumps[k];
    const size_t later = i + 600;
    if (later >= full->truth.size()) continue;
    if (k + 1 < full_jumps.size() && full_jumps[k + 1] <= later) continue;
    EXPECT_GT(std::abs(ErrorAt(*full, later).yaw_rad),
              std::abs(ErrorAt(*full, i).yaw_rad) + 1e-4)
        << "pose " << i;
  }
}

TEST(Trajectory, DeterministicPerSeed) {
  auto a = PlanScanWalk(Small().scene, SmallOptions(), 11);
  auto b = PlanScanWalk(Small().scene, SmallOptions(), 11);
  auto c = PlanScanWalk(Small().scene, SmallOptions(), 12);
  ASSERT_TRUE(a && b && c);
  ASSERT_EQ(a->truth.size(), b->truth.size());
  EXPECT_EQ(a->length_m, b->length_m);
  for (size_t i = 0; i < a->truth.size(); ++i) {
    ASSERT_TRUE(a->truth[i].world_T_camera.matrix() ==
                b->truth[i].world_T_camera.matrix());
    ASSERT_TRUE(a->odometry[i].world_T_camera.matrix() ==
                b->odometry[i].world_T_camera.matrix());
  }
  bool differ = a->truth.size() != c->truth.size();
  for (size_t i = 0; !differ && i < a->truth.size(); ++i)
    differ = a->truth[i].world_T_camera.matrix() !=
             c->truth[i].world_T_camera.matrix();
  EXPECT_TRUE(differ);
}

TEST(Trajectory, ImuAtRestReadsOneGUp) {
  // A synthetic pose held for 1 s at 60 Hz, camera pitched and rolled.
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.7, Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.2, Vector3d::UnitX()) *
                             Eigen::AngleAxisd(-0.1, Vector3d::UnitZ()))
                                .toRotationMatrix();
  std::vector<TimedPose> poses(61);
  for (size_t i = 0; i < poses.size(); ++i) {
    poses[i].timestamp_s = static_cast<double>(i) / 60;
    poses[i].world_T_camera.linear() = r;
    poses[i].world_T_camera.translation() = Vector3d(1, 1.35, -2);
  }
  const auto imu = ImuFromTrajectory(poses);
  ASSERT_EQ(imu.size(), poses.size());
  const Vector3d up_in_camera = r.transpose() * Vector3d::UnitY();
  for (const auto& s : imu) {
    EXPECT_NEAR((s.accel_g - up_in_camera).norm(), 0, 1e-9);
    EXPECT_NEAR(s.gyro_rad_s.norm(), 0, 1e-9);
  }
  EXPECT_NEAR(imu[30].timestamp_s, 0.5, 1e-12);
}

TEST(Trajectory, ImuPureYawReadsRateAboutUp) {
  const Eigen::Matrix3d r0 = (Eigen::AngleAxisd(0.3, Vector3d::UnitX()) *
                              Eigen::AngleAxisd(0.1, Vector3d::UnitZ()))
                                 .toRotationMatrix();
  std::vector<TimedPose> poses(121);
  for (size_t i = 0; i < poses.size(); ++i) {
    const double t = static_cast<double>(i) / 60;
    poses[i].timestamp_s = t;
    poses[i].world_T_camera.linear() =
        Eigen::AngleAxisd(0.5 * t, Vector3d::UnitY()).toRotationMatrix() * r0;
    poses[i].world_T_camera.translation() = Vector3d(0, 1.35, 0);
  }
  const auto imu = ImuFromTrajectory(poses);
  for (size_t i = 0; i < imu.size(); ++i) {
    const Vector3d up_in_camera =
        poses[i].world_T_camera.linear().transpose() * Vector3d::UnitY();
    EXPECT_NEAR(imu[i].gyro_rad_s.norm(), 0.5, 1e-6) << i;
    EXPECT_NEAR(imu[i].gyro_rad_s.normalized().dot(up_in_camera), 1.0, 1e-6)
        << i;
    EXPECT_NEAR(imu[i].accel_g.norm(), 1.0, 1e-9);
  }
}

TEST(Trajectory, ImuOfTheWalkIsPlausible) {
  // Specific force stays near 1 G (walking bob adds about ±0.2 G) and the
  // gyro within a few rad/s.
  const auto imu = ImuFromTrajectory(SmallWalk().truth);
  ASSERT_EQ(imu.size(), SmallWalk().truth.size());
  double mean = 0;
  for (const auto& s : imu) {
    ASSERT_GT(s.accel_g.norm(), 0.6);
    ASSERT_LT(s.accel_g.norm(), 1.4);
    ASSERT_LT(s.gyro_rad_s.norm(), 3.0);
    mean += s.accel_g.norm();
  }
  EXPECT_NEAR(mean / imu.size(), 1.0, 0.05);
}

}  // namespace
}  // namespace gist::generators
