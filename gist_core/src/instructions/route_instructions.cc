#include "gist/instructions/route_instructions.h"

#include <algorithm>
#include <optional>

#include "gist/semantic/search.h"
#include "gist/semantic/search_route.h"

namespace gist::instructions {

Result<RouteTarget> FindRouteTarget(
    const MapView& view,
    const std::string& query,
    const std::optional<Eigen::Vector2d>& from_m) {
  if (!view.ontology || !view.products)
    return InvalidArgument("FindRouteTarget: no ontology or products");
  std::optional<semantic::ProductSearch> own;
  if (!view.search) own.emplace(*view.ontology, *view.products, view.zones);
  const semantic::ProductSearch& search = view.search ? *view.search : *own;
  GIST_ASSIGN_OR_RETURN(semantic::SearchAnswer a, search.Search(query));
  if (a.status == semantic::SearchStatus::kInvalidQuery)
    return InvalidArgument("query \"" + query + "\": " + a.message);
  if (from_m && view.graph && view.grid) {
    auto routed = semantic::RouteToTargets(
        &a, *view.graph, *view.grid, *from_m, view.route);
    if (!routed) return std::unexpected(routed.error());
  }
  for (const semantic::SearchTarget& t : a.targets) {
    if (t.kind == semantic::TargetKind::kNone) continue;
    RouteTarget r;
    r.position_m = t.position_m;
    r.reason = t.reason;
    if (t.kind == semantic::TargetKind::kProduct) {
      const semantic::SearchHit& h = a.hits[t.hit];
      r.name = h.name;
      const int z = view.ontology->FindZone(h.zone);
      if (z >= 0) r.zone_name = view.ontology->zones()[z].name;
    } else {
      r.name = query;
      r.zone_estimate = true;
      r.zone_name = t.zone_name;
    }
    return r;
  }
  return NotFound("query \"" + query + "\": " + a.message);
}

std::vector<std::string> LandmarkCategories(
    const std::vector<semantic::Product>& products,
    const semantic::Ontology& ontology) {
  std::vector<std::string> out;
  out.reserve(products.size());
  for (const semantic::Product& p : products) {
    const semantic::CategoryMatch m = ontology.CategoryOfLabel(p.label);
    out.push_back(m.category >= 0 ? ontology.categories()[m.category].name
                                  : "");
  }
  return out;
}

Eigen::Vector2d KnownExtent(const map::OccupancyGrid& grid) {
  int c0 = grid.width(), c1 = -1, r0 = grid.height(), r1 = -1;
  for (int r = 0; r < grid.height(); ++r)
    for (int c = 0; c < grid.width(); ++c)
      if (grid.at(c, r) != map::Cell::kUnknown) {
        c0 = std::min(c0, c);
        c1 = std::max(c1, c);
        r0 = std::min(r0, r);
        r1 = std::max(r1, r);
      }
  if (c1 < 0) return Eigen::Vector2d::Zero();
  return {(c1 - c0 + 1) * grid.resolution_m(),
          (r1 - r0 + 1) * grid.resolution_m()};
}

Result<PreparedRoute> PrepareRoute(const MapView& view,
                                   const Eigen::Vector2d& start_m,
                                   std::optional<double> start_heading_deg,
                                   const RouteTarget& target,
                                   const LandmarkOptions& landmarks) {
  if (!view.grid || !view.graph || !view.products || !view.ontology)
    return InvalidArgument("PrepareRoute: the map view is incomplete");
  PreparedRoute out;
  GIST_ASSIGN_OR_RETURN(
      out.route,
      routing::Route(
          *view.graph, *view.grid, start_m, target.position_m, view.route));
  if (out.route.ok()) {
    GIST_ASSIGN_OR_RETURN(
        out.landmarks,
        FindLandmarks(out.route,
                      *view.grid,
                      *view.products,
                      view.landmark_categories
                          ? *view.landmark_categories
                          : LandmarkCategories(*view.products, *view.ontology),
                      landmarks));
  }
  out.prompt.route = out.route;
  out.prompt.landmarks = out.landmarks;
  out.prompt.target = target.name;
  out.prompt.target_zone = target.zone_name;
  out.prompt.zone_estimate = target.zone_estimate;
  out.prompt.start_heading_deg = start_heading_deg;
  out.prompt.turn_threshold_deg = view.route.turn_threshold_deg;
  out.naive.target = target.name;
  out.naive.total_distance_m = out.route.length_m;
  out.naive.store_size_m = KnownExtent(*view.grid);
  out.naive.direction_m = target.position_m - start_m;
  return out;
}

}  // namespace gist::instructions
