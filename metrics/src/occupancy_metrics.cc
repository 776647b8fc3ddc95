#include "gist/metrics/occupancy_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace gist::metrics {
namespace {

using map::Cell;

double Ratio(int64_t num, int64_t den) {
  return den == 0 ? std::numeric_limits<double>::quiet_NaN()
                  : static_cast<double>(num) / static_cast<double>(den);
}

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

ClassScore Score(const std::array<std::array<int64_t, 3>, 3>& m, Cell c) {
  const int k = static_cast<int>(c);
  ClassScore s;
  s.true_positive = m[k][k];
  for (int other = 0; other < 3; ++other) {
    if (other == k) continue;
    s.false_positive += m[k][other];
    s.false_negative += m[other][k];
  }
  s.iou = Ratio(s.true_positive,
                s.true_positive + s.false_positive + s.false_negative);
  s.precision = Ratio(s.true_positive, s.true_positive + s.false_positive);
  s.recall = Ratio(s.true_positive, s.true_positive + s.false_negative);
  return s;
}

nlohmann::json ToJson(const ClassScore& s) {
  return {{"iou", Number(s.iou)},
          {"precision", Number(s.precision)},
          {"recall", Number(s.recall)},
          {"true_positive", s.true_positive},
          {"false_positive", s.false_positive},
          {"false_negative", s.false_negative}};
}

}  // namespace

OccupancyScore ScoreOccupancy(const map::OccupancyGrid& built,
                              const map::OccupancyGrid& truth,
                              const OccupancyScoreOptions& options) {
  OccupancyScore out;
  out.options = options;
  out.options.tolerance_cells = std::max(0, options.tolerance_cells);
  out.occupied_tolerant.cells = out.options.tolerance_cells;
  const bool has_truth = truth.width() > 0 && truth.height() > 0;
  const bool has_built = built.width() > 0 && built.height() > 0;
  // The lattice: the truth's cells, extended over the built grid's extent.
  const double res = has_truth ? truth.resolution_m() : built.resolution_m();
  const Eigen::Vector2d origin =
      has_truth ? truth.origin_m() : built.origin_m();
  out.resolution_m = res;
  int c0 = 0, r0 = 0, c1 = has_truth ? truth.width() : 0,
      r1 = has_truth ? truth.height() : 0;
  if (has_built) {
    const Eigen::Vector2d lo = (built.origin_m() - origin) / res;
    const Eigen::Vector2d hi =
        (built.origin_m() +
         built.resolution_m() * Eigen::Vector2d(built.width(), built.height()) -
         origin) /
        res;
    c0 = std::min(c0, static_cast<int>(std::floor(lo.x())));
    r0 = std::min(r0, static_cast<int>(std::floor(lo.y())));
    c1 = std::max(c1, static_cast<int>(std::ceil(hi.x())));
    r1 = std::max(r1, static_cast<int>(std::ceil(hi.y())));
  }
  const int w = c1 - c0, h = r1 - r0;
  if (w <= 0 || h <= 0) {
    out.occupied = Score(out.confusion, Cell::kOccupied);
    out.free = Score(out.confusion, Cell::kFree);
    out.occupied_tolerant.precision = out.occupied_tolerant.recall =
        out.occupied_tolerant.f1 = std::numeric_limits<double>::quiet_NaN();
    out.coverage = std::numeric_limits<double>::quiet_NaN();
    return out;
  }

  // Occupied masks on the lattice for the tolerant scores (row 0 at the
  // bottom, as the grids).
  cv::Mat built_occ(h, w, CV_8UC1, cv::Scalar(0));
  cv::Mat truth_occ(h, w, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const int tc = c + c0, tr = r + r0;
      const Cell t = has_truth && truth.Contains(tc, tr) ? truth.at(tc, tr)
                                                         : Cell::kUnknown;
      Cell b = Cell::kUnknown;
      if (has_built) {
        const Eigen::Vector2d centre =
            origin + res * Eigen::Vector2d(tc + 0.5, tr + 0.5);
        const Eigen::Vector2i bc = built.CellOf(centre);
        if (built.Contains(bc.x(), bc.y())) b = built.at(bc.x(), bc.y());
      }
      ++out.confusion[static_cast<int>(b)][static_cast<int>(t)];
      if (b != Cell::kUnknown && t == Cell::kUnknown) ++out.built_known_off_map;
      built_occ.at<uint8_t>(r, c) = b == Cell::kOccupied ? 255 : 0;
      truth_occ.at<uint8_t>(r, c) = t == Cell::kOccupied ? 255 : 0;
    }
  }
  out.occupied = Score(out.confusion, Cell::kOccupied);
  out.free = Score(out.confusion, Cell::kFree);
  const auto& m = out.confusion;
  const int fr = static_cast<int>(Cell::kFree);
  out.coverage =
      Ratio(m[fr][fr] + m[static_cast<int>(Cell::kOccupied)][fr],
            m[0][fr] + m[fr][fr] + m[static_cast<int>(Cell::kOccupied)][fr]);

  const int k = out.options.tolerance_cells;
  const cv::Mat kernel =
      cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * k + 1, 2 * k + 1));
  cv::Mat built_near, truth_near;
  cv::dilate(built_occ,
             built_near,
             kernel,
             cv::Point(-1, -1),
             1,
             cv::BORDER_CONSTANT,
             cv::Scalar(0));
  cv::dilate(truth_occ,
             truth_near,
             kernel,
             cv::Point(-1, -1),
             1,
             cv::BORDER_CONSTANT,
             cv::Scalar(0));
  const int64_t built_n = cv::countNonZero(built_occ);
  const int64_t truth_n = cv::countNonZero(truth_occ);
  const int64_t built_hit = cv::countNonZero(built_occ & truth_near);
  const int64_t truth_hit = cv::countNonZero(truth_occ & built_near);
  ToleranceScore& t = out.occupied_tolerant;
  t.precision = Ratio(built_hit, built_n);
  t.recall = Ratio(truth_hit, truth_n);
  t.f1 = std::isfinite(t.precision) && std::isfinite(t.recall) &&
                 t.precision + t.recall > 0
             ? 2 * t.precision * t.recall / (t.precision + t.recall)
             : std::numeric_limits<double>::quiet_NaN();
  return out;
}

nlohmann::json ToJson(const OccupancyScore& s) {
  static constexpr const char* kNames[3] = {"unknown", "free", "occupied"};
  nlohmann::json cells = nlohmann::json::object();
  for (int b = 0; b < 3; ++b) {
    nlohmann::json row = nlohmann::json::object();
    for (int t = 0; t < 3; ++t)
      row[std::string("truth_") + kNames[t]] = s.confusion[b][t];
    cells[std::string("built_") + kNames[b]] = std::move(row);
  }
  return {{"resolution_m", s.resolution_m},
          {"occupied", ToJson(s.occupied)},
          {"free", ToJson(s.free)},
          {"occupied_within_tolerance",
           {{"cells", s.occupied_tolerant.cells},
            {"precision", Number(s.occupied_tolerant.precision)},
            {"recall", Number(s.occupied_tolerant.recall)},
            {"f1", Number(s.occupied_tolerant.f1)}}},
          {"coverage", Number(s.coverage)},
          {"built_known_off_map", s.built_known_off_map},
          {"cells", std::move(cells)}};
}

}  // namespace gist::metrics
