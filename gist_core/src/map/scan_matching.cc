#include "gist/map/scan_matching.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace gist::map {
namespace {

// Fields larger than this many cells (256 MB of floats) are refused (an
// empty field): a submap is a few tens of metres across.
constexpr int64_t kMaxFieldCells = int64_t{1} << 26;

// The refinement's cost: per point, 1 − field(pose · p), bicubic, scaled
// by 1/√n so that the cost is the mean; and the pulls toward the start.
class FieldCost {
 public:
  FieldCost(const LikelihoodField& field,
            const std::vector<Eigen::Vector2f>& points,
            const Pose2& start,
            const ScanMatchOptions& o)
      : field_(field),
        points_(points),
        start_(start),
        options_(o),
        grid_(field.values().data(), 0, field.height(), 0, field.width()),
        interpolator_(grid_) {}

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    using std::cos;
    using std::sin;
    const T c = cos(pose[2]), s = sin(pose[2]);
    const double inv_res = 1.0 / field_.resolution_m();
    const double scale = 1.0 / std::sqrt(static_cast<double>(points_.size()));
    for (size_t i = 0; i < points_.size(); ++i) {
      const double px = points_[i].x(), py = points_[i].y();
      const T x = c * px - s * py + pose[0];
      const T y = s * px + c * py + pose[1];
      // Cell (i, j)'s value sits at its centre.
      const T col = (x - field_.origin_m().x()) * inv_res - 0.5;
      const T row = (y - field_.origin_m().y()) * inv_res - 0.5;
      T v;
      interpolator_.Evaluate(row, col, &v);
      residual[i] = scale * (1.0 - v);
    }
    const size_t n = points_.size();
    residual[n] = options_.translation_weight * (pose[0] - start_.x);
    residual[n + 1] = options_.translation_weight * (pose[1] - start_.y);
    residual[n + 2] = options_.rotation_weight * (pose[2] - start_.yaw);
    return true;
  }

 private:
  const LikelihoodField& field_;
  const std::vector<Eigen::Vector2f>& points_;
  Pose2 start_;
  ScanMatchOptions options_;
  ceres::Grid2D<float, 1> grid_;
  ceres::BiCubicInterpolator<ceres::Grid2D<float, 1>> interpolator_;
};

Pose2 Refine(const LikelihoodField& field,
             const std::vector<Eigen::Vector2f>& points,
             const Pose2& start,
             const ScanMatchOptions& o) {
  double pose[3] = {start.x, start.y, start.yaw};
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  auto* cost = new ceres::AutoDiffCostFunction<FieldCost, ceres::DYNAMIC, 3>(
      new FieldCost(field, points, start, o),
      static_cast<int>(points.size()) + 3);
  problem.AddResidualBlock(cost, nullptr, pose);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!std::isfinite(pose[0]) || !std::isfinite(pose[1]) ||
      !std::isfinite(pose[2]))
    return start;
  return {pose[0], pose[1], WrapAngle(pose[2])};
}

double AngularStep(const std::vector<Eigen::Vector2f>& points,
                   double resolution,
                   const ScanMatchOptions& o) {
  if (o.angular_step_rad > 0) return o.angular_step_rad;
  double r = 0;
  for (const auto& p : points) r = std::max(r, static_cast<double>(p.norm()));
  r = std::max(r, 2 * resolution);
  // The step that moves the farthest point by one cell (Olson 2009).
  return std::acos(1 - resolution * resolution / (2 * r * r));
}

// The rotated points' cells at zero translation offset, per angle.
struct RotatedScans {
  std::vector<double> angles;  // absolute yaw
  std::vector<std::vector<Eigen::Vector2i>> cells;
};

RotatedScans Rotate(const LikelihoodField& field,
                    const std::vector<Eigen::Vector2f>& points,
                    const Pose2& prediction,
                    const CorrelativeWindow& window,
                    double step) {
  RotatedScans out;
  const int n = std::max(
      0, static_cast<int>(std::ceil(window.angular_rad / step - 1e-9)));
  const double inv_res = 1.0 / field.resolution_m();
  for (int k = -n; k <= n; ++k) {
    const double yaw = prediction.yaw + k * step;
    const Pose2 p{prediction.x, prediction.y, yaw};
    std::vector<Eigen::Vector2i> cells;
    cells.reserve(points.size());
    for (const auto& q : points) {
      const Eigen::Vector2d m = p * q.cast<double>();
      cells.emplace_back(static_cast<int>(std::floor(
                             (m.x() - field.origin_m().x()) * inv_res)),
                         static_cast<int>(std::floor(
                             (m.y() - field.origin_m().y()) * inv_res)));
    }
    out.angles.push_back(yaw);
    out.cells.push_back(std::move(cells));
  }
  return out;
}

// A grid of maxima over 2^h × 2^h blocks of the field, indexed with a
// border of `pad` cells on every side.
struct MaxGrid {
  int pad = 0, width = 0, height = 0;  // width/height include the border
  std::vector<float> values;
  float At(int cx, int cy) const {
    const int x = cx + pad, y = cy + pad;
    if (x < 0 || y < 0 || x >= width || y >= height) return 0.f;
    return values[static_cast<size_t>(y) * width + x];
  }
};

// Level h's value at (x, y) is the maximum of the field over
// [x, x + 2^h) × [y, y + 2^h).
std::vector<MaxGrid> BuildMaxGrids(const LikelihoodField& field, int levels) {
  const int pad = 1 << levels;
  std::vector<MaxGrid> grids(static_cast<size_t>(levels) + 1);
  for (MaxGrid& g : grids) {
    g.pad = pad;
    g.width = field.width() + 2 * pad;
    g.height = field.height() + 2 * pad;
    g.values.assign(static_cast<size_t>(g.width) * g.height, 0.f);
  }
  MaxGrid& g0 = grids[0];
  for (int y = 0; y < field.height(); ++y)
    for (int x = 0; x < field.width(); ++x)
      g0.values[static_cast<size_t>(y + pad) * g0.width + x + pad] =
          field.At(x, y);
  for (int h = 1; h <= levels; ++h) {
    const MaxGrid& prev = grids[static_cast<size_t>(h) - 1];
    MaxGrid& g = grids[static_cast<size_t>(h)];
    // In padded indices: the maximum of prev at (x, y), (x + s, y),
    // (x, y + s), (x + s, y + s); beyond the array everything is 0.
    const int s = 1 << (h - 1);
    const int w = g.width;
    for (int y = 0; y < g.height; ++y) {
      const float* r0 = prev.values.data() + static_cast<size_t>(y) * w;
      const float* r1 =
          y + s < g.height ? r0 + static_cast<size_t>(s) * w : nullptr;
      float* out = g.values.data() + static_cast<size_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        const bool right = x + s < w;
        float v = r0[x];
        if (right) v = std::max(v, r0[x + s]);
        if (r1 != nullptr) {
          v = std::max(v, r1[x]);
          if (right) v = std::max(v, r1[x + s]);
        }
        out[x] = v;
      }
    }
  }
  return grids;
}

struct Candidate {
  int angle = 0, dx = 0, dy = 0;
  float score = 0;
};

template <typename Lookup>
float MeanAt(const std::vector<Eigen::Vector2i>& cells,
             int dx,
             int dy,
             const Lookup& at) {
  float sum = 0;
  for (const auto& c : cells) sum += at(c.x() + dx, c.y() + dy);
  return cells.empty() ? 0.f : sum / static_cast<float>(cells.size());
}

class BranchAndBound {
 public:
  BranchAndBound(const RotatedScans& scans,
                 const std::vector<MaxGrid>& grids,
                 int window_cells)
      : scans_(scans), grids_(grids), w_(window_cells) {}

  // Best leaf whose score exceeds `floor`, skipping leaves (and whole boxes)
  // for which excluded(angle, dx, dy) holds; score −1 when none.
  template <typename Excluded, typename BoxExcluded>
  Candidate Run(float floor,
                const Excluded& excluded,
                const BoxExcluded& box_excluded,
                int* scored) {
    const int top = static_cast<int>(grids_.size()) - 1;
    std::vector<Candidate> roots;
    const int size = 1 << top;
    for (int a = 0; a < static_cast<int>(scans_.cells.size()); ++a)
      for (int dy = -w_; dy <= w_; dy += size)
        for (int dx = -w_; dx <= w_; dx += size)
          roots.push_back({a, dx, dy, 0.f});
    Candidate best{0, 0, 0, -1.f};
    Score(roots, top, scored);
    Descend(roots, top, floor, excluded, box_excluded, scored, &best);
    return best;
  }

 private:
  void Score(std::vector<Candidate>& cs, int level, int* scored) const {
    const MaxGrid& g = grids_[static_cast<size_t>(level)];
    for (Candidate& c : cs) {
      c.score = MeanAt(scans_.cells[static_cast<size_t>(c.angle)],
                       c.dx,
                       c.dy,
                       [&](int x, int y) { return g.At(x, y); });
    }
    *scored += static_cast<int>(cs.size());
    // Highest first; ties in a fixed order (deterministic).
    std::sort(cs.begin(), cs.end(), [](const Candidate& a, const Candidate& b) {
      if (a.score != b.score) return a.score > b.score;
      if (a.angle != b.angle) return a.angle < b.angle;
      if (a.dy != b.dy) return a.dy < b.dy;
      return a.dx < b.dx;
    });
  }

  template <typename Excluded, typename BoxExcluded>
  void Descend(std::vector<Candidate>& cs,
               int level,
               float floor,
               const Excluded& excluded,
               const BoxExcluded& box_excluded,
               int* scored,
               Candidate* best) const {
    for (const Candidate& c : cs) {
      if (c.score <= std::max(floor, best->score)) break;
      if (level == 0) {
        if (!excluded(c.angle, c.dx, c.dy)) *best = c;
        continue;
      }
      const int s = 1 << (level - 1);
      std::vector<Candidate> children;
      for (int oy : {0, s}) {
        for (int ox : {0, s}) {
          const int dx = c.dx + ox, dy = c.dy + oy;
          if (dx > w_ || dy > w_) continue;
          if (box_excluded(c.angle, dx, dy, s)) continue;
          children.push_back({c.angle, dx, dy, 0.f});
        }
      }
      Score(children, level - 1, scored);
      Descend(children, level - 1, floor, excluded, box_excluded, scored, best);
    }
  }

  const RotatedScans& scans_;
  const std::vector<MaxGrid>& grids_;
  int w_;
};

// The search's best candidate as a pose, refined when asked, and kept at
// the cell-centred pose when the refinement scores lower there.
void FinishMatch(const LikelihoodField& field,
                 const std::vector<Eigen::Vector2f>& points_local,
                 const Pose2& prediction,
                 const RotatedScans& scans,
                 const Candidate& best,
                 const ScanMatchOptions& o,
                 ScanMatch* m) {
  const double res = field.resolution_m();
  m->search_score = best.score;
  const Pose2 cell{prediction.x + best.dx * res,
                   prediction.y + best.dy * res,
                   WrapAngle(scans.angles[static_cast<size_t>(best.angle)])};
  m->pose = o.refine ? Refine(field, points_local, cell, o) : cell;
  m->score = field.Score(points_local, m->pose);
  if (m->score < m->search_score) {
    m->pose = cell;
    m->score = m->search_score;
  }
}

}  // namespace

Eigen::Vector2d Pose2::operator*(const Eigen::Vector2d& p) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y};
}

Pose2 Pose2::operator*(const Pose2& b) const {
  const Eigen::Vector2d t = *this * b.translation();
  return {t.x(), t.y(), WrapAngle(yaw + b.yaw)};
}

Pose2 Pose2::Inverse() const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {-(c * x + s * y), -(-s * x + c * y), WrapAngle(-yaw)};
}

double WrapAngle(double a) {
  constexpr double kPi = std::numbers::pi;
  a = std::fmod(a + kPi, 2 * kPi);
  if (a <= 0) a += 2 * kPi;
  return a - kPi;
}

LikelihoodField LikelihoodField::Build(
    const std::vector<Eigen::Vector2f>& points_map,
    const LikelihoodFieldOptions& o) {
  LikelihoodField f;
  f.resolution_ = o.resolution_m;
  if (points_map.empty()) return f;
  Eigen::Vector2f lo = points_map.front(), hi = points_map.front();
  for (const auto& p : points_map) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double res = o.resolution_m;
  f.origin_ = {std::floor((lo.x() - o.margin_m) / res) * res,
               std::floor((lo.y() - o.margin_m) / res) * res};
  const int64_t w = static_cast<int64_t>(std::ceil(
                        (hi.x() + o.margin_m - f.origin_.x()) / res)) +
                    1;
  const int64_t h = static_cast<int64_t>(std::ceil(
                        (hi.y() + o.margin_m - f.origin_.y()) / res)) +
                    1;
  if (w * h > kMaxFieldCells) return LikelihoodField{};
  f.width_ = static_cast<int>(w);
  f.height_ = static_cast<int>(h);
  // Distance to the nearest point: 0 pixels are points.
  cv::Mat free(f.height_, f.width_, CV_8UC1, cv::Scalar(255));
  for (const auto& p : points_map) {
    const int cx = static_cast<int>((p.x() - f.origin_.x()) / res);
    const int cy = static_cast<int>((p.y() - f.origin_.y()) / res);
    if (cx >= 0 && cy >= 0 && cx < f.width_ && cy < f.height_)
      free.at<uint8_t>(cy, cx) = 0;
  }
  cv::Mat dist;
  cv::distanceTransform(free, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  f.values_.resize(static_cast<size_t>(w * h));
  const double k = -res * res / (2 * o.sigma_m * o.sigma_m);
  for (int y = 0; y < f.height_; ++y) {
    const float* d = dist.ptr<float>(y);
    for (int x = 0; x < f.width_; ++x) {
      f.values_[static_cast<size_t>(y) * f.width_ + x] =
          static_cast<float>(std::exp(k * d[x] * d[x]));
    }
  }
  return f;
}

double LikelihoodField::Score(const std::vector<Eigen::Vector2f>& points_local,
                              const Pose2& pose) const {
  if (points_local.empty()) return 0;
  double sum = 0;
  for (const auto& q : points_local) sum += ValueAt(pose * q.cast<double>());
  return sum / static_cast<double>(points_local.size());
}

double LikelihoodField::HitFraction(
    const std::vector<Eigen::Vector2f>& points_local,
    const Pose2& pose,
    double threshold) const {
  if (points_local.empty()) return 0;
  int hits = 0;
  for (const auto& q : points_local)
    hits += ValueAt(pose * q.cast<double>()) >= threshold;
  return static_cast<double>(hits) / static_cast<double>(points_local.size());
}

ScanMatch MatchScan(const LikelihoodField& field,
                    const std::vector<Eigen::Vector2f>& points_local,
                    const Pose2& prediction,
                    const CorrelativeWindow& window,
                    const ScanMatchOptions& o) {
  ScanMatch m;
  m.pose = prediction;
  if (field.empty() || points_local.empty()) return m;
  const double res = field.resolution_m();
  const RotatedScans scans = Rotate(field,
                                    points_local,
                                    prediction,
                                    window,
                                    AngularStep(points_local, res, o));
  const int w = static_cast<int>(std::ceil(window.linear_m / res - 1e-9));
  Candidate best{0, 0, 0, -1.f};
  for (int a = 0; a < static_cast<int>(scans.cells.size()); ++a) {
    for (int dy = -w; dy <= w; ++dy) {
      for (int dx = -w; dx <= w; ++dx) {
        const float s = MeanAt(
            scans.cells[static_cast<size_t>(a)], dx, dy, [&](int x, int y) {
              return field.At(x, y);
            });
        ++m.candidates;
        if (s > best.score) best = {a, dx, dy, s};
      }
    }
  }
  FinishMatch(field, points_local, prediction, scans, best, o, &m);
  return m;
}

ScanMatch SearchScan(const LikelihoodField& field,
                     const std::vector<Eigen::Vector2f>& points_local,
                     const Pose2& prediction,
                     const CorrelativeWindow& window,
                     const ScanMatchOptions& o) {
  ScanMatch m;
  m.pose = prediction;
  if (field.empty() || points_local.empty()) return m;
  const double res = field.resolution_m();
  const double step = AngularStep(points_local, res, o);
  const RotatedScans scans =
      Rotate(field, points_local, prediction, window, step);
  const int w = static_cast<int>(std::ceil(window.linear_m / res - 1e-9));
  int levels = 0;
  while ((1 << levels) < 2 * w + 1 && levels < 7) ++levels;
  const std::vector<MaxGrid> grids = BuildMaxGrids(field, levels);
  BranchAndBound bnb(scans, grids, w);
  const Candidate best = bnb.Run(
      0.f,
      [](int, int, int) { return false; },
      [](int, int, int, int) { return false; },
      &m.candidates);
  if (best.score < 0) return m;
  // The runner-up: the best leaf outside the exclusion neighbourhood.
  const int e = static_cast<int>(std::floor(o.exclusion_m / res));
  const int ea = static_cast<int>(std::floor(o.exclusion_rad / step));
  auto near_angle = [&](int a) { return std::abs(a - best.angle) <= ea; };
  const Candidate second = bnb.Run(
      0.f,
      [&](int a, int dx, int dy) {
        return near_angle(a) && std::abs(dx - best.dx) <= e &&
               std::abs(dy - best.dy) <= e;
      },
      [&](int a, int dx, int dy, int size) {
        return near_angle(a) && dx >= best.dx - e &&
               dx + size - 1 <= best.dx + e && dy >= best.dy - e &&
               dy + size - 1 <= best.dy + e;
      },
      &m.candidates);
  m.runner_up = std::max(0.f, second.score);
  FinishMatch(field, points_local, prediction, scans, best, o, &m);
  return m;
}

std::vector<Eigen::Vector2f> VoxelFilter(
    const std::vector<Eigen::Vector2f>& points, double resolution_m) {
  std::vector<std::pair<uint64_t, uint32_t>> keys;
  keys.reserve(points.size());
  for (uint32_t i = 0; i < points.size(); ++i) {
    const auto cx =
        static_cast<int64_t>(std::floor(points[i].x() / resolution_m));
    const auto cy =
        static_cast<int64_t>(std::floor(points[i].y() / resolution_m));
    const uint64_t key = (static_cast<uint64_t>(cx + (1 << 30)) << 32) |
                         static_cast<uint64_t>(cy + (1 << 30));
    keys.emplace_back(key, i);
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> keep;
  for (size_t i = 0; i < keys.size(); ++i)
    if (i == 0 || keys[i].first != keys[i - 1].first)
      keep.push_back(keys[i].second);
  std::sort(keep.begin(), keep.end());
  std::vector<Eigen::Vector2f> out;
  out.reserve(keep.size());
  for (uint32_t i : keep) out.push_back(points[i]);
  return out;
}

}  // namespace gist::map
