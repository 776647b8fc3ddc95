#include "gist/reports/localization_figure.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "gist/common/strings.h"

namespace gist::reports {
namespace {

constexpr int kTargetSidePx = 900;
constexpr int kMarginTopPx = 34;
constexpr int kPanelPx = 250;

const cv::Scalar kMirrored(40, 40, 220);  // red
const cv::Scalar kError(0, 140, 255);     // orange
const cv::Scalar kCorrect(60, 160, 40);   // green

// The drawing conventions of map_figures.cc (cells as k×k squares, title
// band, legend panel right of the map).
class Canvas {
 public:
  explicit Canvas(const map::OccupancyGrid& grid) : grid_(grid) {
    const int side = std::max(grid.width(), grid.height());
    scale_ = std::clamp(kTargetSidePx / std::max(1, side), 1, 8);
    image = cv::Mat(grid.height() * scale_ + kMarginTopPx,
                    grid.width() * scale_ + kPanelPx,
                    CV_8UC3,
                    cv::Scalar(255, 255, 255));
    for (int r = 0; r < grid.height(); ++r) {
      for (int c = 0; c < grid.width(); ++c) {
        const map::Cell cell = grid.at(c, r);
        const cv::Vec3b colour =
            cell == map::Cell::kFree       ? cv::Vec3b(250, 250, 250)
            : cell == map::Cell::kOccupied ? cv::Vec3b(70, 70, 70)
                                           : cv::Vec3b(200, 200, 200);
        const int y0 = (grid.height() - 1 - r) * scale_ + kMarginTopPx;
        for (int dy = 0; dy < scale_; ++dy) {
          auto* line = image.ptr<cv::Vec3b>(y0 + dy) + c * scale_;
          for (int dx = 0; dx < scale_; ++dx) line[dx] = colour;
        }
      }
    }
  }
  cv::Point2d ToPixel(const Eigen::Vector2d& p_m) const {
    const double col = (p_m.x() - grid_.origin_m().x()) / grid_.resolution_m();
    const double row = (p_m.y() - grid_.origin_m().y()) / grid_.resolution_m();
    return {col * scale_, (grid_.height() - row) * scale_ + kMarginTopPx};
  }
  // An arrow-head triangle at p pointing along heading (image y is down).
  void Arrow(const Eigen::Vector2d& p_m,
             double heading,
             const cv::Scalar& colour,
             bool filled) {
    const double len = std::max(9.0, 0.6 / grid_.resolution_m() * scale_);
    const cv::Point2d c = ToPixel(p_m);
    const cv::Point2d f(std::cos(heading), -std::sin(heading));
    const cv::Point2d l(-f.y, f.x);
    std::vector<cv::Point> tri = {c + f * len * 0.6,
                                  c - f * len * 0.4 + l * len * 0.35,
                                  c - f * len * 0.4 - l * len * 0.35};
    if (filled) {
      cv::fillConvexPoly(image, tri, colour, cv::LINE_AA);
    } else {
      cv::fillConvexPoly(image, tri, cv::Scalar(255, 255, 255), cv::LINE_AA);
      cv::polylines(image, tri, true, colour, 2, cv::LINE_AA);
    }
  }
  void Text(const std::string& s, cv::Point at, double size) {
    cv::putText(image,
                s,
                at,
                cv::FONT_HERSHEY_SIMPLEX,
                size,
                cv::Scalar(20, 20, 20),
                1,
                cv::LINE_AA);
  }
  int map_width_px() const { return grid_.width() * scale_; }
  cv::Mat image;

 private:
  const map::OccupancyGrid& grid_;
  int scale_ = 1;
};

}  // namespace

cv::Mat DrawLocalizationFigure(const map::OccupancyGrid& grid,
                               const std::vector<PoseArrowPair>& pairs,
                               const std::string& title) {
  Canvas canvas(grid);
  int mirrored = 0, errors = 0, correct = 0;
  // Correct frames first, mirrored confusions last (on top).
  for (int pass = 0; pass < 3; ++pass) {
    for (const PoseArrowPair& p : pairs) {
      const int kind = p.mirrored ? 2 : p.error ? 1 : 0;
      if (kind != pass) continue;
      const cv::Scalar colour = kind == 2   ? kMirrored
                                : kind == 1 ? kError
                                            : kCorrect;
      (kind == 2 ? mirrored : kind == 1 ? errors : correct)++;
      cv::line(canvas.image,
               canvas.ToPixel(p.true_m),
               canvas.ToPixel(p.predicted_m),
               colour,
               1,
               cv::LINE_AA);
      canvas.Arrow(p.true_m, p.true_heading_rad, colour, true);
      canvas.Arrow(p.predicted_m, p.predicted_heading_rad, colour, false);
    }
  }
  canvas.Text(title, {8, 23}, 0.6);
  const int x0 = canvas.map_width_px() + 12;
  int y = kMarginTopPx + 16;
  auto row = [&](const cv::Scalar& colour, const std::string& text) {
    cv::circle(
        canvas.image, {x0 + 6, y - 4}, 5, colour, cv::FILLED, cv::LINE_AA);
    canvas.Text(text, {x0 + 18, y}, 0.45);
    y += 20;
  };
  canvas.Text("solid: true pose", {x0, y}, 0.45);
  y += 20;
  canvas.Text("hollow: top-1 prediction", {x0, y}, 0.45);
  y += 26;
  row(kCorrect, StrFormat("top-1 within threshold: %d", correct));
  row(kError, StrFormat("other top-1 errors: %d", errors));
  row(kMirrored, StrFormat("mirrored views: %d", mirrored));
  return canvas.image;
}

}  // namespace gist::reports
