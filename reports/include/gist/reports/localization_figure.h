// The paper's semantic-aliasing figure (§5, "Ground Truth poses (solid) and
// Top-1 Predicted poses (hollow)"): over the occupancy grid, each evaluated
// frame's true camera pose as a solid arrow and its top-1 prediction as a
// hollow arrow of the same colour, joined by a thin line; mirrored
// confusions (see metrics/localization_metrics.h) in red and drawn last,
// other top-1 errors orange, correct frames green. A legend counts each.
//
//   cv::Mat png = DrawLocalizationFigure(grid, arrows, "localization of ...");
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/map/occupancy_grid.h"

namespace gist::reports {

struct PoseArrowPair {
  Eigen::Vector2d true_m = Eigen::Vector2d::Zero();
  double true_heading_rad = 0;
  Eigen::Vector2d predicted_m = Eigen::Vector2d::Zero();
  double predicted_heading_rad = 0;
  bool error = false;     // a top-1 error
  bool mirrored = false;  // a mirrored view (implies error)
};

// BGR, north (+y) up, about 900 px on the long side plus a legend panel.
cv::Mat DrawLocalizationFigure(const map::OccupancyGrid& grid,
                               const std::vector<PoseArrowPair>& pairs,
                               const std::string& title);

}  // namespace gist::reports
