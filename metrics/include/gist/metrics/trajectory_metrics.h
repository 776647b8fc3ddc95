// Error of an estimated camera trajectory against the true one, as the TUM
// RGB-D benchmark (Sturm et al. 2012) and evo define it, and a reader for the
// TUM trajectory format both tools use. Pure functions: the poses are
// matched by index (pose i of the estimate is pose i of the truth); the
// caller associates timestamps.
//
//   GIST_ASSIGN_OR_RETURN(auto tum, ReadTumTrajectory("estimate.tum"));
//   std::vector<Eigen::Isometry3d> estimated;  // index-matched with truth
//   for (const TumPose& p : tum) estimated.push_back(p.world_T_camera);
//   GIST_ASSIGN_OR_RETURN(TrajectoryError e, ScoreTrajectory(estimated,
//   truth)); e.ate_rmse_m, e.end_error_m, e.yaw_rmse_deg, e.rpe_rmse_m;
//   ToJson(e)
//
// Frames: poses are world_T_camera (camera-to-world), world +y up (the
// ARKit-style world of captures, README "Frames"); only positions and the
// heading about +y are compared, so the camera axes convention does not
// matter.
//
// Definitions.
//   alignment: the rigid transform truth_T_estimate (rotation + translation,
//     no scale) minimising the sum of squared position residuals, in closed
//     form (Horn 1987 / Umeyama 1991: Eigen::umeyama(est, truth, false)).
//     When the estimated or the true positions are collinear (or all equal)
//     the rotation about that line is undetermined: ATE is still exact (every
//     minimiser has the same residuals) but the aligned orientations are not,
//     so alignment_degenerate is set and yaw_rmse_deg is NaN.
//   ATE (absolute trajectory error): e_i = |truth_T_estimate · p_est_i −
//     p_true_i|, summarised as RMSE, mean, median (the mean of the two
//     middle values for an even count) and max.
//   end error: |p_est_last − p_true_last| with no alignment. The map frame
//     is anchored at the first pose, so this is the drift a user sees at the
//     end of the walk.
//   yaw error: the world-frame orientation error dR_i = R_aligned_i ·
//     R_true_iᵀ (R_aligned_i = the alignment's rotation · R_est_i) and its
//     twist about world +y (swing-twist decomposition: 2·atan2(q_y, q_w) of
//     dR_i's quaternion), wrapped to (−180°, 180°]; reported as RMSE in
//     degrees. A pure heading drift of θ gives θ whatever the camera's
//     pitch.
//   RPE (relative pose error over a distance, TUM's evaluate_rpe with a
//     metric delta): L_k = the true path length from pose 0 to pose k; for
//     every i, j is the first index with L_j − L_i >= rpe_delta_m (1e-9 m
//     tolerance for rounding); no pair when the rest of the path is shorter.
//     E_ij = (T_true_i⁻¹ T_true_j)⁻¹ (T_est_i⁻¹ T_est_j); translation error
//     |t(E_ij)|, rotation error the angle of R(E_ij). Independent of the
//     alignment (a rigid change of the estimate's world cancels). A uniform
//     scale error s on a straight walk gives |s − 1| · rpe_delta_m.
// Complexity: O(n log n) in the number of poses (the median's sort).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/pose_refinement.h"

namespace gist::metrics {

struct TrajectoryErrorOptions {
  // Path length (of the truth) between the two poses of an RPE pair. The
  // TUM benchmark and evo leave it to the user; 10 m is about one aisle of
  // a store walk. Range (0, 100000].
  double rpe_delta_m = 10.0;

  // InvalidArgument naming the field, e.g.
  // "trajectory_error.rpe_delta_m = -1: must be in (0, 100000]".
  Status Validate() const;
};
nlohmann::json ToJson(const TrajectoryErrorOptions& options);
// Strict: unknown keys and out-of-range values are errors naming
// `source`.field.
Result<TrajectoryErrorOptions> TrajectoryErrorOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

struct TrajectoryError {
  int poses = 0;

  // The rigid alignment applied for ATE and yaw (see above).
  Eigen::Isometry3d truth_T_estimate = Eigen::Isometry3d::Identity();
  bool alignment_degenerate = false;

  // ATE after alignment, metres.
  double ate_rmse_m = 0;
  double ate_mean_m = 0;
  double ate_median_m = 0;
  double ate_max_m = 0;

  // Unaligned final-position error, metres.
  double end_error_m = 0;

  // Heading error about world +y after alignment, degrees; NaN when
  // alignment_degenerate.
  double yaw_rmse_deg = 0;

  // RPE over rpe_delta_m of true path; statistics NaN when rpe_pairs = 0
  // (the path is shorter than rpe_delta_m).
  double rpe_delta_m = 0;
  int rpe_pairs = 0;
  double rpe_rmse_m = 0;
  double rpe_mean_m = 0;
  double rpe_max_m = 0;
  double rpe_rotation_rmse_deg = 0;
};

// Scores `estimated` against `truth` (parallel, world_T_camera). Errors
// (InvalidArgument): the two differ in length ("estimated has 5 poses, truth
// 6"), fewer than 3 poses, a non-finite value or a linear part that is not a
// rotation ("truth[4]: ..."), options that do not validate.
Result<TrajectoryError> ScoreTrajectory(
    const std::vector<Eigen::Isometry3d>& estimated,
    const std::vector<Eigen::Isometry3d>& truth,
    const TrajectoryErrorOptions& options = {});

// {"poses", "alignment": {"degenerate", "translation_m": [x, y, z],
// "rotation_deg"}, "ate_m": {"rmse", "mean", "median", "max"},
// "end_error_m", "yaw_rmse_deg", "rpe": {"delta_m", "pairs", "rmse_m",
// "mean_m", "max_m", "rotation_rmse_deg"}}; NaN as null.
nlohmann::json ToJson(const TrajectoryError& error);

// Loop closures scored against the truth: an attempt's matched relative
// floor pose (map::LoopClosureAttempt::matched) against the true one,
// FloorPose(truth[from])⁻¹ · FloorPose(truth[to]). A closure is right when
// its translation error is at most max_error_m and its heading error at
// most max_error_deg: a fraction of a shelf's depth, so that a match onto
// the neighbouring face (0.3–0.6 m off) is wrong.
struct ClosureScoreOptions {
  double max_error_m = 0.15;   // range (0, 10]
  double max_error_deg = 1.5;  // range (0, 90]
};

struct ClosureScore {
  int attempts = 0;
  int accepted = 0, accepted_wrong = 0;
  // Accepted and still in the graph after outlier rejection.
  int active = 0, active_wrong = 0;
  // Rejected attempts whose match was right after all.
  int ambiguous = 0, ambiguous_right = 0;
  int low_score = 0, low_score_right = 0;
  // Attempts whose true pose lay outside their search window (the estimate
  // had drifted farther than the window allowed).
  int truth_outside_window = 0;
  // Errors of the active closures: median and 90th percentile of the
  // translation (m), mean heading error (deg); NaN with none active.
  double active_error_median_m = 0, active_error_p90_m = 0;
  double active_yaw_error_mean_deg = 0;
};

// Errors (InvalidArgument): options out of range, an attempt's frame outside
// `truth`.
Result<ClosureScore> ScoreClosures(
    const std::vector<map::LoopClosureAttempt>& attempts,
    const std::vector<Eigen::Isometry3d>& truth,
    const ClosureScoreOptions& options = {});
// {"attempts", "accepted", "accepted_wrong", "active", "active_wrong",
// "ambiguous", "ambiguous_right", "low_score", "low_score_right",
// "truth_outside_window", "active_error_m": {"median", "p90"},
// "active_yaw_error_mean_deg", "right_within": {"m", "deg"}}; NaN as null.
nlohmann::json ToJson(const ClosureScore& score,
                      const ClosureScoreOptions& options = {});

// One line of a TUM trajectory file.
struct TumPose {
  double timestamp_s = 0;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
};

// Reads a TUM trajectory file: one pose a line, "timestamp tx ty tz qx qy qz
// qw" separated by spaces or tabs (position in metres, unit quaternion of
// world_T_camera); blank lines and lines starting with '#' are skipped.
// Strict: every other line must hold exactly 8 finite numbers (C syntax, no
// leading '+'), the quaternion's norm must be within 1e-3 of 1 (it is then
// normalised), and timestamps must increase. Errors: NotFound when the file
// cannot be opened; IoError when reading fails;
// ParseError "path:line: what" for a malformed line, "path: no poses" for a
// file without one.
Result<std::vector<TumPose>> ReadTumTrajectory(
    const std::filesystem::path& path);

}  // namespace gist::metrics
