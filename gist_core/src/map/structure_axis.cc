#include "gist/map/structure_axis.h"

#include <array>
#include <cmath>
#include <numbers>

#include "gist/common/kd_tree_2d.h"
#include "gist/common/option_checks.h"

namespace gist::map {
namespace {

constexpr double kQuarter = std::numbers::pi / 2;
constexpr int kBins = 90;  // 1° bins over a quarter turn
constexpr int kSmoothBins = 2;

}  // namespace

Status StructureAxisOptions::Validate() const {
  const std::string_view p = "structure_axis";
  GIST_RETURN_IF_ERROR(CheckOptionRange(
      p, "neighbour_radius_m", neighbour_radius_m, 0, 5, true));
  GIST_RETURN_IF_ERROR(CheckOptionRange(
      p, "min_neighbours", double(min_neighbours), 3, 1000, false));
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "max_thickness", max_thickness, 0, 1, true));
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "peak_window_deg", peak_window_deg, 0, 45, true));
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "min_lines", double(min_lines), 1, 1e6, false));
  return CheckOptionRange(p, "min_support", min_support, 0, 1, false);
}

double WrapQuarterTurn(double a) {
  return a - kQuarter * std::floor((a + kQuarter / 2) / kQuarter);
}

StructureAxis DominantAxis(const std::vector<Eigen::Vector2f>& points,
                           const StructureAxisOptions& o) {
  StructureAxis out;
  if (std::ssize(points) < o.min_neighbours) return out;
  std::vector<Eigen::Vector2d> p;
  p.reserve(points.size());
  for (const auto& q : points) p.push_back(q.cast<double>());
  const KdTree2d tree(p);
  const double r2 = o.neighbour_radius_m * o.neighbour_radius_m;
  const double max_ratio2 = o.max_thickness * o.max_thickness;
  // Directions modulo a quarter turn, as angles on the circle of period π/2
  // scaled to 2π (4θ), so that a circular mean is a plain vector mean.
  std::vector<double> phase;
  std::vector<int> near;
  for (const Eigen::Vector2d& c : p) {
    near.clear();
    tree.Radius(c, r2, &near);
    if (std::ssize(near) < o.min_neighbours) continue;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i : near) mean += p[static_cast<size_t>(i)];
    mean /= static_cast<double>(near.size());
    double sxx = 0, sxy = 0, syy = 0;
    for (int i : near) {
      const Eigen::Vector2d d = p[static_cast<size_t>(i)] - mean;
      sxx += d.x() * d.x();
      sxy += d.x() * d.y();
      syy += d.y() * d.y();
    }
    // Eigenvalues of [[sxx, sxy], [sxy, syy]] and the major axis' angle.
    const double half_trace = 0.5 * (sxx + syy);
    const double root = std::hypot(0.5 * (sxx - syy), sxy);
    const double major = half_trace + root, minor = half_trace - root;
    if (major <= 0 || minor > max_ratio2 * major) continue;
    const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);
    phase.push_back(4 * theta);
  }
  if (phase.empty()) return out;
  std::array<double, kBins> histogram{};
  for (double a : phase) {
    const double u = WrapQuarterTurn(a / 4) / kQuarter + 0.5;  // [0, 1)
    histogram[static_cast<size_t>(std::min(kBins - 1, int(u * kBins)))] += 1;
  }
  int peak = 0;
  double best = -1;
  for (int b = 0; b < kBins; ++b) {
    double s = 0;
    for (int d = -kSmoothBins; d <= kSmoothBins; ++d)
      s += histogram[static_cast<size_t>((b + d + kBins) % kBins)];
    if (s > best) {
      best = s;
      peak = b;
    }
  }
  const double peak_angle = ((peak + 0.5) / kBins - 0.5) * kQuarter;
  const double window = o.peak_window_deg * std::numbers::pi / 180.0;
  double cx = 0, cy = 0;
  int in_peak = 0;
  for (double a : phase) {
    if (std::abs(WrapQuarterTurn(a / 4 - peak_angle)) > window) continue;
    cx += std::cos(a);
    cy += std::sin(a);
    ++in_peak;
  }
  out.lines = in_peak;
  out.support =
      static_cast<double>(in_peak) / static_cast<double>(phase.size());
  if (in_peak == 0) return out;
  out.angle_rad = WrapQuarterTurn(std::atan2(cy, cx) / 4);
  const double resultant = std::hypot(cx, cy) / in_peak;
  out.spread_rad =
      std::sqrt(std::max(0.0, -2 * std::log(std::max(resultant, 1e-12)))) / 4;
  out.found = in_peak >= o.min_lines && out.support >= o.min_support;
  return out;
}

}  // namespace gist::map
