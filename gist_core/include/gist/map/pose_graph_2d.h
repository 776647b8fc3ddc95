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
#pragma once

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
  // The whitened residual norm of constraint k (in standard deviations) at
  // the current poses.
  double Residual(int k) const;

 private:
  std::vector<Pose2> poses_;
  std::vector<PoseGraphConstraint> constraints_;
};

}  // namespace gist::map
