// From a map and a query to instruction inputs: the search's target, the
// route from the start, its landmarks (category names through the ontology),
// and the prompts of the GIST writer and the Naive baseline. What `gist
// route --to "..."` and the harness's instruction scoring share; works on a
// real scan's bundle (no ground truth).
//
//   MapView view{&grid, &graph, &products, &product_zones, zones, &ontology};
//   GIST_ASSIGN_OR_RETURN(RouteTarget t, FindRouteTarget(view, "Swad peas"));
//   GIST_ASSIGN_OR_RETURN(PreparedRoute r,
//                         PrepareRoute(view, start_m, heading_deg, t, {}));
//   TemplateLanguageModel({}).Write(r.prompt);
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/instructions/instructions.h"
#include "gist/instructions/landmarks.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/product_map.h"
#include "gist/semantic/search.h"
#include "gist/semantic/zones.h"
#include "gist/topology/graph.h"

namespace gist::instructions {

struct MapView {
  const map::OccupancyGrid* grid = nullptr;
  const topology::Graph* graph = nullptr;
  const std::vector<semantic::Product>* products = nullptr;
  // Zone id per product ("" none); may be null.
  const std::vector<std::string>* product_zones = nullptr;
  const semantic::ZoneMap* zones = nullptr;  // may be null
  const semantic::Ontology* ontology = nullptr;
  routing::RouteOptions route;
  // Optional, for many calls on one map (a server): the search over
  // `products` and `zones`, and LandmarkCategories(products, ontology),
  // prepared once. Null: built per call (O(products) each).
  const semantic::ProductSearch* search = nullptr;
  const std::vector<std::string>* landmark_categories = nullptr;
};

struct RouteTarget {
  std::string name;  // the product's name, or the query for a zone estimate
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  bool zone_estimate = false;
  std::string zone_name;  // display name, "" unknown
  std::string reason;     // the search's reason
};

// The search's first target for `query` (top product hit, or the zone
// fallback). With a start (and the view's graph), the target is chosen as
// `gist search` chooses it from there (semantic::RouteToTargets): the nearest
// of equal hits, and a reachable one. NotFound naming the query when there is
// none; InvalidArgument for an empty query.
Result<RouteTarget> FindRouteTarget(
    const MapView& view,
    const std::string& query,
    const std::optional<Eigen::Vector2d>& from_m = std::nullopt);

// Category display name per product for landmarks: the ontology's category
// of its label ("Pickles"), else "" (not a landmark).
std::vector<std::string> LandmarkCategories(
    const std::vector<semantic::Product>& products,
    const semantic::Ontology& ontology);

struct PreparedRoute {
  routing::RouteResult route;  // status may be a failure (no path, ...)
  std::vector<Landmark> landmarks;
  RoutePrompt prompt;
  NaivePrompt naive;
};

// Routes start → target on the map, finds the landmarks and fills both
// prompts. A failed route is returned with its status (no error); errors
// are invalid inputs (null map parts, bad options).
Result<PreparedRoute> PrepareRoute(const MapView& view,
                                   const Eigen::Vector2d& start_m,
                                   std::optional<double> start_heading_deg,
                                   const RouteTarget& target,
                                   const LandmarkOptions& landmarks);

// Width and depth of the scanned area: the bounding box of the grid's known
// cells (free or occupied). Metres.
Eigen::Vector2d KnownExtent(const map::OccupancyGrid& grid);

}  // namespace gist::instructions
