#include "gist/reports/map_figures.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "gist/common/strings.h"

namespace gist::reports {
namespace {

constexpr int kTargetSidePx = 900;
constexpr int kMarginTopPx = 34;  // title band
constexpr int kPanelPx = 230;     // legend panel right of the map

class Canvas {
 public:
  explicit Canvas(const map::OccupancyGrid& grid) : grid_(grid) {
    const int side = std::max(grid.width(), grid.height());
    scale_ = std::clamp(kTargetSidePx / std::max(1, side), 1, 8);
    image = cv::Mat(grid.height() * scale_ + kMarginTopPx,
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

  void DrawOccupancy() {
    for (int r = 0; r < grid_.height(); ++r) {
      for (int c = 0; c < grid_.width(); ++c) {
        switch (grid_.at(c, r)) {
          case map::Cell::kFree:
            FillCell(c, r, {250, 250, 250});
            break;
          case map::Cell::kOccupied:
            FillCell(c, r, {45, 45, 45});
            break;
          case map::Cell::kUnknown:
            FillCell(c, r, {190, 190, 190});
            break;
        }
      }
    }
  }

  void Title(const std::string& text) {
    cv::putText(image,
                text,
                {8, 23},
                cv::FONT_HERSHEY_SIMPLEX,
                0.6,
                cv::Scalar(20, 20, 20),
                1,
                cv::LINE_AA);
  }

  // A 1 m or 5 m bar in the lower-left corner.
  void ScaleBar() {
    const double width_m = grid_.width() * grid_.resolution_m();
    const double bar_m = width_m > 12 ? 5.0 : 1.0;
    const int len =
        static_cast<int>(std::lround(bar_m / grid_.resolution_m() * scale_));
    const cv::Point a(12, image.rows - 14), b(12 + len, image.rows - 14);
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

  // Legend rows of (colour, text) in the panel right of the map.
  void Legend(const std::vector<std::pair<cv::Scalar, std::string>>& rows) {
    const int x0 = grid_.width() * scale_ + 12, y0 = kMarginTopPx + 6;
    for (size_t i = 0; i < rows.size(); ++i) {
      const int y = y0 + 18 * static_cast<int>(i) + 9;
      cv::circle(image, {x0 + 6, y}, 5, rows[i].first, cv::FILLED, cv::LINE_AA);
      cv::putText(image,
                  rows[i].second,
                  {x0 + 18, y + 5},
                  cv::FONT_HERSHEY_SIMPLEX,
                  0.45,
                  cv::Scalar(20, 20, 20),
                  1,
                  cv::LINE_AA);
    }
  }

  void Graph(const topology::Graph& graph,
             const cv::Scalar& edge_colour,
             bool nodes) {
    for (const auto& e : graph.edges()) {
      cv::line(image,
               ToPixel(graph.node(e.a).position_m),
               ToPixel(graph.node(e.b).position_m),
               edge_colour,
               2,
               cv::LINE_AA);
    }
    if (!nodes) return;
    for (const auto& n : graph.nodes()) {
      cv::circle(image,
                 ToPixel(n.position_m),
                 4,
                 KindColour(n.kind),
                 cv::FILLED,
                 cv::LINE_AA);
    }
  }

  static cv::Scalar KindColour(topology::NodeKind kind) {
    switch (kind) {
      case topology::NodeKind::kJunction:
        return {40, 40, 220};
      case topology::NodeKind::kTurn:
        return {0, 150, 255};
      case topology::NodeKind::kEndpoint:
        return {40, 170, 40};
    }
    return {0, 0, 0};
  }

  int scale() const { return scale_; }
  cv::Mat image;

 private:
  const map::OccupancyGrid& grid_;
  int scale_ = 1;
};

// Distinct, saturated BGR colours for up to ~20 routes.
cv::Scalar RouteColour(size_t i) {
  const double hue = std::fmod(i * 0.618033988749895, 1.0) * 180.0;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 230, i % 2 == 0 ? 200 : 150));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]),
          static_cast<double>(c[1]),
          static_cast<double>(c[2])};
}

}  // namespace

cv::Mat DrawOccupancyFigure(const map::OccupancyGrid& grid,
                            const std::string& title) {
  Canvas canvas(grid);
  canvas.DrawOccupancy();
  canvas.Title(title);
  canvas.Legend({{cv::Scalar(250, 250, 250), "free"},
                 {cv::Scalar(45, 45, 45), "occupied"},
                 {cv::Scalar(190, 190, 190), "unknown"}});
  canvas.ScaleBar();
  return canvas.image;
}

cv::Mat DrawTopologyFigure(const map::OccupancyGrid& grid,
                           const cv::Mat& skeleton,
                           const topology::Graph& graph,
                           const std::string& title) {
  Canvas canvas(grid);
  canvas.DrawOccupancy();
  if (!skeleton.empty()) {
    for (int r = 0; r < skeleton.rows; ++r) {
      const auto* row = skeleton.ptr<uint8_t>(r);
      for (int c = 0; c < skeleton.cols; ++c) {
        if (row[c]) canvas.FillCell(c, r, {240, 200, 140});
      }
    }
  }
  canvas.Graph(graph, cv::Scalar(140, 60, 20), true);
  canvas.Title(title);
  int junctions = 0, turns = 0, ends = 0;
  for (const auto& n : graph.nodes()) {
    junctions += n.kind == topology::NodeKind::kJunction;
    turns += n.kind == topology::NodeKind::kTurn;
    ends += n.kind == topology::NodeKind::kEndpoint;
  }
  canvas.Legend(
      {{Canvas::KindColour(topology::NodeKind::kJunction),
        StrFormat("junction (%d)", junctions)},
       {Canvas::KindColour(topology::NodeKind::kTurn),
        StrFormat("turn (%d)", turns)},
       {Canvas::KindColour(topology::NodeKind::kEndpoint),
        StrFormat("dead end (%d)", ends)},
       {cv::Scalar(140, 60, 20),
        StrFormat(
            "edge (%d, %.0f m)", graph.num_edges(), graph.TotalLength_m())},
       {cv::Scalar(240, 200, 140), "skeleton"}});
  canvas.ScaleBar();
  return canvas.image;
}

cv::Mat DrawProductMapFigure(const map::OccupancyGrid& grid,
                             const topology::Graph& graph,
                             const std::vector<ProductDot>& products,
                             const std::string& title) {
  Canvas canvas(grid);
  canvas.DrawOccupancy();
  const cv::Scalar teal(150, 150, 0), green(60, 170, 40), orange(0, 140, 255);
  canvas.Graph(graph, teal, false);
  for (const auto& n : graph.nodes())
    cv::circle(canvas.image,
               canvas.ToPixel(n.position_m),
               4,
               green,
               cv::FILLED,
               cv::LINE_AA);
  int sharp = 0;
  for (const ProductDot& d : products) {
    sharp += d.sharp ? 1 : 0;
    cv::circle(canvas.image,
               canvas.ToPixel(d.p_m),
               3,
               orange,
               d.sharp ? cv::FILLED : 1,
               cv::LINE_AA);
  }
  canvas.Title(title);
  canvas.Legend(
      {{green, StrFormat("walking node (%d)", graph.num_nodes())},
       {teal, StrFormat("traversable edge (%d)", graph.num_edges())},
       {orange, StrFormat("product (%zu, %d sharp)", products.size(), sharp)}});
  canvas.ScaleBar();
  return canvas.image;
}

cv::Mat DrawRoutesFigure(const map::OccupancyGrid& grid,
                         const topology::Graph& graph,
                         const std::vector<LabelledRoute>& routes,
                         const std::string& title) {
  Canvas canvas(grid);
  canvas.DrawOccupancy();
  canvas.Graph(graph, cv::Scalar(205, 205, 205), false);
  std::vector<std::pair<cv::Scalar, std::string>> legend;
  for (size_t i = 0; i < routes.size(); ++i) {
    const LabelledRoute& lr = routes[i];
    const cv::Scalar colour = RouteColour(i);
    const auto& path = lr.route.path_m;
    for (size_t k = 1; k < path.size(); ++k) {
      cv::line(canvas.image,
               canvas.ToPixel(path[k - 1]),
               canvas.ToPixel(path[k]),
               colour,
               3,
               cv::LINE_AA);
    }
    const cv::Point t = canvas.ToPixel(lr.target_m);
    cv::drawMarker(
        canvas.image, t, colour, cv::MARKER_TILTED_CROSS, 12, 2, cv::LINE_AA);
    cv::putText(canvas.image,
                lr.label,
                t + cv::Point(6, -6),
                cv::FONT_HERSHEY_SIMPLEX,
                0.45,
                colour,
                1,
                cv::LINE_AA);
    legend.push_back(
        {colour,
         lr.route.ok()
             ? StrFormat("%s  %.1f m, %d turns",
                         lr.label.c_str(),
                         lr.route.length_m,
                         lr.route.turn_count)
             : StrFormat("%s  %s",
                         lr.label.c_str(),
                         std::string(routing::RouteStatusName(lr.route.status))
                             .c_str())});
  }
  if (!routes.empty()) {
    const cv::Point s = canvas.ToPixel(routes.front().route.start_m);
    cv::circle(
        canvas.image, s, 7, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
    cv::putText(canvas.image,
                "start",
                s + cv::Point(9, 5),
                cv::FONT_HERSHEY_SIMPLEX,
                0.5,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
  }
  canvas.Title(title);
  canvas.Legend(legend);
  canvas.ScaleBar();
  return canvas.image;
}

}  // namespace gist::reports
