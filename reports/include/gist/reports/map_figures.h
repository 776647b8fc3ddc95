// Figures of a map bundle: the occupancy grid, the skeleton with the
// navigation graph, and routes on it. BGR images, north (+y) up, with a
// scale bar and a legend; about 900 px on the long side (cells drawn as
// k×k pixel squares, k >= 1).
//
//   cv::imwrite("topology.png", DrawTopologyFigure(grid, topo.skeleton,
//                                                  topo.graph));
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/topology/graph.h"

namespace gist::reports {

// Free white, occupied near-black, unknown grey.
cv::Mat DrawOccupancyFigure(const map::OccupancyGrid& grid,
                            const std::string& title);

// The occupancy figure with the skeleton (light blue), the graph's edges
// (dark blue) and nodes coloured by kind. `skeleton` is CV_8UC1 in grid
// layout (row 0 = smallest y), or empty.
cv::Mat DrawTopologyFigure(const map::OccupancyGrid& grid,
                           const cv::Mat& skeleton,
                           const topology::Graph& graph,
                           const std::string& title);

// The paper's semantic topology figure: graph nodes (green) and edges
// (teal) over the occupancy grid, with the mapped products as orange dots
// (filled: sharp; hollow: only blurry observations).
struct ProductDot {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  bool sharp = true;
};
cv::Mat DrawProductMapFigure(const map::OccupancyGrid& grid,
                             const topology::Graph& graph,
                             const std::vector<ProductDot>& products,
                             const std::string& title);

struct LabelledRoute {
  std::string label;  // "s01"
  routing::RouteResult route;
  Eigen::Vector2d target_m = Eigen::Vector2d::Zero();  // the product
};

// The graph in light grey and each route in its own colour, from a common
// start marker to a cross at its target, labelled.
cv::Mat DrawRoutesFigure(const map::OccupancyGrid& grid,
                         const topology::Graph& graph,
                         const std::vector<LabelledRoute>& routes,
                         const std::string& title);

}  // namespace gist::reports
