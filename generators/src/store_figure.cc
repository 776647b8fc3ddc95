#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

cv::Scalar Bgr(const scenes::Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }

cv::Scalar FixtureColor(scenes::FixtureType t) {
  using T = scenes::FixtureType;
  switch (t) {
    case T::kCooler:
      return {235, 215, 180};
    case T::kFreezer:
      return {245, 225, 170};
    case T::kProduceTable:
    case T::kProduceBin:
      return {170, 215, 170};
    case T::kCheckout:
      return {120, 120, 120};
    case T::kRail:
      return {60, 60, 60};
    default:
      return {205, 205, 205};
  }
}

}  // namespace

cv::Mat DrawStoreFigure(const scenes::Scene& scene,
                        const scenes::Catalogue& catalogue) {
  const Eigen::Vector2d lo = scene.min_m(), hi = scene.max_m();
  const double W = hi.x() - lo.x(), D = hi.y() - lo.y();
  // About 1000 px for the store's long side, at least 2 px per product dot.
  const double ppm = std::clamp(1000.0 / std::max(W, D), 8.0, 60.0);
  const int margin = 40, legend_w = 330, title_h = 50;
  const int w = static_cast<int>(W * ppm) + 2 * margin + legend_w;
  const int h = std::max(static_cast<int>(D * ppm) + 2 * margin + title_h, 620);
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(
        static_cast<int>(std::lround(margin + (p.x() - lo.x()) * ppm)),
        static_cast<int>(
            std::lround(title_h + margin + (hi.y() - p.y()) * ppm)));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;

  // Floor and walls.
  cv::rectangle(img,
                px({lo.x(), hi.y()}),
                px({hi.x(), lo.y()}),
                cv::Scalar(250, 248, 245),
                cv::FILLED);
  cv::rectangle(
      img, px({lo.x(), hi.y()}), px({hi.x(), lo.y()}), cv::Scalar(0, 0, 0), 3);
  // Zone tint along each face, then fixtures.
  std::map<std::string, const scenes::Zone*> zones;
  for (const auto& z : scene.zones) zones[z.id] = &z;
  for (const auto& f : scene.fixtures) {
    cv::rectangle(img,
                  px({f.min_m.x(), f.max_m.y()}),
                  px({f.max_m.x(), f.min_m.y()}),
                  FixtureColor(f.type),
                  cv::FILLED);
    cv::rectangle(img,
                  px({f.min_m.x(), f.max_m.y()}),
                  px({f.max_m.x(), f.min_m.y()}),
                  cv::Scalar(90, 90, 90),
                  1);
  }
  // Transient clutter, hatched outline.
  for (const auto& c : scene.clutter) {
    if (c.type == scenes::ClutterType::kWallSection) {
      const Eigen::Vector2d d(std::cos(c.yaw_rad), std::sin(c.yaw_rad));
      cv::line(img,
               px(c.center_m - d * c.size_m.x() / 2),
               px(c.center_m + d * c.size_m.x() / 2),
               Bgr(c.color),
               5);
      continue;
    }
    const cv::RotatedRect rr(px(c.center_m),
                             cv::Size2f(c.size_m.x() * ppm, c.size_m.y() * ppm),
                             static_cast<float>(-c.yaw_rad * 180 / M_PI));
    cv::Point2f v[4];
    rr.points(v);
    for (int i = 0; i < 4; ++i)
      cv::line(img, v[i], v[(i + 1) % 4], Bgr(c.color), 2);
    cv::line(img, v[0], v[2], Bgr(c.color), 1);
  }
  // Products coloured by zone.
  std::map<std::string, int> zone_count;
  const int dot = std::max(1, static_cast<int>(ppm * 0.06));
  for (const auto& p : scene.placements) {
    auto it = zones.find(p.zone);
    if (it == zones.end()) continue;
    ++zone_count[p.zone];
    cv::circle(img,
               px(p.position_m.head<2>()),
               dot,
               Bgr(it->second->color),
               cv::FILLED);
  }
  // Aisle graph.
  std::map<int, Eigen::Vector2d> node_at;
  for (const auto& n : scene.aisle_graph.nodes) node_at[n.id] = n.p_m;
  for (const auto& e : scene.aisle_graph.edges) {
    cv::line(img,
             px(node_at[e.a]),
             px(node_at[e.b]),
             cv::Scalar(200, 120, 40),
             1,
             cv::LINE_AA);
  }
  for (const auto& n : scene.aisle_graph.nodes) {
    cv::circle(
        img, px(n.p_m), 3, cv::Scalar(200, 120, 40), cv::FILLED, cv::LINE_AA);
  }
  // Scenario targets: numbered markers at the goal.
  for (const auto& s : scene.scenarios) {
    const cv::Point p = px(s.goal_m);
    const cv::Scalar c =
        s.within_tolerance ? cv::Scalar(20, 20, 200) : cv::Scalar(0, 140, 255);
    cv::drawMarker(img, p, c, cv::MARKER_STAR, 14, 2, cv::LINE_AA);
    cv::putText(img,
                s.id.substr(1),
                p + cv::Point(6, -6),
                font,
                0.4,
                c,
                1,
                cv::LINE_AA);
  }
  // Entrance arrow.
  const Eigen::Vector2d e = scene.entrance.p_m;
  const Eigen::Vector2d heading(std::cos(scene.entrance.yaw_rad),
                                std::sin(scene.entrance.yaw_rad));
  cv::arrowedLine(img,
                  px(e - heading * 1.2),
                  px(e + heading * 0.8),
                  cv::Scalar(0, 150, 0),
                  3,
                  cv::LINE_AA,
                  0,
                  0.35);
  cv::putText(img,
              "entrance",
              px(e) + cv::Point(8, 18),
              font,
              0.5,
              cv::Scalar(0, 120, 0),
              1,
              cv::LINE_AA);

  // Title.
  char title[200];
  std::snprintf(
      title,
      sizeof title,
      "%s  seed %llu  %.1f x %.1f m (%.0f m2)  %zu SKUs, %zu placements",
      scene.preset.c_str(),
      static_cast<unsigned long long>(scene.seed),
      W,
      D,
      W * D,
      catalogue.skus.size(),
      scene.placements.size());
  cv::putText(
      img, title, {margin, 30}, font, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);

  // Legend: zones by product count, then symbols.
  int y = title_h + margin;
  const int x = w - legend_w + 10;
  cv::putText(img,
              "Zones (products)",
              {x, y},
              font,
              0.55,
              cv::Scalar(0, 0, 0),
              1,
              cv::LINE_AA);
  y += 22;
  std::vector<std::pair<int, std::string>> order;
  for (const auto& [id, n] : zone_count) order.emplace_back(-n, id);
  std::sort(order.begin(), order.end());
  for (const auto& [neg, id] : order) {
    const scenes::Zone* z = zones[id];
    cv::rectangle(img, {x, y - 11}, {x + 14, y + 3}, Bgr(z->color), cv::FILLED);
    cv::rectangle(img, {x, y - 11}, {x + 14, y + 3}, cv::Scalar(60, 60, 60), 1);
    cv::putText(img,
                z->name + " (" + std::to_string(-neg) + ")",
                {x + 22, y},
                font,
                0.45,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
    y += 20;
  }
  y += 10;
  auto symbol = [&](const std::string& label, auto draw) {
    draw(cv::Point(x + 7, y - 4));
    cv::putText(img,
                label,
                {x + 22, y},
                font,
                0.45,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
    y += 20;
  };
  symbol("aisle graph", [&](cv::Point p) {
    cv::line(img,
             p - cv::Point(7, 0),
             p + cv::Point(7, 0),
             cv::Scalar(200, 120, 40),
             1);
    cv::circle(img, p, 3, cv::Scalar(200, 120, 40), cv::FILLED);
  });
  symbol("scenario target (in tolerance)", [&](cv::Point p) {
    cv::drawMarker(img, p, cv::Scalar(20, 20, 200), cv::MARKER_STAR, 12, 2);
  });
  symbol("scenario target (outside)", [&](cv::Point p) {
    cv::drawMarker(img, p, cv::Scalar(0, 140, 255), cv::MARKER_STAR, 12, 2);
  });
  symbol("transient clutter", [&](cv::Point p) {
    cv::rectangle(img,
                  p - cv::Point(6, 5),
                  p + cv::Point(6, 5),
                  cv::Scalar(30, 30, 200),
                  2);
  });
  symbol("shelving / cooler / produce", [&](cv::Point p) {
    cv::rectangle(img,
                  p - cv::Point(7, 5),
                  p + cv::Point(-1, 5),
                  FixtureColor(scenes::FixtureType::kGondola),
                  cv::FILLED);
    cv::rectangle(img,
                  p - cv::Point(0, 5),
                  p + cv::Point(7, 5),
                  FixtureColor(scenes::FixtureType::kCooler),
                  cv::FILLED);
  });
  // Scale bar: the longest of 1, 2, 5, 10, 20, 50 m that fits the panel.
  y += 10;
  double bar_m = 1;
  for (double m : {2.0, 5.0, 10.0, 20.0, 50.0}) {
    if (m * ppm <= legend_w - 70) bar_m = m;
  }
  // In the legend panel, below the symbols, so it never covers the store.
  const cv::Point s0(x, y + 15);
  const cv::Point s1(x + static_cast<int>(bar_m * ppm), y + 15);
  cv::line(img, s0, s1, cv::Scalar(0, 0, 0), 3);
  cv::line(
      img, s0 + cv::Point(0, -6), s0 + cv::Point(0, 6), cv::Scalar(0, 0, 0), 2);
  cv::line(
      img, s1 + cv::Point(0, -6), s1 + cv::Point(0, 6), cv::Scalar(0, 0, 0), 2);
  cv::putText(img,
              std::to_string(static_cast<int>(bar_m)) + " m",
              s1 + cv::Point(8, 5),
              font,
              0.5,
              cv::Scalar(0, 0, 0),
              1,
              cv::LINE_AA);

  return img;
}

}  // namespace gist::generators
