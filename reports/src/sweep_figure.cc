#include "gist/reports/sweep_figure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "gist/common/strings.h"

namespace gist::reports {
namespace {

constexpr int kWidthPx = 760;
constexpr int kHeightPx = 460;
constexpr int kLeftPx = 78;    // y tick labels and the y label
constexpr int kRightPx = 190;  // legend panel
constexpr int kTopPx = 52;     // title and subtitle
constexpr int kBottomPx = 56;  // x tick labels and the x label
const cv::Scalar kInk(20, 20, 20);
const cv::Scalar kGrid(225, 225, 225);

// Tableau-10 colours, BGR.
const cv::Scalar kColours[] = {{180, 119, 31},
                               {14, 127, 255},
                               {44, 160, 44},
                               {40, 39, 214},
                               {189, 103, 148},
                               {75, 86, 140},
                               {194, 119, 227},
                               {127, 127, 127},
                               {34, 189, 188},
                               {207, 190, 23}};

void Text(cv::Mat& img,
          const std::string& s,
          cv::Point at,
          double scale,
          const cv::Scalar& colour = kInk) {
  cv::putText(
      img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

int TextWidth(const std::string& s, double scale) {
  int base = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width;
}

// Ticks at 1, 2 or 5 × 10^k covering [lo, hi], about five of them.
std::vector<double> NiceTicks(double lo, double hi) {
  const double raw = (hi - lo) / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9;
       t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

std::string TickLabel(double v) { return StrFormat("%.4g", v); }

}  // namespace

cv::Mat DrawSweepPlot(const PlotAxes& axes,
                      const std::vector<PlotSeries>& series) {
  cv::Mat img(kHeightPx, kWidthPx, CV_8UC3, cv::Scalar(255, 255, 255));
  Text(img, axes.title, {10, 22}, 0.6);
  Text(img, axes.subtitle, {10, 42}, 0.42, cv::Scalar(90, 90, 90));

  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  double y_lo = x_lo, y_hi = -x_lo;
  for (const PlotSeries& s : series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min({y_lo, s.low[i], s.mean[i]});
      y_hi = std::max({y_hi, s.high[i], s.mean[i]});
    }
  }
  if (!std::isfinite(x_lo)) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (!axes.x_categories.empty()) {
    x_lo = -0.5;
    x_hi = static_cast<double>(axes.x_categories.size()) - 0.5;
  }
  if (x_hi - x_lo < 1e-12) x_lo -= 0.5, x_hi += 0.5;
  {
    const double pad = (x_hi - x_lo) * 0.06;
    if (axes.x_categories.empty()) x_lo -= pad, x_hi += pad;
  }
  if (y_hi - y_lo < 1e-12) {
    const double pad = std::max(1e-6, std::abs(y_hi) * 0.05);
    y_lo -= pad, y_hi += pad;
  } else {
    const double pad = (y_hi - y_lo) * 0.08;
    y_lo -= pad, y_hi += pad;
  }

  const int px0 = kLeftPx, px1 = kWidthPx - kRightPx;
  const int py0 = kTopPx, py1 = kHeightPx - kBottomPx;
  auto X = [&](double x) {
    return static_cast<int>(
        std::lround(px0 + (x - x_lo) / (x_hi - x_lo) * (px1 - px0)));
  };
  auto Y = [&](double y) {
    return static_cast<int>(
        std::lround(py1 - (y - y_lo) / (y_hi - y_lo) * (py1 - py0)));
  };

  // Grid and ticks.
  for (double t : NiceTicks(y_lo, y_hi)) {
    cv::line(img, {px0, Y(t)}, {px1, Y(t)}, kGrid, 1);
    const std::string label = TickLabel(t);
    Text(img, label, {px0 - 6 - TextWidth(label, 0.4), Y(t) + 4}, 0.4);
  }
  std::vector<std::pair<double, std::string>> xticks;
  if (!axes.x_categories.empty()) {
    for (size_t i = 0; i < axes.x_categories.size(); ++i)
      xticks.emplace_back(static_cast<double>(i), axes.x_categories[i]);
  } else {
    for (double t : NiceTicks(x_lo, x_hi)) xticks.emplace_back(t, TickLabel(t));
  }
  for (const auto& [t, label] : xticks) {
    cv::line(img, {X(t), py0}, {X(t), py1}, kGrid, 1);
    Text(img, label, {X(t) - TextWidth(label, 0.4) / 2, py1 + 18}, 0.4);
  }
  cv::rectangle(img, {px0, py0}, {px1, py1}, kInk, 1);
  Text(img,
       axes.x_label,
       {(px0 + px1) / 2 - TextWidth(axes.x_label, 0.45) / 2, py1 + 42},
       0.45);
  // The y label, rotated: drawn on its own strip and turned.
  {
    const int w = std::min(TextWidth(axes.y_label, 0.45) + 4, py1 - py0);
    cv::Mat strip(20, std::max(w, 1), CV_8UC3, cv::Scalar(255, 255, 255));
    Text(strip, axes.y_label, {2, 15}, 0.45);
    cv::Mat turned;
    cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y = (py0 + py1) / 2 - turned.rows / 2;
    turned.copyTo(img(cv::Rect(6, y, turned.cols, turned.rows)));
  }

  // Series: spread bars, then lines and markers.
  int shown = 0;
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    if (s.x.empty()) continue;
    const cv::Scalar colour = kColours[k % std::size(kColours)];
    // Series sharing x values are nudged apart so their bars stay visible.
    const int nudge = static_cast<int>((k - (series.size() - 1) / 2.0) * 4.0);
    for (size_t i = 0; i < s.x.size(); ++i) {
      const int x = X(s.x[i]) + nudge;
      if (s.high[i] > s.low[i]) {
        cv::line(
            img, {x, Y(s.low[i])}, {x, Y(s.high[i])}, colour, 1, cv::LINE_AA);
        cv::line(img, {x - 4, Y(s.low[i])}, {x + 4, Y(s.low[i])}, colour, 1);
        cv::line(img, {x - 4, Y(s.high[i])}, {x + 4, Y(s.high[i])}, colour, 1);
      }
      if (i > 0) {
        cv::line(img,
                 {X(s.x[i - 1]) + nudge, Y(s.mean[i - 1])},
                 {x, Y(s.mean[i])},
                 colour,
                 2,
                 cv::LINE_AA);
      }
    }
    for (size_t i = 0; i < s.x.size(); ++i)
      cv::circle(img,
                 {X(s.x[i]) + nudge, Y(s.mean[i])},
                 4,
                 colour,
                 cv::FILLED,
                 cv::LINE_AA);
    // Legend row.
    const int ly = py0 + 10 + 20 * shown;
    if (ly < py1) {
      cv::line(img, {px1 + 14, ly}, {px1 + 38, ly}, colour, 2, cv::LINE_AA);
      cv::circle(img, {px1 + 26, ly}, 4, colour, cv::FILLED, cv::LINE_AA);
      std::string label = s.label;
      // Too long: keep the end, where the values are.
      while (label.size() > 4 && TextWidth(label, 0.4) > kRightPx - 52)
        label = std::string("...").append(label.substr(4));
      Text(img, label, {px1 + 44, ly + 4}, 0.4);
    }
    ++shown;
  }
  return img;
}

}  // namespace gist::reports
