// The dominant direction of a floor-plane scan's straight structure, modulo
// a right angle: the heading a rectilinear floor plan (shelf rows, walls,
// gondola ends) gives every scan that sees enough of it. Pose refinement
// uses it as an absolute heading observation ("Manhattan world", as in
// Coughlan & Yuille 1999 and the structural-regularity SLAM systems after
// them): the yaw drift of the odometry cannot pile up where the scans see
// the store's axes.
//
//   StructureAxis a = DominantAxis(scan_points, StructureAxisOptions{});
//   if (a.found) heading_of_structure = node_yaw + a.angle_rad;  // mod π/2
//
// Method: every point with enough neighbours within neighbour_radius_m gets
// the principal direction of their covariance, kept when the neighbourhood
// is a thin line (minor/major standard deviation ≤ max_thickness). The
// kept directions, modulo π/2, vote in a histogram of 1° bins smoothed over
// ±2 bins; the estimate is the circular mean (period π/2) of the directions
// within ±peak_window_deg of the histogram's peak, and is found when those
// are at least min_lines points and min_support of all kept directions.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "gist/common/status.h"

namespace gist::map {

struct StructureAxisOptions {
  // Neighbourhood of a point's line fit. Range (0, 5] m.
  double neighbour_radius_m = 0.25;
  // Points in a neighbourhood (the point included) for a line fit. Range
  // [3, 1000].
  int min_neighbours = 6;
  // A neighbourhood is a line when its minor standard deviation is at most
  // this fraction of its major one. Range (0, 1].
  double max_thickness = 0.15;
  // Half-width of the peak whose directions are averaged. Range (0, 45]°.
  double peak_window_deg = 3.0;
  // Found only with at least min_lines line points in the peak and the
  // peak holding at least min_support of all line points. Ranges
  // [1, 10⁶], [0, 1].
  int min_lines = 20;
  double min_support = 0.6;

  Status Validate() const;
};

struct StructureAxis {
  bool found = false;
  // The structure's direction in the scan's frame, in [−π/4, π/4).
  double angle_rad = 0;
  // Line points in the peak, and their fraction of all line points.
  int lines = 0;
  double support = 0;
  // Circular standard deviation (period π/2) of the peak's directions, rad.
  double spread_rad = 0;
};

// Deterministic: the same points in the same order give the same result.
StructureAxis DominantAxis(const std::vector<Eigen::Vector2f>& points,
                           const StructureAxisOptions& options);

// a wrapped to [−π/4, π/4): the difference of two structure directions.
double WrapQuarterTurn(double a);

}  // namespace gist::map
