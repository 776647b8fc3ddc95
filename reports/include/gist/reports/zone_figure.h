// The paper's zone figure (§4.1, "Semantic Zone Classification"): the
// walkable floor coloured by zone over the occupancy grid, the products that
// voted as small dots, each zone's fallback target (the snapped spatial median
// of its largest cluster) as a diamond in its colour, and a legend of the
// largest zones by area at the right. BGR, north (+y) up, about 900 px on the
// long side of the map plus the legend panel, like map_figures.h.
//
//   cv::imwrite("zones.png", DrawZoneFigure(grid, zones, names, colours,
//                                           product_points, "Zones"));
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/map/occupancy_grid.h"
#include "gist/semantic/zones.h"

namespace gist::reports {

// How many zones the legend lists (the paper's figure: the top 10 by area).
inline constexpr int kZoneLegendRows = 10;

// `zones` must have been built on `grid` (labels of its size; a mismatch
// draws the occupancy only). `zone_names` and `zone_colours` are parallel to
// zones.zone_ids and may be shorter: a zone without a name shows its id, one
// without a colour (or with a negative component) gets a deterministic
// palette colour from its index. Zones are blended at 55 % over the free
// floor; occupied cells are near-black, unknown grey.
cv::Mat DrawZoneFigure(const map::OccupancyGrid& grid,
                       const semantic::ZoneMap& zones,
                       const std::vector<std::string>& zone_names,
                       const std::vector<cv::Scalar>& zone_colours,
                       const std::vector<Eigen::Vector2d>& product_points,
                       const std::string& title);

// The colour DrawZoneFigure gives zone `index` when none is supplied.
cv::Scalar ZonePaletteColour(int index);

}  // namespace gist::reports
