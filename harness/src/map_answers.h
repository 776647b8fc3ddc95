// What `gist search`, `gist route --to PRODUCT` and `gist serve` answer on a
// map bundle, shared so the command line and the web page give the same
// answer for the same query:
//
//   GIST_ASSIGN_OR_RETURN(RouteStart s, FindRouteStart(map_dir, map));
//   GIST_ASSIGN_OR_RETURN(SearchReply r,
//                         SearchAndRoute(map, search, "biryani", s.p_m, {}));
//   nlohmann::json j = ToJson(r);  // what `gist search --json` prints
//
//   MapView view = MakeMapView(map, ontology, map.params.route);
//   GIST_ASSIGN_OR_RETURN(ProductRoute p,
//                         PrepareProductRoute(view, "Swad peas", s, {}));
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/bundle/map_bundle.h"
#include "gist/common/status.h"
#include "gist/instructions/route_instructions.h"
#include "gist/localize/localizer.h"
#include "gist/localize/pose_map.h"
#include "gist/routing/multi_stop.h"
#include "gist/scenes/scene.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/search.h"

namespace gist::harness {

// A search answer and the walk through its targets.
struct SearchReply {
  semantic::SearchAnswer answer;
  Eigen::Vector2d from_m = Eigen::Vector2d::Zero();
  bool has_from = false;  // false: the map has no graph to start from
  // Absent without a start, for an invalid query, or with nothing to walk to.
  std::optional<routing::MultiStopResult> plan;
  std::vector<int> point_target;  // plan's stop k is answer.targets[...[k]]
};

// Searches `query`; then routes from `from_m`, or by default from the first
// node of the graph's largest component, through every target with a
// position (semantic::RouteToTargets). An invalid query (no letters) is an
// answer with status kInvalidQuery and no route. Errors: invalid options.
Result<SearchReply> SearchAndRoute(const bundle::LoadedMap& map,
                                   const semantic::ProductSearch& search,
                                   std::string_view query,
                                   const std::optional<Eigen::Vector2d>& from_m,
                                   const semantic::SearchOptions& options);

// The routing half of SearchAndRoute, for an answer made elsewhere (an LLM
// search back end: `gist search --search llm`).
Result<SearchReply> RouteSearchAnswer(
    const bundle::LoadedMap& map,
    semantic::SearchAnswer answer,
    const std::optional<Eigen::Vector2d>& from_m);

// The answer (semantic::ToJson), "from_m", and "route": the plan
// (routing::ToJson) with "target_order", the stops as target indices.
nlohmann::json ToJson(const SearchReply& reply);

// The map's capture folder as map.json records it: absolute, relative to the
// working directory, or relative to the map's parent folder; nullopt when
// map.json names none or it is not there.
std::optional<std::filesystem::path> CaptureDir(
    const std::filesystem::path& map_dir);

// Where a walk starts when the user does not say.
struct RouteStart {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  std::optional<double> heading_deg;
  std::string source;  // "the map's start ...", "--from", ...
};

// Where the map says its walk began: map.json's "start" (the capture's first
// pose); for a bundle written before "start", the first pose of the capture
// map.json names; else the first node of the graph's largest component.
// Never the capture's ground truth: a real scan and a simulated one start
// the same way. Errors: an unreadable capture, a capture without frames, a
// graph without edges (and no start).
Result<RouteStart> FindRouteStart(const std::filesystem::path& map_dir,
                                  const bundle::LoadedMap& map);

// The simulated store behind the map's capture, for the one product-side
// use that needs it: NavComposer's baseline renders the store along the
// route (`gist route --method navcomposer`, simulated captures only).
struct CaptureScene {
  std::optional<std::filesystem::path> capture_dir;
  std::optional<std::filesystem::path> scene_json;  // ground_truth/scene.json
  std::optional<scenes::Scene> scene;
};
// Errors: an unreadable scene; no scene is not an error.
Result<CaptureScene> ReadCaptureScene(const std::filesystem::path& map_dir);

// The map's parts as instructions read them; `map` and `ontology` must
// outlive the view.
instructions::MapView MakeMapView(const bundle::LoadedMap& map,
                                  const semantic::Ontology& ontology,
                                  const routing::RouteOptions& route);

// A product's target and the prepared route to it from the start.
struct ProductRoute {
  instructions::RouteTarget target;
  instructions::PreparedRoute prep;  // prep.route may have failed (status)
};

// FindRouteTarget from the start, then PrepareRoute. NotFound naming the
// query when there is no target; InvalidArgument for an empty query.
Result<ProductRoute> PrepareProductRoute(
    const instructions::MapView& view,
    const std::string& query,
    const RouteStart& start,
    const instructions::LandmarkOptions& landmarks);

// What `gist route --to PRODUCT --json` prints: method, instruction, target,
// start, landmarks, route.
nlohmann::json ToJson(const ProductRoute& route,
                      const RouteStart& start,
                      const std::string& method,
                      const std::string& instruction);

// The id of the zone at map point p ("" without zones, or outside them).
std::string ZoneIdAt(const bundle::LoadedMap& map, const Eigen::Vector2d& p_m);

// The localizer's top poses as `gist localize --json` lists them: pose,
// x_m, y_m, heading_deg in [0, 360), score, zone ("" none), sees (the pose's
// text).
nlohmann::json HypothesesJson(const localize::QueryResult& q,
                              const localize::PoseMap& pose_map,
                              const bundle::LoadedMap& map);

}  // namespace gist::harness
