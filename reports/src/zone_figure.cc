#include "gist/reports/zone_figure.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "gist/common/strings.h"

namespace gist::reports {
namespace {

// Layout as map_figures.cc's Canvas (copied, not shared: that file is owned
// elsewhere); the legend panel is wider for zone names with areas.
constexpr int kTargetSidePx = 900;
constexpr int kMarginTopPx = 34;
constexpr int kPanelPx = 320;
constexpr double kZoneAlpha = 0.55;

const cv::Vec3b kFree(250, 250, 250);
const cv::Vec3b kOccupied(45, 45, 45);
const cv::Vec3b kUnknown(190, 190, 190);
const cv::Scalar kText(20, 20, 20);

class Canvas {
 public:
  explicit Canvas(const map::OccupancyGrid& grid) : grid_(grid) {
    const int side = std::max(grid.width(), grid.height());
    scale_ = std::clamp(kTargetSidePx / std::max(1, side), 1, 8);
    image = cv::Mat(std::max(grid.height() * scale_ + kMarginTopPx, 420),
                    grid.width() * scale_ + kPanelPx,
                    CV_8UC3,
                    cv::Scalar(255, 255, 255));
  }

  cv::Point ToPixel(const Eigen::Vector2d& p_m) const {
    const double col = (p_m.x() - grid_.origin_m().x()) / grid_.resolution_m();
    const double row = (p_m.y() - grid_.origin_m().y()) / grid_.resolution_m();
    return cv::Point(static_cast<int>(std::lround(col * scale_)),
                     static_cast<int>(std::lround(
                         (grid_.height() - row) * scale_ + kMarginTopPx)));
  }

  void FillCell(int col, int row, const cv::Vec3b& colour) {
    const int y0 = (grid_.height() - 1 - row) * scale_ + kMarginTopPx;
    for (int dy = 0; dy < scale_; ++dy) {
      auto* line = image.ptr<cv::Vec3b>(y0 + dy) + col * scale_;
      for (int dx = 0; dx < scale_; ++dx) line[dx] = colour;
    }
  }

  void Title(const std::string& text) {
    cv::putText(image,
                text,
                {8, 23},
                cv::FONT_HERSHEY_SIMPLEX,
                0.6,
                kText,
                1,
                cv::LINE_AA);
  }

  // A 1 m or 5 m bar in the lower-left corner of the map.
  void ScaleBar() {
    const double width_m = grid_.width() * grid_.resolution_m();
    const double bar_m = width_m > 12 ? 5.0 : 1.0;
    const int len =
        static_cast<int>(std::lround(bar_m / grid_.resolution_m() * scale_));
    const int y = grid_.height() * scale_ + kMarginTopPx - 14;
    const cv::Point a(12, y), b(12 + len, y);
    cv::rectangle(image,
                  a + cv::Point(-4, -18),
                  b + cv::Point(40, 6),
                  cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::line(image, a, b, cv::Scalar(0, 0, 0), 3);
    cv::putText(image,
                StrFormat("%.0f m", bar_m),
                b + cv::Point(4, 4),
                cv::FONT_HERSHEY_SIMPLEX,
                0.45,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
  }

  int panel_x() const { return grid_.width() * scale_ + 12; }
  int scale() const { return scale_; }
  cv::Mat image;

 private:
  const map::OccupancyGrid& grid_;
  int scale_ = 1;
};

cv::Vec3b Blend(const cv::Scalar& zone, const cv::Vec3b& under) {
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    out[c] = cv::saturate_cast<uint8_t>(kZoneAlpha * zone[c] +
                                        (1 - kZoneAlpha) * under[c]);
  }
  return out;
}

void Diamond(cv::Mat& image, cv::Point at, int r, const cv::Scalar& fill) {
  const std::vector<cv::Point> pts = {at + cv::Point(0, -r),
                                      at + cv::Point(r, 0),
                                      at + cv::Point(0, r),
                                      at + cv::Point(-r, 0)};
  cv::fillConvexPoly(image, pts, fill, cv::LINE_AA);
  cv::polylines(image, pts, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

// "text" then a raised small "2" (Hershey fonts have no superscripts).
void TextWithSquare(cv::Mat& image, const std::string& text, cv::Point at) {
  int baseline = 0;
  const cv::Size size =
      cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
  cv::putText(
      image, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
  cv::putText(image,
              "2",
              at + cv::Point(size.width + 1, -6),
              cv::FONT_HERSHEY_SIMPLEX,
              0.3,
              kText,
              1,
              cv::LINE_AA);
}

// The longest prefix of `text` (with "...") that fits `width_px`.
std::string Fit(const std::string& text, int width_px) {
  auto width = [](const std::string& s) {
    int baseline = 0;
    return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline)
        .width;
  };
  if (width(text) <= width_px) return text;
  std::string s = text;
  while (!s.empty() && width(s + "...") > width_px) s.pop_back();
  return s + "...";
}

}  // namespace

cv::Scalar ZonePaletteColour(int index) {
  const double hue =
      std::fmod(std::max(0, index) * 0.618033988749895, 1.0) * 180.0;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 190, index % 2 == 0 ? 225 : 170));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]),
          static_cast<double>(c[1]),
          static_cast<double>(c[2])};
}

cv::Mat DrawZoneFigure(const map::OccupancyGrid& grid,
                       const semantic::ZoneMap& zones,
                       const std::vector<std::string>& zone_names,
                       const std::vector<cv::Scalar>& zone_colours,
                       const std::vector<Eigen::Vector2d>& product_points,
                       const std::string& title) {
  Canvas canvas(grid);
  const int nz = static_cast<int>(zones.zone_ids.size());
  std::vector<cv::Scalar> colour(static_cast<size_t>(nz));
  std::vector<std::string> name(static_cast<size_t>(nz));
  for (int z = 0; z < nz; ++z) {
    const bool given = z < static_cast<int>(zone_colours.size()) &&
                       zone_colours[z][0] >= 0 && zone_colours[z][1] >= 0 &&
                       zone_colours[z][2] >= 0;
    colour[z] = given ? zone_colours[z] : ZonePaletteColour(z);
    name[z] = z < static_cast<int>(zone_names.size()) && !zone_names[z].empty()
                  ? zone_names[z]
                  : zones.zone_ids[z];
  }
  const bool labelled = zones.labels.type() == CV_16SC1 &&
                        zones.labels.cols == grid.width() &&
                        zones.labels.rows == grid.height();
  for (int r = 0; r < grid.height(); ++r) {
    for (int c = 0; c < grid.width(); ++c) {
      switch (grid.at(c, r)) {
        case map::Cell::kFree: {
          const int z = labelled ? zones.labels.at<int16_t>(r, c) : -1;
          canvas.FillCell(
              c, r, z >= 0 && z < nz ? Blend(colour[z], kFree) : kFree);
          break;
        }
        case map::Cell::kOccupied:
          canvas.FillCell(c, r, kOccupied);
          break;
        case map::Cell::kUnknown:
          canvas.FillCell(c, r, kUnknown);
          break;
      }
    }
  }
  // Products sit on shelf edges: white dots with a dark rim show on both the
  // dark shelves and the coloured floor.
  const cv::Scalar dot(255, 255, 255), rim(30, 30, 30);
  const int dot_r = std::clamp(canvas.scale() / 2 + 1, 2, 3);
  for (const Eigen::Vector2d& p : product_points) {
    cv::circle(
        canvas.image, canvas.ToPixel(p), dot_r, dot, cv::FILLED, cv::LINE_AA);
    cv::circle(canvas.image, canvas.ToPixel(p), dot_r, rim, 1, cv::LINE_AA);
  }
  const int nsum = std::min<int>(nz, static_cast<int>(zones.zones.size()));
  for (int z = 0; z < nsum; ++z) {
    if (zones.zones[z].has_fallback)
      Diamond(canvas.image,
              canvas.ToPixel(zones.zones[z].fallback_m),
              6,
              colour[z]);
  }

  // Legend: the largest zones (ties: lower index), then the markers.
  std::vector<int> order(static_cast<size_t>(nsum));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return zones.zones[a].cells > zones.zones[b].cells;
  });
  int with_cells = 0;
  for (int z : order) with_cells += zones.zones[z].cells > 0;
  const int x0 = canvas.panel_x();
  int y = kMarginTopPx + 15;
  cv::putText(canvas.image,
              StrFormat("Zones by area (%d of %d)",
                        std::min(with_cells, kZoneLegendRows),
                        nz),
              {x0, y},
              cv::FONT_HERSHEY_SIMPLEX,
              0.45,
              kText,
              1,
              cv::LINE_AA);
  y += 10;
  for (int i = 0; i < std::min(with_cells, kZoneLegendRows); ++i) {
    const int z = order[i];
    y += 20;
    cv::rectangle(canvas.image,
                  {x0, y - 11},
                  {x0 + 13, y + 2},
                  cv::Scalar(Blend(colour[z], kFree)),
                  cv::FILLED);
    cv::rectangle(canvas.image, {x0, y - 11}, {x0 + 13, y + 2}, colour[z], 1);
    const std::string area = StrFormat("%.1f m", zones.zones[z].area_m2);
    int baseline = 0;
    const int area_w =
        cv::getTextSize(area, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline)
            .width;
    const int right = canvas.image.cols - 16;
    cv::putText(canvas.image,
                Fit(name[z], right - area_w - 8 - (x0 + 20)),
                {x0 + 20, y},
                cv::FONT_HERSHEY_SIMPLEX,
                0.45,
                kText,
                1,
                cv::LINE_AA);
    TextWithSquare(canvas.image, area, {right - area_w - 4, y});
  }
  if (with_cells > kZoneLegendRows) {
    y += 20;
    cv::putText(canvas.image,
                StrFormat("+ %d more", with_cells - kZoneLegendRows),
                {x0 + 20, y},
                cv::FONT_HERSHEY_SIMPLEX,
                0.45,
                kText,
                1,
                cv::LINE_AA);
  }
  y += 30;
  cv::circle(canvas.image, {x0 + 6, y - 4}, 3, dot, cv::FILLED, cv::LINE_AA);
  cv::circle(canvas.image, {x0 + 6, y - 4}, 3, rim, 1, cv::LINE_AA);
  cv::putText(canvas.image,
              StrFormat("product (%zu)", product_points.size()),
              {x0 + 20, y},
              cv::FONT_HERSHEY_SIMPLEX,
              0.45,
              kText,
              1,
              cv::LINE_AA);
  y += 20;
  Diamond(canvas.image, {x0 + 6, y - 4}, 6, cv::Scalar(255, 255, 255));
  cv::putText(canvas.image,
              "zone fallback target",
              {x0 + 20, y},
              cv::FONT_HERSHEY_SIMPLEX,
              0.45,
              kText,
              1,
              cv::LINE_AA);
  canvas.Title(title);
  canvas.ScaleBar();
  return canvas.image;
}

}  // namespace gist::reports
