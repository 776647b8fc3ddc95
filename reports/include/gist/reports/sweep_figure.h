// The figure of a sweep: one metric against one swept parameter, a line per
// series (a preset, or a combination of the other parameters) through the
// mean over seeds, with a bar from the lowest to the highest value at each
// point. BGR, 760×460 px, deterministic (same data → same pixels).
//
//   PlotSeries s{"ci-small", {30, 60}, {0.81, 0.84}, {0.80, 0.82}, {0.83,
//   0.86}}; cv::Mat png = DrawSweepPlot({"sku_recall", "ci-small, 3 seeds",
//                                "turn_threshold_deg", "sku_recall"}, {s});
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace gist::reports {

struct PlotSeries {
  std::string label;
  // Points in x order; mean[i] is drawn with a bar from low[i] to high[i].
  std::vector<double> x, mean, low, high;
};

struct PlotAxes {
  std::string title;
  std::string subtitle;  // what the spread is, how many seeds
  std::string x_label;
  std::string y_label;
  // When not empty the x values are indices into these labels (a parameter
  // with string or boolean values).
  std::vector<std::string> x_categories;
};

// Series with no points are skipped; with no points at all the plot is empty
// but drawn (axes and title).
cv::Mat DrawSweepPlot(const PlotAxes& axes,
                      const std::vector<PlotSeries>& series);

}  // namespace gist::reports
