#include "gist/map/pose_graph_2d.h"

#include <ceres/ceres.h>

#include <array>
#include <cmath>
#include <numbers>

#include "gist/common/status.h"
#include "gist/map/structure_axis.h"

namespace gist::map {
namespace {

template <typename T>
T Wrap(const T& a) {
  using std::floor;
  constexpr double kTwoPi = 2 * std::numbers::pi;
  return a - kTwoPi * floor((a + std::numbers::pi) / kTwoPi);
}

// Residual of "b in a's frame is z", whitened: (R(a)ᵀ(b − a) − z_t) / σ_t
// and wrap(b.yaw − a.yaw − z_yaw) / σ_yaw.
struct RelativePoseCost {
  Pose2 z;
  double inv_sigma_m, inv_sigma_rad;

  template <typename T>
  bool operator()(const T* const a, const T* const b, T* r) const {
    using std::cos;
    using std::sin;
    const T c = cos(a[2]), s = sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = (c * dx + s * dy - z.x) * inv_sigma_m;
    r[1] = (-s * dx + c * dy - z.y) * inv_sigma_m;
    r[2] = Wrap(b[2] - a[2] - z.yaw) * inv_sigma_rad;
    return true;
  }
};

// RelativePoseCost with the measured yaw corrected by the yaw-rate bias:
// wrap(b.yaw − a.yaw − (z_yaw − bias · dt)) / σ_yaw.
struct BiasedRelativePoseCost {
  RelativePoseCost pose;
  double dt_s;

  template <typename T>
  bool operator()(const T* const a,
                  const T* const b,
                  const T* const bias,
                  T* r) const {
    pose(a, b, r);
    r[2] = Wrap(b[2] - a[2] - pose.z.yaw + bias[0] * dt_s) * pose.inv_sigma_rad;
    return true;
  }
};

// The bias's prior: bias / σ.
struct BiasPriorCost {
  double inv_sigma;

  template <typename T>
  bool operator()(const T* const bias, T* r) const {
    r[0] = bias[0] * inv_sigma;
    return true;
  }
};

// a wrapped to [−π/4, π/4) (floor's derivative is zero, as Wrap's): the
// residual's WrapQuarterTurn, for Ceres' Jets.
template <typename T>
T WrapQuarter(const T& a) {
  using std::floor;
  constexpr double kQuarter = std::numbers::pi / 2;
  return a - kQuarter * floor((a + kQuarter / 2) / kQuarter);
}

// Residual of "the node's structure direction is the axis", whitened:
// wrap¼(node.yaw + local − axis) / σ.
struct AxisCost {
  double local_rad, inv_sigma_rad;

  template <typename T>
  bool operator()(const T* const node, const T* const axis, T* r) const {
    r[0] = WrapQuarter(node[2] + local_rad - axis[0]) * inv_sigma_rad;
    return true;
  }
};

}  // namespace

int PoseGraph2d::AddNode(const Pose2& initial) {
  poses_.push_back(initial);
  return num_nodes() - 1;
}

void PoseGraph2d::AddConstraint(const PoseGraphConstraint& c) {
  GIST_CHECK(c.a >= 0 && c.b >= 0 && c.a < num_nodes() && c.b < num_nodes() &&
                 c.a != c.b,
             "PoseGraph2d: a constraint joins two distinct existing nodes");
  GIST_CHECK(c.sigma_m > 0 && c.sigma_rad > 0,
             "PoseGraph2d: standard deviations must be positive");
  constraints_.push_back(c);
}

void PoseGraph2d::AddAxisConstraint(const AxisConstraint& c) {
  GIST_CHECK(c.node >= 0 && c.node < num_nodes(),
             "PoseGraph2d: an axis constraint on an existing node");
  GIST_CHECK(c.sigma_rad > 0,
             "PoseGraph2d: standard deviations must be positive");
  if (!axis_)
    axis_ =
        WrapQuarterTurn(poses_[static_cast<size_t>(c.node)].yaw + c.local_rad);
  axis_constraints_.push_back(c);
}

void PoseGraph2d::EnableYawRateBias(double prior_sigma_rad_per_s) {
  GIST_CHECK(prior_sigma_rad_per_s > 0,
             "PoseGraph2d: the bias prior's standard deviation must be "
             "positive");
  bias_prior_sigma_ = prior_sigma_rad_per_s;
}

Pose2 PoseGraph2d::Corrected(const PoseGraphConstraint& c) const {
  Pose2 z = c.relative;
  if (yaw_rate_bias_enabled()) z.yaw = WrapAngle(z.yaw - bias_ * c.dt_s);
  return z;
}

double PoseGraph2d::AxisError(int k) const {
  const AxisConstraint& c = axis_constraints_[static_cast<size_t>(k)];
  return WrapQuarterTurn(poses_[static_cast<size_t>(c.node)].yaw + c.local_rad -
                         axis_.value_or(0.0));
}

double PoseGraph2d::Residual(int k) const {
  const PoseGraphConstraint& c = constraints_[static_cast<size_t>(k)];
  const Pose2& a = poses_[static_cast<size_t>(c.a)];
  const Pose2& b = poses_[static_cast<size_t>(c.b)];
  const RelativePoseCost cost{Corrected(c), 1 / c.sigma_m, 1 / c.sigma_rad};
  const double pa[3] = {a.x, a.y, a.yaw}, pb[3] = {b.x, b.y, b.yaw};
  double r[3];
  cost(pa, pb, r);
  return std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

PoseGraphSummary PoseGraph2d::Optimize(const PoseGraphOptions& o) {
  PoseGraphSummary out;
  if (poses_.size() < 2 || (constraints_.empty() && !axis_)) {
    out.converged = true;
    return out;
  }
  std::vector<std::array<double, 3>> x(poses_.size());
  for (size_t i = 0; i < poses_.size(); ++i)
    x[i] = {poses_[i].x, poses_[i].y, poses_[i].yaw};
  ceres::Problem problem;
  double bias = bias_;
  const bool with_bias = yaw_rate_bias_enabled();
  for (const PoseGraphConstraint& c : constraints_) {
    if (!c.active) continue;
    const RelativePoseCost relative{c.relative, 1 / c.sigma_m, 1 / c.sigma_rad};
    ceres::LossFunction* loss =
        c.robust ? new ceres::CauchyLoss(o.robust_loss_scale) : nullptr;
    if (with_bias && c.dt_s != 0) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<BiasedRelativePoseCost, 3, 3, 3, 1>(
              new BiasedRelativePoseCost{relative, c.dt_s}),
          loss,
          x[static_cast<size_t>(c.a)].data(),
          x[static_cast<size_t>(c.b)].data(),
          &bias);
    } else {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RelativePoseCost, 3, 3, 3>(
              new RelativePoseCost{relative}),
          loss,
          x[static_cast<size_t>(c.a)].data(),
          x[static_cast<size_t>(c.b)].data());
    }
  }
  if (with_bias && problem.HasParameterBlock(&bias)) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<BiasPriorCost, 1, 1>(
            new BiasPriorCost{1 / bias_prior_sigma_}),
        nullptr,
        &bias);
  }
  double axis = axis_.value_or(0.0);
  for (const AxisConstraint& c : axis_constraints_) {
    if (!c.active) continue;
    auto* cost = new ceres::AutoDiffCostFunction<AxisCost, 1, 3, 1>(
        new AxisCost{c.local_rad, 1 / c.sigma_rad});
    problem.AddResidualBlock(cost,
                             new ceres::CauchyLoss(o.robust_loss_scale),
                             x[static_cast<size_t>(c.node)].data(),
                             &axis);
  }
  if (problem.NumResidualBlocks() == 0) {
    out.converged = true;
    return out;
  }
  if (problem.HasParameterBlock(x[0].data()))
    problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  // One thread: the same result on any machine, and the graph is small.
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (size_t i = 0; i < poses_.size(); ++i) {
    if (std::isfinite(x[i][0]) && std::isfinite(x[i][1]) &&
        std::isfinite(x[i][2]))
      poses_[i] = {x[i][0], x[i][1], WrapAngle(x[i][2])};
  }
  if (axis_ && std::isfinite(axis)) axis_ = WrapQuarterTurn(axis);
  if (with_bias && std::isfinite(bias)) bias_ = bias;
  return out;
}

}  // namespace gist::map
