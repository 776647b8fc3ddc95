#include "gist/map/pose_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <opencv2/core.hpp>

#include "gist/common/json_reader.h"
#include "gist/common/option_checks.h"
#include "gist/common/parallel.h"
#include "gist/common/strings.h"

namespace gist::map {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// A thinned scan cell is kept when its points' confidence weights (high 1,
// medium 0.5) sum to at least this: one medium return alone (flying pixels,
// dark surfaces) is dropped, one high-confidence return is kept.
constexpr double kMinCellWeight = 1.0;
// A field value at or above this counts a point as lying on the field's
// points (about 1.2 σ from the nearest).
constexpr double kHitThreshold = 0.5;
// Scans and submaps smaller than these are not matched: a few cells of one
// wall fit anywhere along it.
constexpr int64_t kMinScanPoints = 40;
constexpr int64_t kMinSubmapPoints = 400;
// Candidate nodes less than this much walk apart belong to one visit of a
// place (loop closure matches each visit on its own).
constexpr double kVisitGapM = 1.0;
// Rounds of closure outlier rejection after an optimisation.
constexpr int kOutlierRounds = 3;
// Nodes that see a structure direction before the axis is set from them
// (about 3 m of walk, with a drift of hundredths of a degree).
constexpr int kAxisSettleNodes = 10;

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// One range check of the options; `open` for a (lo, hi] interval.
struct Range {
  const char* name;
  double value, lo, hi;
  bool open;
};

std::vector<Range> Ranges(const PoseRefinementOptions& o) {
  return {
      {"pixel_stride", double(o.pixel_stride), 1, 16, false},
      {"frame_stride", double(o.frame_stride), 1, 100, false},
      {"resolution_m", o.resolution_m, 0.02, 0.2, false},
      {"field_sigma_m", o.field_sigma_m, 0.01, 0.5, false},
      {"node_travel_m", o.node_travel_m, 0, 10, true},
      {"node_rotation_deg", o.node_rotation_deg, 0, 180, true},
      {"node_max_frames", double(o.node_max_frames), 1, 1000, false},
      {"submap_length_m", o.submap_length_m, 0, 100, true},
      {"local_window_m", o.local_window_m, 0, 2, false},
      {"local_window_deg", o.local_window_deg, 0, 30, false},
      {"local_min_score", o.local_min_score, 0, 1, false},
      {"local_min_overlap", o.local_min_overlap, 0, 1, false},
      {"loop_every_nodes", double(o.loop_every_nodes), 1, 1000, false},
      {"loop_min_separation_m", o.loop_min_separation_m, 0, 1000, false},
      {"loop_search_radius_m", o.loop_search_radius_m, 0, 50, true},
      {"loop_query_length_m", o.loop_query_length_m, 0, 100, true},
      {"loop_max_visits", double(o.loop_max_visits), 1, 100, false},
      {"loop_window_base_m", o.loop_window_base_m, 0, 10, false},
      {"loop_window_per_m", o.loop_window_per_m, 0, 1, false},
      {"loop_window_max_m", o.loop_window_max_m, 0, 20, false},
      {"loop_window_base_deg", o.loop_window_base_deg, 0, 45, false},
      {"loop_window_deg_per_m", o.loop_window_deg_per_m, 0, 1, false},
      {"loop_window_max_deg", o.loop_window_max_deg, 0, 45, false},
      {"loop_min_score", o.loop_min_score, 0, 1, false},
      {"loop_min_margin", o.loop_min_margin, 0, 1, false},
      {"loop_min_hit_fraction", o.loop_min_hit_fraction, 0, 1, false},
      {"loop_exclusion_m", o.loop_exclusion_m, 0, 10, false},
      {"loop_exclusion_deg", o.loop_exclusion_deg, 0, 90, false},
      {"odometry_sigma_fraction", o.odometry_sigma_fraction, 0, 1, true},
      {"odometry_sigma_min_m", o.odometry_sigma_min_m, 0, 10, true},
      {"odometry_sigma_deg_per_m", o.odometry_sigma_deg_per_m, 0, 45, true},
      {"odometry_sigma_min_deg", o.odometry_sigma_min_deg, 0, 45, true},
      {"match_sigma_m", o.match_sigma_m, 0, 10, true},
      {"match_sigma_deg", o.match_sigma_deg, 0, 45, true},
      {"loop_sigma_m", o.loop_sigma_m, 0, 10, true},
      {"loop_sigma_deg", o.loop_sigma_deg, 0, 45, true},
      {"yaw_rate_bias_prior_deg_per_min",
       o.yaw_rate_bias_prior_deg_per_min,
       0,
       60,
       true},
      {"robust_loss_scale", o.robust_loss_scale, 0, 100, true},
      {"loop_outlier_sigma", o.loop_outlier_sigma, 0, 1000, true},
      {"consistency_passes", double(o.consistency_passes), 0, 5, false},
      {"consistency_window_m", o.consistency_window_m, 0, 5, false},
      {"consistency_window_deg", o.consistency_window_deg, 0, 45, false},
      {"optimize_every_nodes", double(o.optimize_every_nodes), 1, 1e6, false},
      {"optimize_iterations", double(o.optimize_iterations), 1, 1000, false},
      {"final_iterations", double(o.final_iterations), 1, 1000, false},
      {"axis_sigma_deg", o.axis_sigma_deg, 0, 45, true},
      {"axis_gate_deg", o.axis_gate_deg, 0, 45, true},
      {"axis_neighbour_radius_m", o.axis_neighbour_radius_m, 0, 5, true},
      {"axis_max_thickness", o.axis_max_thickness, 0, 1, true},
      {"axis_peak_window_deg", o.axis_peak_window_deg, 0, 45, true},
      {"axis_min_lines", double(o.axis_min_lines), 1, 1e6, false},
      {"axis_min_support", o.axis_min_support, 0, 1, false},
      {"jump_min_m", o.jump_min_m, 0, 10, true},
      {"jump_accel_m_s2", o.jump_accel_m_s2, 0, 100, false},
      {"jump_sigma_m", o.jump_sigma_m, 0, 10, false},
      {"jump_sigma_deg", o.jump_sigma_deg, 0, 45, false},
      {"threads", double(o.threads), 1, 64, false},
  };
}

Status ValidateFields(std::string_view prefix, const PoseRefinementOptions& o) {
  for (const Range& r : Ranges(o))
    GIST_RETURN_IF_ERROR(
        CheckOptionRange(prefix, r.name, r.value, r.lo, r.hi, r.open));
  return Ok();
}

// The correction c as a world transform: a rotation about +y by c.yaw and a
// floor translation (map (x, y) = world (x, −z)).
Eigen::Isometry3d WorldCorrection(const Pose2& c) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(c.yaw, Eigen::Vector3d::UnitY()).matrix();
  t.translation() = Eigen::Vector3d(c.x, 0, -c.y);
  return t;
}

Pose2 Interpolate(const Pose2& a, const Pose2& b, double u) {
  return {a.x + u * (b.x - a.x),
          a.y + u * (b.y - a.y),
          WrapAngle(a.yaw + u * WrapAngle(b.yaw - a.yaw))};
}

struct Node {
  int first = 0, end = 0;             // frames [first, end)
  Pose2 raw;                          // odometry floor pose of frame `first`
  double walked_m = 0;                // odometry path length at `first`
  std::vector<Eigen::Vector2f> scan;  // in the node's frame
  StructureAxis axis;                 // of the scan, in the node's frame
  // The odometry step into `first` is a relocalisation jump; bridged is
  // where frame `first` would be without it (constant velocity).
  bool after_jump = false;
  Pose2 bridged;
};

// Which odometry steps (into frame i) are relocalisation jumps: a step that
// departs from both its neighbours by more than the walk's acceleration
// allows, while they agree with each other (a turn changes the step for
// good, a jump for one frame).
std::vector<bool> FindJumps(const std::vector<Pose2>& raw,
                            const std::vector<capture::Frame>& frames,
                            const PoseRefinementOptions& o) {
  std::vector<bool> jump(raw.size(), false);
  const auto step = [&](size_t i) -> Eigen::Vector2d {
    return raw[i].translation() - raw[i - 1].translation();
  };
  const auto allowed = [&](size_t a, size_t b) {
    double dt = frames[b].timestamp_s - frames[a].timestamp_s;
    if (!(dt > 0)) dt = 1.0;  // no usable clock: a second's acceleration
    return o.jump_min_m + o.jump_accel_m_s2 * dt * dt;
  };
  for (size_t i = 2; i + 1 < raw.size(); ++i) {
    jump[i] = (step(i) - step(i - 1)).norm() > allowed(i - 1, i) &&
              (step(i + 1) - step(i)).norm() > allowed(i, i + 1) &&
              (step(i + 1) - step(i - 1)).norm() <= allowed(i - 1, i + 1);
  }
  return jump;
}

// Frames into nodes by the odometry's motion; a node also starts at every
// relocalisation jump, whose step is left out of the walked distance.
std::vector<Node> MakeNodes(const std::vector<Pose2>& raw,
                            const std::vector<capture::Frame>& frames,
                            const PoseRefinementOptions& o) {
  std::vector<Node> nodes;
  const std::vector<bool> jumps = FindJumps(raw, frames, o);
  double walked = 0;
  for (int i = 0; i < static_cast<int>(raw.size()); ++i) {
    const Pose2& p = raw[static_cast<size_t>(i)];
    const bool jump = jumps[static_cast<size_t>(i)];
    if (i > 0 && !jump) {
      walked +=
          (p.translation() - raw[static_cast<size_t>(i) - 1].translation())
              .norm();
    }
    bool start = nodes.empty() || jump;
    if (!start) {
      const Node& n = nodes.back();
      start =
          (p.translation() - n.raw.translation()).norm() >= o.node_travel_m ||
          std::abs(WrapAngle(p.yaw - n.raw.yaw)) >=
              o.node_rotation_deg * kDegToRad ||
          i - n.first >= o.node_max_frames;
    }
    if (start) {
      if (!nodes.empty()) nodes.back().end = i;
      Node& n = nodes.emplace_back();
      n.first = i;
      n.end = i + 1;
      n.raw = p;
      n.walked_m = walked;
      if (jump) {
        // The position the walk's last step leads to; the heading is the
        // frame's own (the phone may turn a lot in one frame, the jump's
        // heading change is a fraction of the drift).
        const Eigen::Vector2d before =
            raw[static_cast<size_t>(i) - 1].translation();
        const Eigen::Vector2d velocity =
            i >= 2 && !jumps[static_cast<size_t>(i) - 1]
                ? Eigen::Vector2d(before -
                                  raw[static_cast<size_t>(i) - 2].translation())
                : Eigen::Vector2d::Zero();
        n.after_jump = true;
        n.bridged = {
            before.x() + velocity.x(), before.y() + velocity.y(), p.yaw};
      }
    }
  }
  if (!nodes.empty()) nodes.back().end = static_cast<int>(raw.size());
  return nodes;
}

// Weighted thinning: one point per cell at the weighted centroid of its
// points, kept when their weights reach kMinCellWeight. Cells in key order
// (deterministic).
std::vector<Eigen::Vector2f> ThinWeighted(
    const std::vector<std::pair<Eigen::Vector2f, float>>& points,
    double resolution) {
  struct Cell {
    double x = 0, y = 0, w = 0;
  };
  std::map<std::pair<int, int>, Cell> cells;
  for (const auto& [p, w] : points) {
    Cell& c = cells[{static_cast<int>(std::floor(p.x() / resolution)),
                     static_cast<int>(std::floor(p.y() / resolution))}];
    c.x += w * p.x();
    c.y += w * p.y();
    c.w += w;
  }
  std::vector<Eigen::Vector2f> out;
  out.reserve(cells.size());
  for (const auto& [key, c] : cells) {
    if (c.w >= kMinCellWeight)
      out.emplace_back(static_cast<float>(c.x / c.w),
                       static_cast<float>(c.y / c.w));
  }
  return out;
}

// The node's frames' obstacle-slice points in the node's frame.
Status SliceNode(const capture::Capture& capture,
                 const std::vector<double>& floor_y,
                 const PoseRefinementOptions& o,
                 const OccupancyOptions& slice,
                 Node* node) {
  std::vector<std::pair<Eigen::Vector2f, float>> points;
  const Pose2 inv = node->raw.Inverse();
  for (int f = node->first; f < node->end; ++f) {
    if (f % o.frame_stride != 0 && f != node->first) continue;
    GIST_ASSIGN_OR_RETURN(const cv::Mat depth, capture.LoadDepth(f));
    GIST_ASSIGN_OR_RETURN(const cv::Mat confidence, capture.LoadConfidence(f));
    if (confidence.size() != depth.size()) {
      return ParseError(
          (capture.dir() / "confidence" / (capture.frame(f).id + ".png"))
              .string() +
          ": size differs from its depth image");
    }
    const capture::Frame& frame = capture.frame(f);
    const capture::Intrinsics k =
        frame.rgb_intrinsics
            ? frame.rgb_intrinsics->Scaled(depth.cols, depth.rows)
            : capture.depth_intrinsics();
    const Eigen::Matrix3d r = frame.world_T_camera.linear();
    const Eigen::Vector3d t = frame.world_T_camera.translation();
    const double floor = floor_y[static_cast<size_t>(f)];
    const double max_range2 = slice.max_range_m * slice.max_range_m;
    const int s = o.pixel_stride;
    for (int v = s / 2; v < depth.rows; v += s) {
      const uint16_t* d = depth.ptr<uint16_t>(v);
      const uint8_t* c = confidence.ptr<uint8_t>(v);
      const double y = (v + 0.5 - k.cy) / k.fy;
      for (int u = s / 2; u < depth.cols; u += s) {
        if (d[u] == 0 || c[u] < slice.min_confidence) continue;
        const double z = 0.001 * d[u];
        const Eigen::Vector3d pc(z * (u + 0.5 - k.cx) / k.fx, z * y, z);
        if (pc.squaredNorm() > max_range2) continue;
        const Eigen::Vector3d pw = r * pc + t;
        const double h = pw.y() - floor;
        if (h < slice.slice_min_height_m || h > slice.slice_max_height_m)
          continue;
        const Eigen::Vector2d local = inv * Eigen::Vector2d(pw.x(), -pw.z());
        points.emplace_back(local.cast<float>(), c[u] >= 2 ? 1.0f : 0.5f);
      }
    }
  }
  node->scan = ThinWeighted(points, o.resolution_m);
  if (o.structure_axis) {
    StructureAxisOptions axis;
    axis.neighbour_radius_m = o.axis_neighbour_radius_m;
    axis.max_thickness = o.axis_max_thickness;
    axis.peak_window_deg = o.axis_peak_window_deg;
    axis.min_lines = o.axis_min_lines;
    axis.min_support = o.axis_min_support;
    node->axis = DominantAxis(node->scan, axis);
  }
  return Ok();
}

}  // namespace

bool LooksAcrossTheFloor(const Eigen::Isometry3d& world_T_camera) {
  const Eigen::Vector3d f = world_T_camera.linear().col(2);
  return std::hypot(f.x(), f.z()) >= 0.2;
}

Pose2 FloorPose(const Eigen::Isometry3d& world_T_camera) {
  const Eigen::Matrix3d& r = world_T_camera.linear();
  const Eigen::Vector3d f =
      LooksAcrossTheFloor(world_T_camera) ? r.col(2) : r.col(0);
  const Eigen::Vector3d& t = world_T_camera.translation();
  return {t.x(), -t.z(), std::atan2(-f.z(), f.x())};
}

Status PoseRefinementOptions::Validate() const {
  return ValidateFields("pose_refinement", *this);
}

nlohmann::json ToJson(const PoseRefinementOptions& o) {
  nlohmann::json j = {{"enabled", o.enabled},
                      {"local_matching", o.local_matching},
                      {"estimate_yaw_rate_bias", o.estimate_yaw_rate_bias},
                      {"structure_axis", o.structure_axis}};
  for (const Range& r : Ranges(o)) {
    const bool integer = std::string_view(r.name) == "pixel_stride" ||
                         std::string_view(r.name) == "frame_stride" ||
                         std::string_view(r.name) == "node_max_frames" ||
                         std::string_view(r.name) == "loop_every_nodes" ||
                         std::string_view(r.name) == "optimize_every_nodes" ||
                         std::string_view(r.name) == "consistency_passes" ||
                         std::string_view(r.name) == "loop_max_visits" ||
                         std::string_view(r.name) == "optimize_iterations" ||
                         std::string_view(r.name) == "final_iterations" ||
                         std::string_view(r.name) == "axis_min_lines" ||
                         std::string_view(r.name) == "threads";
    if (integer) {
      j[r.name] = static_cast<int>(r.value);
    } else {
      j[r.name] = r.value;
    }
  }
  return j;
}

Result<PoseRefinementOptions> PoseRefinementOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  PoseRefinementOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("enabled", o.enabled);
  r.Optional("local_matching", o.local_matching);
  r.Optional("estimate_yaw_rate_bias", o.estimate_yaw_rate_bias);
  r.Optional("structure_axis", o.structure_axis);
  // Integers are read wide and narrowed after the range check.
  int64_t pixel_stride = o.pixel_stride, frame_stride = o.frame_stride,
          node_max_frames = o.node_max_frames,
          loop_every_nodes = o.loop_every_nodes,
          optimize_every_nodes = o.optimize_every_nodes,
          optimize_iterations = o.optimize_iterations,
          final_iterations = o.final_iterations, threads = o.threads,
          consistency_passes = o.consistency_passes,
          loop_max_visits = o.loop_max_visits,
          axis_min_lines = o.axis_min_lines;
  r.Optional("pixel_stride", pixel_stride);
  r.Optional("frame_stride", frame_stride);
  r.Optional("resolution_m", o.resolution_m);
  r.Optional("field_sigma_m", o.field_sigma_m);
  r.Optional("node_travel_m", o.node_travel_m);
  r.Optional("node_rotation_deg", o.node_rotation_deg);
  r.Optional("node_max_frames", node_max_frames);
  r.Optional("submap_length_m", o.submap_length_m);
  r.Optional("local_window_m", o.local_window_m);
  r.Optional("local_window_deg", o.local_window_deg);
  r.Optional("local_min_score", o.local_min_score);
  r.Optional("local_min_overlap", o.local_min_overlap);
  r.Optional("loop_every_nodes", loop_every_nodes);
  r.Optional("loop_min_separation_m", o.loop_min_separation_m);
  r.Optional("loop_search_radius_m", o.loop_search_radius_m);
  r.Optional("loop_query_length_m", o.loop_query_length_m);
  r.Optional("loop_max_visits", loop_max_visits);
  r.Optional("loop_window_base_m", o.loop_window_base_m);
  r.Optional("loop_window_per_m", o.loop_window_per_m);
  r.Optional("loop_window_max_m", o.loop_window_max_m);
  r.Optional("loop_window_base_deg", o.loop_window_base_deg);
  r.Optional("loop_window_deg_per_m", o.loop_window_deg_per_m);
  r.Optional("loop_window_max_deg", o.loop_window_max_deg);
  r.Optional("loop_min_score", o.loop_min_score);
  r.Optional("loop_min_margin", o.loop_min_margin);
  r.Optional("loop_min_hit_fraction", o.loop_min_hit_fraction);
  r.Optional("loop_exclusion_m", o.loop_exclusion_m);
  r.Optional("loop_exclusion_deg", o.loop_exclusion_deg);
  r.Optional("odometry_sigma_fraction", o.odometry_sigma_fraction);
  r.Optional("odometry_sigma_min_m", o.odometry_sigma_min_m);
  r.Optional("odometry_sigma_deg_per_m", o.odometry_sigma_deg_per_m);
  r.Optional("odometry_sigma_min_deg", o.odometry_sigma_min_deg);
  r.Optional("match_sigma_m", o.match_sigma_m);
  r.Optional("match_sigma_deg", o.match_sigma_deg);
  r.Optional("loop_sigma_m", o.loop_sigma_m);
  r.Optional("loop_sigma_deg", o.loop_sigma_deg);
  r.Optional("yaw_rate_bias_prior_deg_per_min",
             o.yaw_rate_bias_prior_deg_per_min);
  r.Optional("robust_loss_scale", o.robust_loss_scale);
  r.Optional("loop_outlier_sigma", o.loop_outlier_sigma);
  r.Optional("consistency_passes", consistency_passes);
  r.Optional("consistency_window_m", o.consistency_window_m);
  r.Optional("consistency_window_deg", o.consistency_window_deg);
  r.Optional("optimize_every_nodes", optimize_every_nodes);
  r.Optional("optimize_iterations", optimize_iterations);
  r.Optional("final_iterations", final_iterations);
  r.Optional("axis_sigma_deg", o.axis_sigma_deg);
  r.Optional("axis_gate_deg", o.axis_gate_deg);
  r.Optional("axis_neighbour_radius_m", o.axis_neighbour_radius_m);
  r.Optional("axis_max_thickness", o.axis_max_thickness);
  r.Optional("axis_peak_window_deg", o.axis_peak_window_deg);
  r.Optional("axis_min_lines", axis_min_lines);
  r.Optional("axis_min_support", o.axis_min_support);
  r.Optional("jump_min_m", o.jump_min_m);
  r.Optional("jump_accel_m_s2", o.jump_accel_m_s2);
  r.Optional("jump_sigma_m", o.jump_sigma_m);
  r.Optional("jump_sigma_deg", o.jump_sigma_deg);
  r.Optional("threads", threads);
  GIST_RETURN_IF_ERROR(r.Finish());
  for (auto [name, wide, lo, hi, out] :
       {std::tuple{"pixel_stride", pixel_stride, 1, 16, &o.pixel_stride},
        std::tuple{"frame_stride", frame_stride, 1, 100, &o.frame_stride},
        std::tuple{
            "node_max_frames", node_max_frames, 1, 1000, &o.node_max_frames},
        std::tuple{
            "loop_every_nodes", loop_every_nodes, 1, 1000, &o.loop_every_nodes},
        std::tuple{"optimize_every_nodes",
                   optimize_every_nodes,
                   1,
                   1'000'000,
                   &o.optimize_every_nodes},
        std::tuple{"optimize_iterations",
                   optimize_iterations,
                   1,
                   1000,
                   &o.optimize_iterations},
        std::tuple{
            "final_iterations", final_iterations, 1, 1000, &o.final_iterations},
        std::tuple{"threads", threads, 1, 64, &o.threads},
        std::tuple{
            "loop_max_visits", loop_max_visits, 1, 100, &o.loop_max_visits},
        std::tuple{"consistency_passes",
                   consistency_passes,
                   0,
                   5,
                   &o.consistency_passes},
        std::tuple{"axis_min_lines",
                   axis_min_lines,
                   1,
                   1'000'000,
                   &o.axis_min_lines}}) {
    GIST_RETURN_IF_ERROR(CheckOptionRange(
        source, name, static_cast<double>(wide), lo, hi, false));
    *out = static_cast<int>(wide);
  }
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

nlohmann::json ToJson(const PoseRefinement& r) {
  return nlohmann::json{
      {"options", ToJson(r.options)},
      {"frames", r.raw.size()},
      {"nodes", r.nodes},
      {"scan_points", r.scan_points},
      {"local_matches",
       {{"used", r.local_matches},
        {"rejected", r.local_rejected},
        {"score_mean", r.local_score_mean}}},
      {"loop_closures",
       {{"attempts", r.loop_attempts},
        {"accepted", r.loops_accepted},
        {"rejected_score", r.loops_rejected_score},
        {"rejected_ambiguous", r.loops_rejected_ambiguous},
        {"from_consistency_passes", r.consistency_closures},
        {"dropped_as_outliers", r.loops_dropped_as_outliers},
        {"residual_mean_sigma", r.loop_residual_mean},
        {"residual_max_sigma", r.loop_residual_max},
        {"discounted_by_robust_loss", r.loops_discounted}}},
      {"structure_axis",
       {{"constraints", r.axis_constraints},
        {"rejected_gate", r.axis_rejected_gate},
        {"not_found", r.axis_not_found},
        {"axis_deg", r.axis_deg},
        {"error_mean_deg", r.axis_error_mean_deg}}},
      {"jumps", {{"count", r.jumps}, {"max_m", r.jump_max_m}}},
      {"odometry_residual_mean_sigma", r.odometry_residual_mean},
      {"yaw_rate_bias_deg_per_min", r.yaw_rate_bias_deg_per_min},
      {"optimizations", r.optimizations},
      {"correction",
       {{"max_m", r.max_correction_m},
        {"final_m", r.final_correction_m},
        {"final_deg", r.final_correction_deg}}},
  };
}

Result<PoseRefinement> RefinePoses(const capture::Capture& capture,
                                   const PoseRefinementOptions& options,
                                   const OccupancyOptions& slice_options,
                                   Progress& progress) {
  const auto t0 = Clock::now();
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_RETURN_IF_ERROR(slice_options.Validate());
  if (capture.size() == 0) {
    return FailedPrecondition(capture.dir().string() +
                              ": the capture has no frames");
  }
  const PoseRefinementOptions& o = options;
  PoseRefinement out;
  out.options = o;
  for (const capture::Frame& f : capture.frames())
    out.raw.push_back(f.world_T_camera);
  out.refined = out.raw;
  if (!o.enabled) {
    out.seconds = SecondsSince(t0);
    return out;
  }

  // 1. Scans.
  OccupancyOptions floor_options = slice_options;
  floor_options.threads = o.threads;
  GIST_ASSIGN_OR_RETURN(const std::vector<double> floor_y,
                        EstimateFloorHeights(capture, floor_options, progress));
  std::vector<Pose2> raw2;
  raw2.reserve(out.raw.size());
  for (const auto& p : out.raw) raw2.push_back(FloorPose(p));
  std::vector<Node> nodes = MakeNodes(raw2, capture.frames(), o);
  for (const Node& n : nodes) {
    if (!n.after_jump) continue;
    ++out.jumps;
    out.jump_max_m =
        std::max(out.jump_max_m,
                 (n.raw.translation() -
                  raw2[static_cast<size_t>(n.first) - 1].translation())
                     .norm());
  }
  const int n_nodes = static_cast<int>(nodes.size());
  out.nodes = n_nodes;
  progress.Begin("pose refinement scans", n_nodes);
  const Status sliced =
      ParallelFor(n_nodes, o.threads, [&](int, int i) -> Status {
        GIST_RETURN_IF_ERROR(SliceNode(capture,
                                       floor_y,
                                       o,
                                       slice_options,
                                       &nodes[static_cast<size_t>(i)]));
        progress.Advance();
        return Ok();
      });
  progress.End();
  GIST_RETURN_IF_ERROR(sliced);
  for (const Node& n : nodes) out.scan_points += std::ssize(n.scan);
  out.scan_seconds = SecondsSince(t0);

  // 2–4. Sequential matching with the graph.
  const LikelihoodFieldOptions field_options{
      o.resolution_m, o.field_sigma_m, 1.0};
  ScanMatchOptions match_options;
  match_options.exclusion_m = o.loop_exclusion_m;
  match_options.exclusion_rad = o.loop_exclusion_deg * kDegToRad;
  PoseGraph2d graph;
  if (o.estimate_yaw_rate_bias)
    graph.EnableYawRateBias(o.yaw_rate_bias_prior_deg_per_min * kDegToRad /
                            60.0);
  PoseGraphOptions graph_options;
  graph_options.max_iterations = o.optimize_iterations;
  graph_options.robust_loss_scale = o.robust_loss_scale;
  // loop_constraints holds the accepted closure attempts' constraints, in
  // the attempts' order.
  std::vector<int> loop_constraints, odometry_constraints;
  bool in_consistency_pass = false;
  int pending_loops = 0, pending_axes = 0, last_optimized = 0;
  double local_score_sum = 0;
  std::vector<Eigen::Vector2f> buffer;
  auto collect = [&](int from, int to, const Pose2& frame, auto&& keep) {
    // Points of nodes [from, to] that pass keep(k), in `frame`.
    buffer.clear();
    const Pose2 inv = frame.Inverse();
    for (int k = from; k <= to; ++k) {
      if (!keep(k)) continue;
      const Pose2 t = inv * graph.pose(k);
      for (const auto& p : nodes[static_cast<size_t>(k)].scan)
        buffer.push_back((t * p.cast<double>()).cast<float>());
    }
    return buffer;
  };
  // Optimises, then drops closures whose whitened residual exceeds
  // loop_outlier_sigma (worst first, a few rounds) and optimises again: the
  // Cauchy loss bends the graph a little toward a false closure, which then
  // stands out against the consistent ones.
  auto optimize = [&](int iterations) {
    const auto t = Clock::now();
    graph_options.max_iterations = iterations;
    graph.Optimize(graph_options);
    ++out.optimizations;
    for (int round = 0; round < kOutlierRounds; ++round) {
      int dropped = 0;
      for (int k : loop_constraints) {
        if (graph.constraints()[static_cast<size_t>(k)].active &&
            graph.Residual(k) > o.loop_outlier_sigma) {
          graph.set_active(k, false);
          ++dropped;
        }
      }
      if (dropped == 0) break;
      out.loops_dropped_as_outliers += dropped;
      graph.Optimize(graph_options);
      ++out.optimizations;
    }
    out.optimize_seconds += SecondsSince(t);
  };

  // Matches the last loop_query_length_m of walk up to node n against the
  // nodes k that pass is_candidate(k) near n's estimate, within `window`;
  // adds the closure when it is unambiguous. Returns 1 when it did.
  auto try_closure =
      [&](int n, CorrelativeWindow window, const auto& is_candidate) -> int {
    const Pose2 here = graph.pose(n);
    // The window always reaches beyond the exclusion neighbourhood, so that
    // the ambiguity check has poses to compare against.
    window.linear_m =
        std::max(window.linear_m, o.loop_exclusion_m + 2 * o.resolution_m);
    const double reach = o.loop_search_radius_m + window.linear_m;
    // The candidates near the estimate, split into visits: runs of nodes
    // that follow each other on the walk, each consistent in itself (the
    // odometry between them is good), while two visits may still disagree
    // by their drift. Each visit is matched on its own, most recent first.
    std::vector<std::pair<int, int>> visits;  // [first, last] node
    for (int k = 0; k < graph.num_nodes(); ++k) {
      if (!is_candidate(k) ||
          (graph.pose(k).translation() - here.translation()).norm() > reach)
        continue;
      if (!visits.empty() &&
          nodes[static_cast<size_t>(k)].walked_m -
                  nodes[static_cast<size_t>(visits.back().second)].walked_m <=
              kVisitGapM) {
        visits.back().second = k;
      } else {
        visits.emplace_back(k, k);
      }
    }
    if (visits.empty()) return 0;
    const Node& node = nodes[static_cast<size_t>(n)];
    int from = n;
    while (from > 0 &&
           node.walked_m - nodes[static_cast<size_t>(from) - 1].walked_m <=
               o.loop_query_length_m)
      --from;
    const std::vector<Eigen::Vector2f> query = VoxelFilter(
        collect(from, n, here, [](int) { return true; }), 2 * o.resolution_m);
    if (std::ssize(query) < kMinScanPoints) return 0;
    int added = 0, tried = 0;
    for (auto v = visits.rbegin();
         v != visits.rend() && tried < o.loop_max_visits;
         ++v) {
      const int first = v->first, last = v->second;
      const std::vector<Eigen::Vector2f> target =
          collect(first, last, Pose2{}, [](int) { return true; });
      if (std::ssize(target) < kMinSubmapPoints) continue;
      ++tried;
      ++out.loop_attempts;
      const LikelihoodField field =
          LikelihoodField::Build(target, field_options);
      const ScanMatch m = SearchScan(field, query, here, window, match_options);
      const double hits = field.HitFraction(query, m.pose, kHitThreshold);
      // Tie the closure to the visit's node nearest the match.
      int anchor = first;
      double best = std::numeric_limits<double>::infinity();
      for (int k = first; k <= last; ++k) {
        const double d =
            (graph.pose(k).translation() - m.pose.translation()).norm();
        if (d < best) {
          best = d;
          anchor = k;
        }
      }
      if (anchor == n) continue;
      LoopClosureAttempt& a = out.closure_attempts.emplace_back();
      a.from_frame = nodes[static_cast<size_t>(anchor)].first;
      a.to_frame = node.first;
      a.consistency_pass = in_consistency_pass;
      a.estimated = graph.pose(anchor).Inverse() * here;
      a.matched = graph.pose(anchor).Inverse() * m.pose;
      a.score = m.score;
      a.margin = m.search_score - m.runner_up;
      a.hit_fraction = hits;
      a.window_m = window.linear_m;
      a.window_deg = window.angular_rad * kRadToDeg;
      if (m.score < o.loop_min_score || hits < o.loop_min_hit_fraction) {
        ++out.loops_rejected_score;
        continue;
      }
      if (a.margin < o.loop_min_margin) {
        a.outcome = LoopClosureAttempt::Outcome::kAmbiguous;
        ++out.loops_rejected_ambiguous;
        continue;
      }
      a.outcome = LoopClosureAttempt::Outcome::kAccepted;
      loop_constraints.push_back(static_cast<int>(graph.constraints().size()));
      graph.AddConstraint({anchor,
                           n,
                           graph.pose(anchor).Inverse() * m.pose,
                           o.loop_sigma_m,
                           o.loop_sigma_deg * kDegToRad,
                           true});
      ++out.loops_accepted;
      ++added;
    }
    return added;
  };

  // The structure axis: a node's constraint when its direction lies within
  // the gate of the axis at its estimate.
  std::vector<int> axis_waiting;
  auto direction = [&](int k) {
    return WrapQuarterTurn(graph.pose(k).yaw +
                           nodes[static_cast<size_t>(k)].axis.angle_rad);
  };
  auto add_axis = [&](int k) {
    if (graph.axis() &&
        std::abs(WrapQuarterTurn(direction(k) - *graph.axis())) >
            o.axis_gate_deg * kDegToRad) {
      ++out.axis_rejected_gate;
      return;
    }
    graph.AddAxisConstraint({k,
                             nodes[static_cast<size_t>(k)].axis.angle_rad,
                             o.axis_sigma_deg * kDegToRad});
    ++out.axis_constraints;
    ++pending_axes;
  };
  // The axis is first set by the waiting node whose direction most others
  // share (within the gate), so that one odd first view (a diagonal
  // display) cannot set it; then the others are added through the gate.
  auto settle_axis = [&] {
    if (axis_waiting.empty()) return;
    int best = axis_waiting.front(), best_votes = -1;
    for (int i : axis_waiting) {
      int votes = 0;
      for (int j : axis_waiting)
        votes += std::abs(WrapQuarterTurn(direction(i) - direction(j))) <=
                 o.axis_gate_deg * kDegToRad;
      if (votes > best_votes) {
        best_votes = votes;
        best = i;
      }
    }
    add_axis(best);
    for (int k : axis_waiting)
      if (k != best) add_axis(k);
    axis_waiting.clear();
  };

  progress.Begin("pose refinement", n_nodes);
  for (int n = 0; n < n_nodes; ++n) {
    const Node& node = nodes[static_cast<size_t>(n)];
    if (n == 0) {
      graph.AddNode(node.raw);
      if (o.structure_axis) {
        if (node.axis.found) {
          axis_waiting.push_back(0);
        } else {
          ++out.axis_not_found;
        }
      }
      progress.Advance();
      continue;
    }
    const Node& prev = nodes[static_cast<size_t>(n) - 1];
    // Across a relocalisation jump, the step the walk would have taken.
    const Pose2 odometry =
        prev.raw.Inverse() * (node.after_jump ? node.bridged : node.raw);
    const double step = odometry.translation().norm();
    const double widen_m = node.after_jump ? o.jump_sigma_m : 0.0;
    const double widen_deg = node.after_jump ? o.jump_sigma_deg : 0.0;
    const PoseGraphConstraint step_constraint{
        n - 1,
        n,
        odometry,
        o.odometry_sigma_fraction * step + o.odometry_sigma_min_m + widen_m,
        (o.odometry_sigma_deg_per_m * step + o.odometry_sigma_min_deg +
         widen_deg) *
            kDegToRad,
        false,
        true,
        capture.frames()[static_cast<size_t>(node.first)].timestamp_s -
            capture.frames()[static_cast<size_t>(prev.first)].timestamp_s};
    // The prediction takes the odometry with the bias estimated so far.
    const Pose2 predicted =
        graph.pose(n - 1) * graph.Corrected(step_constraint);
    graph.AddNode(predicted);
    odometry_constraints.push_back(
        static_cast<int>(graph.constraints().size()));
    graph.AddConstraint(step_constraint);

    // The structure axis, gated at the estimate (once the first nodes that
    // see one have settled it).
    if (o.structure_axis) {
      if (!node.axis.found) {
        ++out.axis_not_found;
      } else if (graph.axis()) {
        add_axis(n);
      } else {
        axis_waiting.push_back(n);
        if (std::ssize(axis_waiting) >= kAxisSettleNodes) settle_axis();
      }
    }

    // Local: against the last submap_length_m of walk.
    if (o.local_matching) {
      const auto t = Clock::now();
      int from = n - 1;
      while (from > 0 &&
             node.walked_m - nodes[static_cast<size_t>(from) - 1].walked_m <=
                 o.submap_length_m)
        --from;
      const Pose2 world{};
      const LikelihoodField field = LikelihoodField::Build(
          collect(from, n - 1, world, [](int) { return true; }), field_options);
      // Only the node's points on what the submap has seen: a point beyond
      // its frontier (the next metre of a shelf) is pulled back onto the
      // last point the submap knows, and all of them together would pull
      // the match back along the walk.
      std::vector<Eigen::Vector2f> overlap;
      for (const auto& p : node.scan) {
        if (field.ValueAt(predicted * p.cast<double>()) >= o.local_min_overlap)
          overlap.push_back(p);
      }
      const ScanMatch m =
          MatchScan(field,
                    overlap,
                    predicted,
                    {o.local_window_m, o.local_window_deg * kDegToRad},
                    match_options);
      // The node keeps the odometry's prediction: over a node's step the
      // odometry is more precise than a match of a partial view against a
      // partial submap, so the match enters the graph only as a constraint
      // of its own (weaker) standard deviation.
      if (std::ssize(overlap) >= kMinScanPoints &&
          std::ssize(buffer) >= kMinSubmapPoints &&
          m.score >= o.local_min_score) {
        graph.AddConstraint({n - 1,
                             n,
                             graph.pose(n - 1).Inverse() * m.pose,
                             o.match_sigma_m,
                             o.match_sigma_deg * kDegToRad,
                             false});
        ++out.local_matches;
        local_score_sum += m.score;
      } else {
        ++out.local_rejected;
      }
      out.local_seconds += SecondsSince(t);
    }

    // Loop closure against the walk at least loop_min_separation_m ago.
    if (n % o.loop_every_nodes == 0) {
      const auto t = Clock::now();
      const double limit = node.walked_m - o.loop_min_separation_m;
      double latest = -1;
      for (int k = 0; k < n; ++k) {
        if (nodes[static_cast<size_t>(k)].walked_m > limit) break;
        if ((graph.pose(k).translation() - graph.pose(n).translation())
                .norm() <= o.loop_search_radius_m)
          latest = nodes[static_cast<size_t>(k)].walked_m;
      }
      if (latest >= 0) {
        // The drift the walk since the earlier visit allows. (A closure
        // elsewhere since then does not shrink it: it ties the estimate
        // only to the place it matched.)
        const double since = node.walked_m - latest;
        const CorrelativeWindow window{
            std::min(o.loop_window_max_m,
                     o.loop_window_base_m + o.loop_window_per_m * since),
            std::min(o.loop_window_max_deg,
                     o.loop_window_base_deg + o.loop_window_deg_per_m * since) *
                kDegToRad};
        pending_loops += try_closure(n, window, [&](int k) {
          return nodes[static_cast<size_t>(k)].walked_m <= limit;
        });
      }
      out.loop_seconds += SecondsSince(t);
    }
    if ((pending_loops > 0 || pending_axes > 0) &&
        n - last_optimized >= o.optimize_every_nodes) {
      optimize(o.optimize_iterations);
      pending_loops = 0;
      pending_axes = 0;
      last_optimized = n;
    }
    progress.Advance();
  }
  progress.End();
  settle_axis();  // a walk with fewer views of the axis than it waits for
  if (out.local_matches > 0 || !loop_constraints.empty() ||
      out.axis_constraints > 0)
    optimize(o.final_iterations);
  // Consistency passes: with the drift mostly gone, every node is matched
  // again, in a small window, against all the walk at least
  // loop_min_separation_m away from it (later visits too), and the graph is
  // optimised again.
  in_consistency_pass = true;
  for (int pass = 0; pass < o.consistency_passes; ++pass) {
    const auto t = Clock::now();
    int added = 0;
    for (int n = 0; n < n_nodes; n += o.loop_every_nodes) {
      const double walked = nodes[static_cast<size_t>(n)].walked_m;
      added += try_closure(
          n,
          {o.consistency_window_m, o.consistency_window_deg * kDegToRad},
          [&](int k) {
            return std::abs(nodes[static_cast<size_t>(k)].walked_m - walked) >=
                   o.loop_min_separation_m;
          });
    }
    out.consistency_closures += added;
    out.loop_seconds += SecondsSince(t);
    if (added == 0) break;
    optimize(o.final_iterations);
  }
  out.local_score_mean =
      out.local_matches > 0 ? local_score_sum / out.local_matches : 0;
  int active_loops = 0;
  for (int k : loop_constraints) {
    if (!graph.constraints()[static_cast<size_t>(k)].active) continue;
    ++active_loops;
    const double r = graph.Residual(k);
    out.loop_residual_mean += r;
    out.loop_residual_max = std::max(out.loop_residual_max, r);
    out.loops_discounted += r > o.robust_loss_scale;
  }
  if (active_loops > 0) out.loop_residual_mean /= active_loops;
  size_t accepted = 0;
  for (LoopClosureAttempt& a : out.closure_attempts) {
    if (a.outcome != LoopClosureAttempt::Outcome::kAccepted) continue;
    const int k = loop_constraints[accepted++];
    a.active = graph.constraints()[static_cast<size_t>(k)].active;
    a.residual_sigma = graph.Residual(k);
  }
  if (graph.axis()) {
    out.axis_deg = *graph.axis() * kRadToDeg;
    int active = 0;
    for (int k = 0; k < std::ssize(graph.axis_constraints()); ++k) {
      if (!graph.axis_constraints()[static_cast<size_t>(k)].active) continue;
      out.axis_error_mean_deg += std::abs(graph.AxisError(k)) * kRadToDeg;
      ++active;
    }
    if (active > 0) out.axis_error_mean_deg /= active;
  }
  out.yaw_rate_bias_deg_per_min = graph.yaw_rate_bias() * kRadToDeg * 60.0;
  for (int k : odometry_constraints)
    out.odometry_residual_mean += graph.Residual(k);
  if (!odometry_constraints.empty())
    out.odometry_residual_mean /=
        static_cast<double>(odometry_constraints.size());

  // 5. Every frame by its nodes' corrections.
  std::vector<Pose2> correction(static_cast<size_t>(n_nodes));
  for (int n = 0; n < n_nodes; ++n)
    correction[static_cast<size_t>(n)] =
        graph.pose(n) * nodes[static_cast<size_t>(n)].raw.Inverse();
  for (int n = 0; n < n_nodes; ++n) {
    const Node& node = nodes[static_cast<size_t>(n)];
    for (int f = node.first; f < node.end; ++f) {
      Pose2 c = correction[static_cast<size_t>(n)];
      if (n + 1 < n_nodes && !nodes[static_cast<size_t>(n) + 1].after_jump) {
        const double u =
            static_cast<double>(f - node.first) / (node.end - node.first);
        c = Interpolate(c, correction[static_cast<size_t>(n) + 1], u);
      }
      Eigen::Isometry3d& p = out.refined[static_cast<size_t>(f)];
      p = WorldCorrection(c) * out.raw[static_cast<size_t>(f)];
      out.max_correction_m = std::max(
          out.max_correction_m,
          (p.translation() - out.raw[static_cast<size_t>(f)].translation())
              .norm());
    }
  }
  const Pose2 last_c = correction.back();
  out.final_correction_m =
      (out.refined.back().translation() - out.raw.back().translation()).norm();
  out.final_correction_deg = std::abs(last_c.yaw) * kRadToDeg;
  out.seconds = SecondsSince(t0);
  return out;
}

std::string TumTrajectory(const std::vector<capture::Frame>& frames,
                          const std::vector<Eigen::Isometry3d>& poses) {
  std::string s =
      "# timestamp tx ty tz qx qy qz qw (camera-to-world, world +y up, "
      "OpenCV camera axes)\n";
  GIST_CHECK(frames.size() == poses.size(),
             "TumTrajectory: one pose per frame");
  for (size_t i = 0; i < frames.size(); ++i) {
    Eigen::Quaterniond q(poses[i].linear());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d& t = poses[i].translation();
    s += StrFormat("%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                   frames[i].timestamp_s,
                   t.x(),
                   t.y(),
                   t.z(),
                   q.x(),
                   q.y(),
                   q.z(),
                   q.w());
  }
  return s;
}

}  // namespace gist::map
