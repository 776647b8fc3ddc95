#include "gist/map/pose_refinement.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "gist/capture/capture.h"

namespace gist::map {
namespace {
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

// A hand-made shop floor in the map frame (x, y on the floor, heights above
// it): walls around [0, 12] × [0, 8], 2.6 m high, a central shelf block and
// a few smaller fixtures along the walls. The walk circles the block twice.
// World = (map x, floor + height, −map y), world +y up.
constexpr double kFloorY = -1.30;
constexpr double kRoomX = 12.0, kRoomY = 8.0, kCeilingH = 2.6;
struct Box {
  Eigen::Vector3d lo, hi;  // map x, y, height
};
const std::array<Box, 6> kBoxes = {{
    {{3.0, 3.0, 0.0}, {9.0, 5.0, 1.9}},    // central shelf block
    {{5.0, 0.0, 0.0}, {5.6, 0.6, 1.2}},    // a cooler on the lower wall
    {{11.4, 3.2, 0.0}, {12.0, 4.4, 1.6}},  // a rack on the right wall
    {{2.0, 7.5, 0.0}, {3.6, 8.0, 1.0}},    // a low counter on the upper wall
    {{0.0, 2.5, 0.0}, {0.5, 3.0, 2.0}},    // a pillar on the left wall
    {{7.2, 7.3, 0.0}, {8.0, 8.0, 1.4}},    // a display
}};
constexpr double kEyeHeightM = 1.35;

Eigen::Vector3d WorldOf(double x, double y, double height) {
  return {x, kFloorY + height, -y};
}

// Camera-to-world (camera +x right, +y down, +z forward) at map (x, y),
// heading yaw, pitched 10° down.
Eigen::Isometry3d CameraPose(double x, double y, double yaw) {
  const double pitch = 10.0 * kPi / 180.0;
  const Eigen::Vector3d forward(std::cos(pitch) * std::cos(yaw),
                                -std::sin(pitch),
                                -std::cos(pitch) * std::sin(yaw));
  const Eigen::Vector3d right =
      forward.cross(Eigen::Vector3d::UnitY()).normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = right;
  t.linear().col(1) = forward.cross(right);
  t.linear().col(2) = forward;
  t.translation() = WorldOf(x, y, kEyeHeightM);
  return t;
}

// Distance along a unit map-frame ray to the first surface.
double CastRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d room_hi(kRoomX, kRoomY, kCeilingH);
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) best = std::min(best, (room_hi[a] - o[a]) / d[a]);
    if (d[a] < 0) best = std::min(best, (0.0 - o[a]) / d[a]);
  }
  for (const Box& b : kBoxes) {
    double t_in = 0, t_out = std::numeric_limits<double>::infinity();
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (d[a] == 0) {
        miss = o[a] < b.lo[a] || o[a] > b.hi[a];
        continue;
      }
      double t0 = (b.lo[a] - o[a]) / d[a], t1 = (b.hi[a] - o[a]) / d[a];
      if (t0 > t1) std::swap(t0, t1);
      t_in = std::max(t_in, t0);
      t_out = std::min(t_out, t1);
    }
    if (!miss && t_in <= t_out && t_in > 0) best = std::min(best, t_in);
  }
  return best;
}

capture::Intrinsics RgbK() {
  capture::Intrinsics k;
  k.width = 960;
  k.height = 720;
  k.fx = k.fy = 0.5 * 960 / std::tan(30.0 * kPi / 180.0);  // 60° wide
  k.cx = 480;
  k.cy = 360;
  return k;
}

cv::Mat RenderDepth(const Eigen::Isometry3d& world_T_camera) {
  const capture::Intrinsics k =
      RgbK().Scaled(capture::kDepthWidth, capture::kDepthHeight);
  cv::Mat depth(k.height, k.width, CV_16UC1);
  const Eigen::Vector3d& t = world_T_camera.translation();
  const Eigen::Vector3d o(t.x(), -t.z(), t.y() - kFloorY);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray(
          (u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d w = world_T_camera.linear() * ray;
      const Eigen::Vector3d d(w.x(), -w.z(), w.y());
      const double range = CastRay(o, d.normalized());
      const double z = range / d.norm();
      depth.at<uint16_t>(v, u) =
          range > 5.0 ? 0 : static_cast<uint16_t>(std::lround(1000 * z));
    }
  }
  return depth;
}

// The walk: twice around the central block at 0.5 m/s, 4 frames/s, the
// phone sweeping ±25° about the walking direction.
std::vector<Eigen::Isometry3d> TrueWalk() {
  const std::vector<Eigen::Vector2d> corners = {
      {1.5, 1.6}, {10.5, 1.6}, {10.5, 6.4}, {1.5, 6.4}};
  std::vector<Eigen::Isometry3d> poses;
  const double step = 0.5 / 4;
  double s_total = 0;
  for (int lap = 0; lap < 2; ++lap) {
    for (size_t c = 0; c < corners.size(); ++c) {
      const Eigen::Vector2d a = corners[c];
      const Eigen::Vector2d b = corners[(c + 1) % corners.size()];
      const double len = (b - a).norm();
      const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
      for (double s = 0; s < len; s += step, s_total += step) {
        const Eigen::Vector2d p = a + (b - a) * (s / len);
        const double sweep = 25.0 * kPi / 180 * std::sin(s_total / 1.5);
        poses.push_back(CameraPose(p.x(), p.y(), heading + sweep));
      }
    }
  }
  return poses;
}

// Visual-inertial drift as the simulator models it: a yaw drift about the
// start growing with time and a translation drift growing with distance; a
// relocalisation jump removes `jump_fraction` of it at `jump_at` (a frame
// index; -1 none).
std::vector<Eigen::Isometry3d> Drifted(const std::vector<Eigen::Isometry3d>& t,
                                       double yaw_deg_total,
                                       double translation_fraction,
                                       int jump_at = -1,
                                       double jump_fraction = 0) {
  std::vector<Eigen::Isometry3d> out = t;
  const Eigen::Vector3d p0 = t.front().translation();
  double walked = 0;
  const Eigen::Vector3d dir = Eigen::Vector3d(0.6, 0, 0.8).normalized();
  for (size_t i = 0; i < t.size(); ++i) {
    if (i > 0) walked += (t[i].translation() - t[i - 1].translation()).norm();
    double k = 1;
    if (jump_at >= 0 && static_cast<int>(i) >= jump_at) k = 1 - jump_fraction;
    const double u = static_cast<double>(i) / (t.size() - 1);
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(k * yaw_deg_total * u * kPi / 180,
                          Eigen::Vector3d::UnitY())
            .matrix();
    out[i].linear() = r * t[i].linear();
    out[i].translation() = r * (t[i].translation() - p0) + p0 +
                           k * translation_fraction * walked * dir;
  }
  return out;
}

fs::path TempDir(const std::string& name) {
  return fs::temp_directory_path() / ("gist_pose_refinement_test_" + name +
                                      "_" + std::to_string(::getpid()));
}

// The capture rendered from the true walk (its odometry is the truth).
const capture::Capture& TrueCapture() {
  static const struct Folder {
    fs::path path = [] {
      const fs::path dir = TempDir("shop");
      fs::remove_all(dir);
      auto writer = capture::CaptureWriter::Create(dir, RgbK(), {});
      GIST_CHECK(writer.has_value(), "writer");
      std::vector<capture::Frame> frames;
      const std::vector<Eigen::Isometry3d> walk = TrueWalk();
      for (size_t i = 0; i < walk.size(); ++i) {
        capture::Frame f;
        f.index = static_cast<int>(i);
        f.id = capture::FrameId(f.index);
        f.timestamp_s = 0.25 * f.index;
        f.world_T_camera = walk[i];
        GIST_CHECK(writer
                       ->WriteFrame(
                           f.index, cv::Mat(), RenderDepth(walk[i]), cv::Mat())
                       .has_value(),
                   "write frame");
        frames.push_back(f);
      }
      GIST_CHECK(writer->Finish(frames, {}).has_value(), "finish");
      return dir;
    }();
    ~Folder() { fs::remove_all(path); }
  } folder;
  static const capture::Capture capture = [] {
    auto c = capture::Capture::Open(folder.path);
    GIST_CHECK(c.has_value(), c.has_value() ? "" : c.error().message);
    return *std::move(c);
  }();
  return capture;
}

// Root-mean-square position error on the floor against the truth (the map
// frame is anchored at the first pose, so no alignment).
double PositionRmse(const std::vector<Eigen::Isometry3d>& poses) {
  const std::vector<Eigen::Isometry3d> truth = TrueWalk();
  double sum = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d d = poses[i].translation() - truth[i].translation();
    sum += d.x() * d.x() + d.z() * d.z();
  }
  return std::sqrt(sum / static_cast<double>(poses.size()));
}

capture::Capture DriftedCapture(const std::vector<Eigen::Isometry3d>& poses) {
  auto c = TrueCapture().WithPoses(poses);
  GIST_CHECK(c.has_value(), "poses");
  return *std::move(c);
}

TEST(PoseRefinement, RemovesTheDriftOfATwoLapWalk) {
  const std::vector<Eigen::Isometry3d> odometry =
      Drifted(TrueWalk(), 4.0, 0.02);
  const capture::Capture capture = DriftedCapture(odometry);
  auto r = RefinePoses(capture, PoseRefinementOptions{}, OccupancyOptions{});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const double raw = PositionRmse(r->raw);
  const double refined = PositionRmse(r->refined);
  EXPECT_GT(raw, 0.4);
  EXPECT_LT(refined, 0.35 * raw) << "raw " << raw << " m, refined " << refined;
  EXPECT_GT(r->loops_accepted, 0);
  EXPECT_GT(r->local_matches, r->nodes / 2);
  EXPECT_GT(r->optimizations, 0);
  // The attempt log agrees with the counts, and ties later to earlier.
  int accepted = 0, ambiguous = 0;
  for (const LoopClosureAttempt& a : r->closure_attempts) {
    EXPECT_LT(a.from_frame, a.to_frame);
    accepted += a.outcome == LoopClosureAttempt::Outcome::kAccepted;
    ambiguous += a.outcome == LoopClosureAttempt::Outcome::kAmbiguous;
    if (a.outcome != LoopClosureAttempt::Outcome::kAccepted) {
      EXPECT_FALSE(a.active);
    }
  }
  EXPECT_EQ(std::ssize(r->closure_attempts), r->loop_attempts);
  EXPECT_EQ(accepted, r->loops_accepted);
  EXPECT_EQ(ambiguous, r->loops_rejected_ambiguous);
  // Height, roll and pitch are the odometry's.
  for (size_t i = 0; i < r->raw.size(); ++i) {
    EXPECT_NEAR(
        r->refined[i].translation().y(), r->raw[i].translation().y(), 1e-9);
    const Eigen::Vector3d up_raw = r->raw[i].linear().transpose().col(1);
    const Eigen::Vector3d up_ref = r->refined[i].linear().transpose().col(1);
    EXPECT_TRUE(up_raw.isApprox(up_ref, 1e-9));
  }
}

TEST(PoseRefinement, WithoutLocalMatchingOnlyClosuresCorrect) {
  PoseRefinementOptions o;
  o.local_matching = false;
  auto r = RefinePoses(
      DriftedCapture(Drifted(TrueWalk(), 4.0, 0.02)), o, OccupancyOptions{});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->local_matches, 0);
  EXPECT_GT(r->loops_accepted, 0);
  EXPECT_LT(PositionRmse(r->refined), 0.35 * PositionRmse(r->raw));
}

TEST(PoseRefinement, HandlesARelocalisationJump) {
  // ARKit recognises the start halfway round the second lap and removes
  // 80 % of its drift at once.
  const std::vector<Eigen::Isometry3d> truth = TrueWalk();
  const int jump = static_cast<int>(truth.size() * 3 / 4);
  const capture::Capture capture =
      DriftedCapture(Drifted(truth, 4.0, 0.02, jump, 0.8));
  auto r = RefinePoses(capture, PoseRefinementOptions{}, OccupancyOptions{});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const double raw = PositionRmse(r->raw);
  const double refined = PositionRmse(r->refined);
  EXPECT_LT(refined, 0.5 * raw) << "raw " << raw << " m, refined " << refined;
  EXPECT_LT(refined, 0.15);
  // The jump is seen as one: a step no walk makes in a quarter second.
  const std::vector<Eigen::Isometry3d> odometry =
      Drifted(truth, 4.0, 0.02, jump, 0.8);
  const double step = (odometry[static_cast<size_t>(jump)].translation() -
                       odometry[static_cast<size_t>(jump) - 1].translation())
                          .norm();
  EXPECT_EQ(r->jumps, 1) << "the jump's step: " << step << " m";
  EXPECT_NEAR(r->jump_max_m, step, 1e-6);
}

// Root-mean-square heading error (degrees) against the truth.
double HeadingRmseDeg(const std::vector<Eigen::Isometry3d>& poses) {
  const std::vector<Eigen::Isometry3d> truth = TrueWalk();
  double sum = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const double e =
        WrapAngle(FloorPose(poses[i]).yaw - FloorPose(truth[i]).yaw);
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(poses.size())) * 180 / kPi;
}

TEST(PoseRefinement, TheStructureAxisHoldsTheHeading) {
  // A yaw drift alone and no closures (none is tried): without the axis
  // only the local matches hold the heading; with it, the room's walls do.
  PoseRefinementOptions o;
  o.loop_min_separation_m = 1000;
  o.structure_axis = true;
  const capture::Capture capture =
      DriftedCapture(Drifted(TrueWalk(), 6.0, 0.0));
  auto on = RefinePoses(capture, o, OccupancyOptions{});
  ASSERT_TRUE(on.has_value()) << on.error().message;
  o.structure_axis = false;
  auto off = RefinePoses(capture, o, OccupancyOptions{});
  ASSERT_TRUE(off.has_value()) << off.error().message;
  EXPECT_EQ(on->loops_accepted, 0);
  EXPECT_GT(on->axis_constraints, on->nodes / 2);
  EXPECT_EQ(off->axis_constraints, 0);
  const double raw = HeadingRmseDeg(on->raw);
  const double with = HeadingRmseDeg(on->refined);
  const double without = HeadingRmseDeg(off->refined);
  EXPECT_GT(raw, 2.0);
  EXPECT_LT(with, 0.3) << "raw " << raw << "°, without the axis " << without;
  EXPECT_LT(with, 0.3 * without);
  EXPECT_LT(PositionRmse(on->refined), PositionRmse(off->refined));
  // The room's axis is the map's: its walls run along x and y.
  EXPECT_NEAR(on->axis_deg, 0.0, 0.3);
  EXPECT_LT(on->axis_error_mean_deg, 0.5);
}

TEST(PoseRefinement, EstimatesTheOdometrysYawRateBias) {
  // A steady yaw drift of 6° over the two laps: the closures of the second
  // lap observe it.
  const std::vector<Eigen::Isometry3d> truth = TrueWalk();
  const capture::Capture capture = DriftedCapture(Drifted(truth, 6.0, 0.0));
  PoseRefinementOptions o;
  o.estimate_yaw_rate_bias = true;
  auto on = RefinePoses(capture, o, OccupancyOptions{});
  ASSERT_TRUE(on.has_value()) << on.error().message;
  const double minutes = 0.25 * static_cast<double>(truth.size() - 1) / 60;
  EXPECT_GT(on->loops_accepted, 0);
  EXPECT_NEAR(
      on->yaw_rate_bias_deg_per_min, 6.0 / minutes, 0.3 * 6.0 / minutes);
  EXPECT_LT(HeadingRmseDeg(on->refined), 0.5 * HeadingRmseDeg(on->raw));
  EXPECT_EQ(ToJson(*on)["yaw_rate_bias_deg_per_min"],
            on->yaw_rate_bias_deg_per_min);
  auto off = RefinePoses(capture, PoseRefinementOptions{}, OccupancyOptions{});
  ASSERT_TRUE(off.has_value()) << off.error().message;
  EXPECT_EQ(off->yaw_rate_bias_deg_per_min, 0.0);
}

TEST(PoseRefinement, NoDriftStaysPut) {
  auto r =
      RefinePoses(TrueCapture(), PoseRefinementOptions{}, OccupancyOptions{});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  // Local matches of partial views are slightly biased (a few cm here, in
  // a room of bare walls); loop closures hold the rest.
  EXPECT_LT(PositionRmse(r->refined), 0.08);
  EXPECT_LT(r->max_correction_m, 0.15);
}

TEST(PoseRefinement, LocalMatchesUseOnlyWhatTheSubmapHasSeen) {
  // Without drift and without closures only the local matches move the
  // walk: every point beyond the submap's frontier pulls its match back
  // along the walk, and the overlap rule removes that bias.
  PoseRefinementOptions o;
  o.loop_every_nodes = 1000;
  o.local_min_overlap = 0;
  auto all = RefinePoses(TrueCapture(), o, OccupancyOptions{});
  o.local_min_overlap = 0.3;
  auto overlap = RefinePoses(TrueCapture(), o, OccupancyOptions{});
  ASSERT_TRUE(all.has_value() && overlap.has_value());
  EXPECT_GT(overlap->local_matches, overlap->nodes / 2);
  EXPECT_LT(PositionRmse(overlap->refined), 0.5 * PositionRmse(all->refined))
      << "all points " << PositionRmse(all->refined) << " m, overlap "
      << PositionRmse(overlap->refined) << " m";
}

TEST(PoseRefinement, DisabledReturnsTheOdometry) {
  const capture::Capture capture = DriftedCapture(Drifted(TrueWalk(), 4, 0.02));
  PoseRefinementOptions o;
  o.enabled = false;
  auto r = RefinePoses(capture, o, OccupancyOptions{});
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->refined.size(), static_cast<size_t>(capture.size()));
  for (int i = 0; i < capture.size(); ++i) {
    EXPECT_TRUE(r->refined[static_cast<size_t>(i)].matrix() ==
                capture.frame(i).world_T_camera.matrix());
  }
  EXPECT_EQ(r->nodes, 0);
}

TEST(PoseRefinement, IsTheSameOnAnyThreadCount) {
  const capture::Capture capture = DriftedCapture(Drifted(TrueWalk(), 3, 0.01));
  PoseRefinementOptions one, two;
  one.threads = 1;
  two.threads = 2;
  auto a = RefinePoses(capture, one, OccupancyOptions{});
  auto b = RefinePoses(capture, two, OccupancyOptions{});
  ASSERT_TRUE(a.has_value() && b.has_value());
  for (size_t i = 0; i < a->refined.size(); ++i)
    ASSERT_TRUE(a->refined[i].matrix() == b->refined[i].matrix()) << i;
  nlohmann::json ja = ToJson(*a), jb = ToJson(*b);
  ja["options"].erase("threads");
  jb["options"].erase("threads");
  EXPECT_EQ(ja.dump(), jb.dump());
}

TEST(PoseRefinement, ReportsProgressAndErrors) {
  struct Recorder : Progress {
    std::vector<std::string> labels;
    void Begin(std::string_view label, int64_t) override {
      labels.emplace_back(label);
    }
    void Advance(int64_t) override {}
    void End() override {}
  } recorder;
  auto r = RefinePoses(TrueCapture(), {}, {}, recorder);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(
      recorder.labels,
      (std::vector<std::string>{
          "occupancy floor", "pose refinement scans", "pose refinement"}));
  PoseRefinementOptions bad;
  bad.node_travel_m = 0;
  auto e = RefinePoses(TrueCapture(), bad, {});
  ASSERT_FALSE(e.has_value());
  EXPECT_EQ(e.error().message,
            "pose_refinement.node_travel_m = 0: must be in (0, 10]");
}

TEST(PoseRefinement, WritesTheTumFormat) {
  const capture::Capture& c = TrueCapture();
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& f : c.frames()) poses.push_back(f.world_T_camera);
  const std::string text = TumTrajectory(c.frames(), poses);
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("# timestamp tx ty tz qx qy qz qw", 0), 0u);
  int rows = 0;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    double v[8];
    for (double& x : v) ASSERT_TRUE(row >> x) << line;
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    EXPECT_NEAR(q.norm(), 1.0, 1e-6);
    EXPECT_GE(q.w(), 0);
    EXPECT_TRUE(q.toRotationMatrix().isApprox(
        poses[static_cast<size_t>(rows)].linear(), 1e-6));
    EXPECT_NEAR(v[0], c.frame(rows).timestamp_s, 1e-6);
    ++rows;
  }
  EXPECT_EQ(rows, c.size());
}

TEST(PoseRefinementOptions, JsonRoundTripAndStrictness) {
  PoseRefinementOptions o;
  o.enabled = false;
  o.loop_min_margin = 0.1;
  o.node_max_frames = 12;
  auto back = PoseRefinementOptionsFromJson(ToJson(o), "pose_refinement");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back).dump(), ToJson(o).dump());
  EXPECT_FALSE(back->enabled);
  EXPECT_EQ(back->node_max_frames, 12);

  auto unknown = PoseRefinementOptionsFromJson({{"loop_min_scroe", 0.5}},
                                               "pose_refinement");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("loop_min_scroe"), std::string::npos);
  auto range =
      PoseRefinementOptionsFromJson({{"threads", 0}}, "pose_refinement");
  ASSERT_FALSE(range.has_value());
  EXPECT_EQ(range.error().message,
            "pose_refinement.threads = 0: must be in [1, 64]");
  auto fraction = PoseRefinementOptionsFromJson({{"loop_min_score", 1.5}},
                                                "pose_refinement");
  ASSERT_FALSE(fraction.has_value());
  EXPECT_EQ(fraction.error().message,
            "pose_refinement.loop_min_score = 1.5: must be in [0, 1]");
}

TEST(CaptureWithPoses, ReplacesPosesAndChecksThem) {
  const capture::Capture& c = TrueCapture();
  std::vector<Eigen::Isometry3d> poses(static_cast<size_t>(c.size()),
                                       Eigen::Isometry3d::Identity());
  auto moved = c.WithPoses(poses);
  ASSERT_TRUE(moved.has_value());
  EXPECT_TRUE(moved->frame(3).world_T_camera.matrix().isIdentity());
  EXPECT_EQ(moved->dir(), c.dir());
  poses.pop_back();
  EXPECT_FALSE(c.WithPoses(poses).has_value());
  poses.push_back(Eigen::Isometry3d::Identity());
  poses[2].translation().x() = std::nan("");
  auto bad = c.WithPoses(poses);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("000002"), std::string::npos);
}

}  // namespace
}  // namespace gist::map
