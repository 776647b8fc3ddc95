// Floor-plane scan matching, the building block of pose refinement
// (pose_refinement.h): 2-D point sets (a depth frame's obstacle slice
// projected on the floor) are aligned to a likelihood field built from
// other point sets, as Cartographer's and slam_toolbox's scan matchers do.
//
//   LikelihoodField field = LikelihoodField::Build(submap_points_map, {});
//   CorrelativeWindow w{.linear_m = 0.15, .angular_rad = 0.035};
//   ScanMatch m = MatchScan(field, scan_points_local, predicted, w, {});
//   if (m.score > 0.5) pose = m.pose;
//
// Poses are SE(2) on the floor, map frame (x, y, yaw about +z of the floor
// = world +y). A scan is in its pose's local frame: p_map = pose · p_local.
//
// Search (MatchScan): an exhaustive correlative search over (x, y, yaw) in
// a small window around the prediction, on the field's cells, then a
// continuous refinement (Ceres Solver, bicubic interpolation of the field,
// Levenberg–Marquardt) of the best candidate. SearchScan adds branch and
// bound over precomputed max-grids (Olson's multi-resolution search, as
// Cartographer's fast correlative matcher) for the wide windows of loop
// closure, and reports the best score outside a neighbourhood of the best,
// so that a caller can reject ambiguous matches (repetitive aisles).
//
// The score of a pose is the mean field value over the scan's points, in
// [0, 1]: 1 when every point lies on a point of the field.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace gist::map {

struct Pose2 {
  double x = 0, y = 0, yaw = 0;

  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const;
  Pose2 operator*(const Pose2& b) const;
  Pose2 Inverse() const;
  Eigen::Vector2d translation() const { return {x, y}; }
};

// Wraps an angle to (−π, π].
double WrapAngle(double a);

struct LikelihoodFieldOptions {
  // Cell size of the field. Range [0.01, 0.5].
  double resolution_m = 0.05;
  // Standard deviation of the Gaussian that spreads each point: the field at
  // distance d from the nearest point is exp(−d²/2σ²). About the scan
  // noise plus the cell size. Range (0, 1].
  double sigma_m = 0.06;
  // Cells kept around the points' bounding box. Range [0, 10].
  double margin_m = 1.0;
};

// A 2-D grid of exp(−d²/2σ²), d the distance from the cell centre to the
// nearest input point, in the map frame.
class LikelihoodField {
 public:
  static LikelihoodField Build(const std::vector<Eigen::Vector2f>& points_map,
                               const LikelihoodFieldOptions& options);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_; }
  const Eigen::Vector2d& origin_m() const { return origin_; }
  bool empty() const { return values_.empty(); }
  // Value of cell (cx, cy); 0 outside.
  float At(int cx, int cy) const {
    if (cx < 0 || cy < 0 || cx >= width_ || cy >= height_) return 0.f;
    return values_[static_cast<size_t>(cy) * width_ + cx];
  }
  const std::vector<float>& values() const { return values_; }
  // Value of the cell holding the map point p_m (metres); 0 outside.
  float ValueAt(const Eigen::Vector2d& p_m) const {
    return At(
        static_cast<int>(std::floor((p_m.x() - origin_.x()) / resolution_)),
        static_cast<int>(std::floor((p_m.y() - origin_.y()) / resolution_)));
  }
  // Mean field value of the points under `pose` (nearest cell).
  double Score(const std::vector<Eigen::Vector2f>& points_local,
               const Pose2& pose) const;
  // Fraction of the points whose nearest cell has a value ≥ threshold.
  double HitFraction(const std::vector<Eigen::Vector2f>& points_local,
                     const Pose2& pose,
                     double threshold) const;

 private:
  int width_ = 0, height_ = 0;
  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // corner of cell (0, 0)
  std::vector<float> values_;                         // row-major
};

// The search window around a prediction: translations within ±linear_m in x
// and y, rotations within ±angular_rad.
struct CorrelativeWindow {
  double linear_m = 0.15;
  double angular_rad = 0.035;
};

struct ScanMatchOptions {
  // Angular step of the correlative search; 0 picks the step that moves the
  // farthest point by about one cell. Range [0, 0.2] rad.
  double angular_step_rad = 0;
  // Continuous refinement after the search (Ceres, bicubic field).
  bool refine = true;
  // Weights of the refinement's pull toward the search's best pose, per
  // point, in units of field value per metre / per radian: they keep a
  // degenerate scan (a straight wall) from sliding along it. Range [0, 100].
  double translation_weight = 1.0;
  double rotation_weight = 1.0;
  int max_iterations = 20;
  // SearchScan only: the runner-up is the best pose at least this far from
  // the best in translation, or this far in rotation.
  double exclusion_m = 0.5;
  double exclusion_rad = 0.087;
};

struct ScanMatch {
  Pose2 pose;               // best pose (refined when options.refine)
  double score = 0;         // mean field value at `pose`
  double search_score = 0;  // best score of the discrete search
  // SearchScan: the best discrete score outside the exclusion; 0 when the
  // window holds no pose outside it (callers make the window wider than the
  // exclusion: pose refinement's closures do).
  double runner_up = 0;
  int candidates = 0;  // poses scored by the search
};

// Exhaustive search of the window on the field's grid, then refinement.
// `points_local` should be a few hundred to a few thousand points.
ScanMatch MatchScan(const LikelihoodField& field,
                    const std::vector<Eigen::Vector2f>& points_local,
                    const Pose2& prediction,
                    const CorrelativeWindow& window,
                    const ScanMatchOptions& options);

// Branch-and-bound search of a wide window (its best score equals the
// exhaustive search's on the same grid; on ties the pose may differ), the
// runner-up outside the exclusion neighbourhood (poses more than
// exclusion_m away in x or y, or exclusion_rad in yaw, counted in whole
// cells and angular steps), then refinement of the best.
ScanMatch SearchScan(const LikelihoodField& field,
                     const std::vector<Eigen::Vector2f>& points_local,
                     const Pose2& prediction,
                     const CorrelativeWindow& window,
                     const ScanMatchOptions& options);

// Points thinned to one per cell of `resolution_m` (the first of each cell,
// in input order: deterministic).
std::vector<Eigen::Vector2f> VoxelFilter(
    const std::vector<Eigen::Vector2f>& points, double resolution_m);

}  // namespace gist::map
