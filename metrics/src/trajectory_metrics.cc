#include "gist/metrics/trajectory_metrics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "gist/common/json_reader.h"
#include "gist/common/option_checks.h"
#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"

namespace gist::metrics {
namespace {

// File-local names carry a trajectory prefix: unity builds put this file in
// one translation unit with the other metrics sources.

constexpr double kTrajectoryNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTrajectoryRadToDeg = 180.0 / std::numbers::pi;

nlohmann::json TrajectoryJsonNumber(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

struct TrajectoryResidualStats {
  double rmse = kTrajectoryNaN, mean = kTrajectoryNaN, median = kTrajectoryNaN,
         max = kTrajectoryNaN;
};

TrajectoryResidualStats SummariseTrajectoryResiduals(std::vector<double> v) {
  TrajectoryResidualStats s;
  if (v.empty()) return s;
  double sum = 0, sum_sq = 0;
  for (double x : v) {
    sum += x;
    sum_sq += x * x;
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  s.median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  s.max = v.back();
  return s;
}

Status CheckTrajectoryPoses(const std::vector<Eigen::Isometry3d>& poses,
                            const char* name) {
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix4d& m = poses[i].matrix();
    if (!m.allFinite()) {
      return InvalidArgument(
          StrFormat("%s[%zu]: pose has a non-finite value", name, i));
    }
    const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
    const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
    if (off > 1e-6 || r.determinant() <= 0) {
      return InvalidArgument(StrFormat(
          "%s[%zu]: linear part is not a rotation (|R^T R - I| = %g, det = %g)",
          name,
          i,
          off,
          r.determinant()));
    }
  }
  return Ok();
}

// Twist about world +y of a rotation, radians in [−π, π].
double TrajectoryYawAboutUp(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return std::remainder(2.0 * std::atan2(q.y(), q.w()), 2.0 * std::numbers::pi);
}

constexpr std::array<const char*, 8> kTumFields = {
    "timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};

}  // namespace

Status TrajectoryErrorOptions::Validate() const {
  return CheckOptionRange(
      "trajectory_error", "rpe_delta_m", rpe_delta_m, 0, 100000, true);
}

nlohmann::json ToJson(const TrajectoryErrorOptions& options) {
  return {{"rpe_delta_m", options.rpe_delta_m}};
}

Result<TrajectoryErrorOptions> TrajectoryErrorOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  TrajectoryErrorOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("rpe_delta_m", o.rpe_delta_m);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return o;
}

Result<TrajectoryError> ScoreTrajectory(
    const std::vector<Eigen::Isometry3d>& estimated,
    const std::vector<Eigen::Isometry3d>& truth,
    const TrajectoryErrorOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (estimated.size() != truth.size()) {
    return InvalidArgument(StrFormat(
        "estimated has %zu poses, truth %zu", estimated.size(), truth.size()));
  }
  if (truth.size() < 3) {
    return InvalidArgument(StrFormat(
        "trajectory of %zu poses: at least 3 are needed", truth.size()));
  }
  GIST_RETURN_IF_ERROR(CheckTrajectoryPoses(estimated, "estimated"));
  GIST_RETURN_IF_ERROR(CheckTrajectoryPoses(truth, "truth"));

  const size_t n = truth.size();
  TrajectoryError e;
  e.poses = static_cast<int>(n);

  Eigen::Matrix3Xd p_est(3, n), p_true(3, n);
  for (size_t i = 0; i < n; ++i) {
    p_est.col(i) = estimated[i].translation();
    p_true.col(i) = truth[i].translation();
  }
  e.truth_T_estimate.matrix() = Eigen::umeyama(p_est, p_true, false);

  // Rank of the cross-covariance Umeyama decomposes: below 2 the rotation
  // about the (common) line is free.
  const Eigen::Matrix3Xd c_est = p_est.colwise() - p_est.rowwise().mean();
  const Eigen::Matrix3Xd c_true = p_true.colwise() - p_true.rowwise().mean();
  const Eigen::Vector3d sigma =
      Eigen::JacobiSVD<Eigen::Matrix3d>(c_true * c_est.transpose())
          .singularValues();
  e.alignment_degenerate = !(sigma(1) > 1e-10 * sigma(0));

  std::vector<double> ate(n), yaw_sq(n);
  for (size_t i = 0; i < n; ++i) {
    ate[i] = (e.truth_T_estimate * p_est.col(i) - p_true.col(i)).norm();
    const Eigen::Matrix3d d_world = e.truth_T_estimate.linear() *
                                    estimated[i].linear() *
                                    truth[i].linear().transpose();
    const double yaw_deg = TrajectoryYawAboutUp(d_world) * kTrajectoryRadToDeg;
    yaw_sq[i] = yaw_deg * yaw_deg;
  }
  const TrajectoryResidualStats a = SummariseTrajectoryResiduals(ate);
  e.ate_rmse_m = a.rmse;
  e.ate_mean_m = a.mean;
  e.ate_median_m = a.median;
  e.ate_max_m = a.max;
  e.end_error_m = (p_est.col(n - 1) - p_true.col(n - 1)).norm();
  if (e.alignment_degenerate) {
    e.yaw_rmse_deg = kTrajectoryNaN;
  } else {
    double sum = 0;
    for (double v : yaw_sq) sum += v;
    e.yaw_rmse_deg = std::sqrt(sum / static_cast<double>(n));
  }

  // RPE. L[j] − L[i] only shrinks as i grows, so j never moves back.
  e.rpe_delta_m = options.rpe_delta_m;
  std::vector<double> path_m(n, 0.0);
  for (size_t k = 1; k < n; ++k)
    path_m[k] = path_m[k - 1] + (p_true.col(k) - p_true.col(k - 1)).norm();
  constexpr double kRoundingM = 1e-9;
  std::vector<double> rpe_t, rpe_r_sq;
  size_t j = 1;
  for (size_t i = 0; i + 1 < n; ++i) {
    j = std::max(j, i + 1);
    while (j < n && path_m[j] - path_m[i] < options.rpe_delta_m - kRoundingM)
      ++j;
    if (j >= n) break;
    const Eigen::Isometry3d d_true = truth[i].inverse() * truth[j];
    const Eigen::Isometry3d d_est = estimated[i].inverse() * estimated[j];
    const Eigen::Isometry3d err = d_true.inverse() * d_est;
    rpe_t.push_back(err.translation().norm());
    const double r_deg =
        Eigen::AngleAxisd(err.linear()).angle() * kTrajectoryRadToDeg;
    rpe_r_sq.push_back(r_deg * r_deg);
  }
  e.rpe_pairs = static_cast<int>(rpe_t.size());
  const TrajectoryResidualStats r = SummariseTrajectoryResiduals(rpe_t);
  e.rpe_rmse_m = r.rmse;
  e.rpe_mean_m = r.mean;
  e.rpe_max_m = r.max;
  if (rpe_r_sq.empty()) {
    e.rpe_rotation_rmse_deg = kTrajectoryNaN;
  } else {
    double sum = 0;
    for (double v : rpe_r_sq) sum += v;
    e.rpe_rotation_rmse_deg =
        std::sqrt(sum / static_cast<double>(rpe_r_sq.size()));
  }
  return e;
}

nlohmann::json ToJson(const TrajectoryError& e) {
  const Eigen::Vector3d t = e.truth_T_estimate.translation();
  const double rotation_deg =
      Eigen::AngleAxisd(e.truth_T_estimate.linear()).angle() *
      kTrajectoryRadToDeg;
  return {
      {"poses", e.poses},
      {"alignment",
       {{"degenerate", e.alignment_degenerate},
        {"translation_m", {t.x(), t.y(), t.z()}},
        {"rotation_deg", TrajectoryJsonNumber(rotation_deg)}}},
      {"ate_m",
       {{"rmse", TrajectoryJsonNumber(e.ate_rmse_m)},
        {"mean", TrajectoryJsonNumber(e.ate_mean_m)},
        {"median", TrajectoryJsonNumber(e.ate_median_m)},
        {"max", TrajectoryJsonNumber(e.ate_max_m)}}},
      {"end_error_m", TrajectoryJsonNumber(e.end_error_m)},
      {"yaw_rmse_deg", TrajectoryJsonNumber(e.yaw_rmse_deg)},
      {"rpe",
       {{"delta_m", e.rpe_delta_m},
        {"pairs", e.rpe_pairs},
        {"rmse_m", TrajectoryJsonNumber(e.rpe_rmse_m)},
        {"mean_m", TrajectoryJsonNumber(e.rpe_mean_m)},
        {"max_m", TrajectoryJsonNumber(e.rpe_max_m)},
        {"rotation_rmse_deg", TrajectoryJsonNumber(e.rpe_rotation_rmse_deg)}}}};
}

Result<std::vector<TumPose>> ReadTumTrajectory(
    const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, uint64_t{1} << 30, "a TUM trajectory"));
  std::istringstream in(text);
  std::vector<TumPose> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    auto fail = [&](const std::string& what) {
      return ParseError(
          StrFormat("%s:%d: %s", path.string().c_str(), line_no, what.c_str()));
    };
    std::array<double, 8> v{};
    size_t count = 0;
    size_t pos = first;
    while (pos < line.size()) {
      const size_t end =
          std::min(line.find_first_of(" \t\r", pos), line.size());
      const std::string_view token(line.data() + pos, end - pos);
      if (count < v.size()) {
        double x = 0;
        const auto [ptr, ec] =
            std::from_chars(token.data(), token.data() + token.size(), x);
        if (ec != std::errc() || ptr != token.data() + token.size()) {
          return fail(StrFormat("%s is not a number: \"%.*s\"",
                                kTumFields[count],
                                static_cast<int>(token.size()),
                                token.data()));
        }
        if (!std::isfinite(x))
          return fail(StrFormat("%s = %g: not finite", kTumFields[count], x));
        v[count] = x;
      }
      ++count;
      pos = line.find_first_not_of(" \t\r", end);
      if (pos == std::string::npos) break;
    }
    if (count != v.size()) {
      return fail(StrFormat(
          "%zu fields, expected 8 (timestamp tx ty tz qx qy qz qw)", count));
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      return fail(StrFormat(
          "quaternion (qx qy qz qw) has norm %g, expected 1 (within 1e-3)",
          q.norm()));
    }
    if (!out.empty() && !(v[0] > out.back().timestamp_s)) {
      return fail(StrFormat("timestamp %.9g is not after the previous %.9g",
                            v[0],
                            out.back().timestamp_s));
    }
    TumPose p;
    p.timestamp_s = v[0];
    p.world_T_camera.linear() = q.normalized().toRotationMatrix();
    p.world_T_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(p);
  }
  if (in.bad()) return IoError(path.string() + ": read failed");
  if (out.empty()) return ParseError(path.string() + ": no poses");
  return out;
}

Result<ClosureScore> ScoreClosures(
    const std::vector<map::LoopClosureAttempt>& attempts,
    const std::vector<Eigen::Isometry3d>& truth,
    const ClosureScoreOptions& options) {
  GIST_RETURN_IF_ERROR(CheckOptionRange(
      "closure_score", "max_error_m", options.max_error_m, 0, 10, true));
  GIST_RETURN_IF_ERROR(CheckOptionRange(
      "closure_score", "max_error_deg", options.max_error_deg, 0, 90, true));
  ClosureScore s;
  std::vector<double> active_errors, active_yaw_errors;
  const auto n = static_cast<int64_t>(truth.size());
  for (const map::LoopClosureAttempt& a : attempts) {
    if (a.from_frame < 0 || a.to_frame < 0 || a.from_frame >= n ||
        a.to_frame >= n) {
      return InvalidArgument(StrFormat(
          "closure attempt %d → %d: frame outside the %lld true poses",
          a.from_frame,
          a.to_frame,
          static_cast<long long>(n)));
    }
    const map::Pose2 t =
        map::FloorPose(truth[static_cast<size_t>(a.from_frame)]).Inverse() *
        map::FloorPose(truth[static_cast<size_t>(a.to_frame)]);
    auto errors = [&t](const map::Pose2& p) {
      return std::pair{
          (p.translation() - t.translation()).norm(),
          std::abs(map::WrapAngle(p.yaw - t.yaw)) * kTrajectoryRadToDeg};
    };
    const auto [error_m, error_deg] = errors(a.matched);
    const bool right =
        error_m <= options.max_error_m && error_deg <= options.max_error_deg;
    const auto [estimate_m, estimate_deg] = errors(a.estimated);
    ++s.attempts;
    s.truth_outside_window +=
        estimate_m > a.window_m || estimate_deg > a.window_deg;
    switch (a.outcome) {
      case map::LoopClosureAttempt::Outcome::kAccepted:
        ++s.accepted;
        s.accepted_wrong += !right;
        if (a.active) {
          ++s.active;
          s.active_wrong += !right;
          active_errors.push_back(error_m);
          active_yaw_errors.push_back(error_deg);
        }
        break;
      case map::LoopClosureAttempt::Outcome::kAmbiguous:
        ++s.ambiguous;
        s.ambiguous_right += right;
        break;
      case map::LoopClosureAttempt::Outcome::kLowScore:
        ++s.low_score;
        s.low_score_right += right;
        break;
    }
  }
  s.active_error_median_m = SummariseTrajectoryResiduals(active_errors).median;
  s.active_yaw_error_mean_deg =
      SummariseTrajectoryResiduals(active_yaw_errors).mean;
  s.active_error_p90_m = kTrajectoryNaN;
  if (!active_errors.empty()) {
    std::sort(active_errors.begin(), active_errors.end());
    // Linear interpolation between the closest ranks.
    const double x = 0.9 * static_cast<double>(active_errors.size() - 1);
    const auto lo = static_cast<size_t>(std::floor(x));
    const size_t hi = std::min(lo + 1, active_errors.size() - 1);
    s.active_error_p90_m =
        active_errors[lo] +
        (x - static_cast<double>(lo)) * (active_errors[hi] - active_errors[lo]);
  }
  return s;
}

nlohmann::json ToJson(const ClosureScore& s,
                      const ClosureScoreOptions& options) {
  return {{"attempts", s.attempts},
          {"accepted", s.accepted},
          {"accepted_wrong", s.accepted_wrong},
          {"active", s.active},
          {"active_wrong", s.active_wrong},
          {"ambiguous", s.ambiguous},
          {"ambiguous_right", s.ambiguous_right},
          {"low_score", s.low_score},
          {"low_score_right", s.low_score_right},
          {"truth_outside_window", s.truth_outside_window},
          {"active_error_m",
           {{"median", TrajectoryJsonNumber(s.active_error_median_m)},
            {"p90", TrajectoryJsonNumber(s.active_error_p90_m)}}},
          {"active_yaw_error_mean_deg",
           TrajectoryJsonNumber(s.active_yaw_error_mean_deg)},
          {"right_within",
           {{"m", options.max_error_m}, {"deg", options.max_error_deg}}}};
}

}  // namespace gist::metrics
