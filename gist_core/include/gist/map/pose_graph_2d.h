// An SE(2) pose graph on the floor plane, optimised with Ceres Solver
// (sparse normal Cholesky, Levenberg–Marquardt), as in Ceres' own
// pose_graph_2d example and Cartographer's optimisation problem.
//
//   PoseGraph2d graph;
//   graph.AddNode(odometry_pose);                      // node 0 is held fixed
//   graph.AddConstraint({0, 1, relative, 0.02, 0.005, /*robust=*/false});
//   PoseGraphSummary s = graph.Optimize(PoseGraphOptions{});
//
// A constraint says that node b seen from node a is `relative`
// (a⁻¹ · b), with standard deviations in metres (translation, each axis)
// and radians. Robust constraints (loop closures) go through a Cauchy loss
// of scale `robust_loss_scale` (in units of their standard deviation), so
// that one false closure bends the graph a little instead of folding it.
//
// Axis constraints are absolute heading observations of a rectilinear
// floor plan: node n's scan has its dominant structure at `local_rad` in
// the node's frame, so n.yaw + local_rad is the map's structure axis modulo
// a quarter turn. The axis is one free angle of the graph (initialised by
// the first axis constraint), so the constraints agree among themselves
// without fixing where the axis lies; node 0 still anchors the map frame.
// They are robust (Cauchy, robust_loss_scale).
//
// A yaw-rate bias (EnableYawRateBias) is one more free parameter: the
// odometry's heading drifts at a steady rate (a gyro bias the visual-inertial
// filter has not fully estimated), so a constraint that spans dt_s seconds
// of odometry measured its relative yaw high by bias · dt_s. Closures
// observe the bias through the loops they close, and correcting it turns
// back the heading drift of the walk before the first closure too, which no
// closure reaches (without it the whole map keeps that turn). A Gaussian
// prior (zero mean, prior σ) holds it until closures observe it.
#pragma once

#include <optional>
#include <vector>

#include "gist/map/scan_matching.h"

namespace gist::map {

struct PoseGraphConstraint {
  int a = 0, b = 0;
  Pose2 relative;  // pose of b in a's frame
  double sigma_m = 0.05;
  double sigma_rad = 0.01;
  bool robust = false;
  // Inactive constraints stay in the graph but are left out of Optimize
  // (outlier rejection).
  bool active = true;
  // Seconds of odometry the constraint spans (odometry constraints): with
  // the yaw-rate bias enabled its yaw is corrected by bias · dt_s. 0 for
  // scan matches and closures, which measure the heading itself.
  double dt_s = 0;
};

struct AxisConstraint {
  int node = 0;
  double local_rad = 0;  // the structure's direction in the node's frame
  double sigma_rad = 0.01;
  bool active = true;
};

struct PoseGraphOptions {
  // Levenberg–Marquardt iterations at most. Range [1, 1000].
  int max_iterations = 50;
  // Scale of the Cauchy loss of robust constraints, in standard deviations:
  // residuals well beyond it count about logarithmically. Range (0, 100].
  double robust_loss_scale = 3.0;
};

struct PoseGraphSummary {
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  bool converged = false;
};

class PoseGraph2d {
 public:
  // Returns the node's index. Node 0 is held fixed (the map frame's anchor).
  int AddNode(const Pose2& initial);
  void AddConstraint(const PoseGraphConstraint& c);
  void AddAxisConstraint(const AxisConstraint& c);
  // Estimates the odometry's yaw-rate bias (rad/s) with the graph, its prior
  // N(0, prior_sigma_rad_per_s²). Before the first call the bias is 0.
  void EnableYawRateBias(double prior_sigma_rad_per_s);
  bool yaw_rate_bias_enabled() const { return bias_prior_sigma_ > 0; }
  // The estimate (rad/s), and a constraint's measured relative pose with its
  // yaw corrected by it.
  double yaw_rate_bias() const { return bias_; }
  Pose2 Corrected(const PoseGraphConstraint& c) const;

  PoseGraphSummary Optimize(const PoseGraphOptions& options);

  int num_nodes() const { return static_cast<int>(poses_.size()); }
  const Pose2& pose(int i) const { return poses_[static_cast<size_t>(i)]; }
  void set_pose(int i, const Pose2& p) { poses_[static_cast<size_t>(i)] = p; }
  const std::vector<PoseGraphConstraint>& constraints() const {
    return constraints_;
  }
  void set_active(int k, bool active) {
    constraints_[static_cast<size_t>(k)].active = active;
  }
  const std::vector<AxisConstraint>& axis_constraints() const {
    return axis_constraints_;
  }
  void set_axis_active(int k, bool active) {
    axis_constraints_[static_cast<size_t>(k)].active = active;
  }
  // The structure axis in the map frame, in [−π/4, π/4); none before the
  // first axis constraint.
  std::optional<double> axis() const { return axis_; }
  // The whitened residual norm of constraint k (in standard deviations) at
  // the current poses.
  double Residual(int k) const;
  // Axis constraint k's residual: the node's structure direction in the map
  // frame minus the axis, wrapped to a quarter turn (radians, signed).
  double AxisError(int k) const;

 private:
  std::vector<Pose2> poses_;
  std::vector<PoseGraphConstraint> constraints_;
  std::vector<AxisConstraint> axis_constraints_;
  std::optional<double> axis_;
  double bias_prior_sigma_ = 0;  // 0: no bias estimated
  double bias_ = 0;
};

}  // namespace gist::map
