#include "map_answers.h"

#include <cmath>
#include <numbers>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/routing/route.h"
#include "gist/semantic/search_route.h"

namespace gist::harness {

namespace fs = std::filesystem;

Result<SearchReply> SearchAndRoute(const bundle::LoadedMap& map,
                                   const semantic::ProductSearch& search,
                                   std::string_view query,
                                   const std::optional<Eigen::Vector2d>& from_m,
                                   const semantic::SearchOptions& options) {
  GIST_ASSIGN_OR_RETURN(semantic::SearchAnswer answer,
                        search.Search(query, options));
  return RouteSearchAnswer(map, std::move(answer), from_m);
}

Result<SearchReply> RouteSearchAnswer(
    const bundle::LoadedMap& map,
    semantic::SearchAnswer answer,
    const std::optional<Eigen::Vector2d>& from_m) {
  SearchReply reply;
  reply.answer = std::move(answer);
  if (reply.answer.status == semantic::SearchStatus::kInvalidQuery)
    return reply;
  if (from_m) {
    reply.from_m = *from_m;
    reply.has_from = true;
  } else if (const int node = semantic::DefaultStartNode(map.graph);
             node >= 0) {
    reply.from_m = map.graph.node(node).position_m;
    reply.has_from = true;
  }
  if (reply.has_from) {
    GIST_ASSIGN_OR_RETURN(semantic::SearchRoute routed,
                          semantic::RouteToTargets(&reply.answer,
                                                   map.graph,
                                                   map.grid,
                                                   reply.from_m,
                                                   map.params.route));
    reply.plan = std::move(routed.plan);
    reply.point_target = std::move(routed.point_target);
  }
  return reply;
}

nlohmann::json ToJson(const SearchReply& reply) {
  nlohmann::json j = semantic::ToJson(reply.answer);
  j["from_m"] = {reply.from_m.x(), reply.from_m.y()};
  if (reply.plan) {
    nlohmann::json r = routing::ToJson(*reply.plan);
    nlohmann::json order = nlohmann::json::array();
    for (int k : reply.plan->order) order.push_back(reply.point_target[k]);
    r["target_order"] = order;
    j["route"] = r;
  }
  return j;
}

std::optional<fs::path> CaptureDir(const fs::path& map_dir) {
  auto j = ReadJsonFile((map_dir / "map.json").string());
  if (!j || !j->contains("capture") || !(*j)["capture"].contains("path") ||
      !(*j)["capture"]["path"].is_string())
    return std::nullopt;
  const fs::path p = (*j)["capture"]["path"].get<std::string>();
  std::error_code ec;
  if (p.is_absolute())
    return fs::is_directory(p, ec) ? std::optional(p) : std::nullopt;
  // Format 3 on: relative to the bundle. Earlier bundles stored the path as
  // given to `gist map` (relative to its working folder): tried after.
  const fs::path from_bundle = map_dir / p;
  // Resolved on the file system, not lexically: "MAP/../cap" where MAP is a
  // symlink names the capture beside the link's target.
  if (fs::is_directory(from_bundle, ec)) {
    const fs::path real = fs::canonical(from_bundle, ec);
    return ec ? from_bundle : real;
  }
  if (fs::is_directory(p, ec)) return p;
  const fs::path beside = map_dir.parent_path() / p;
  if (fs::is_directory(beside, ec)) return beside;
  return std::nullopt;
}

Result<CaptureScene> ReadCaptureScene(const fs::path& map_dir) {
  CaptureScene out;
  out.capture_dir = CaptureDir(map_dir);
  if (out.capture_dir &&
      fs::exists(*out.capture_dir / "ground_truth" / "scene.json"))
    out.scene_json = *out.capture_dir / "ground_truth" / "scene.json";
  if (out.scene_json) {
    GIST_ASSIGN_OR_RETURN(out.scene, scenes::ReadScene(*out.scene_json));
  }
  return out;
}

Result<RouteStart> FindRouteStart(const fs::path& map_dir,
                                  const bundle::LoadedMap& map) {
  RouteStart start;
  if (map.start) {
    start.p_m = map.start->position_m;
    start.heading_deg = map.start->heading_deg;
    start.source = "the map's start (the capture's first pose)";
  } else if (const std::optional<fs::path> capture_dir = CaptureDir(map_dir)) {
    // A bundle from before map.json had "start".
    GIST_ASSIGN_OR_RETURN(capture::Capture cap,
                          capture::Capture::Open(*capture_dir));
    if (cap.frames().empty())
      return MakeError(ErrorCode::kInvalidArgument,
                       capture_dir->string() + ": the capture has no frames");
    const bundle::MapStart s = bundle::StartOf(cap);
    start.p_m = s.position_m;
    start.heading_deg = s.heading_deg;
    start.source = "the capture's first pose (" + capture_dir->string() + ")";
  } else if (const int n = semantic::DefaultStartNode(map.graph); n >= 0) {
    start.p_m = map.graph.node(n).position_m;
    start.source = "the first node of the graph's largest component";
  } else {
    return MakeError(ErrorCode::kInvalidArgument,
                     map_dir.string() + ": the map's graph has no edges");
  }
  return start;
}

instructions::MapView MakeMapView(const bundle::LoadedMap& map,
                                  const semantic::Ontology& ontology,
                                  const routing::RouteOptions& route) {
  instructions::MapView view;
  view.grid = &map.grid;
  view.graph = &map.graph;
  view.products = &map.products;
  view.product_zones = &map.product_zones;
  view.zones = map.has_zones ? &map.zones : nullptr;
  view.ontology = &ontology;
  view.route = route;
  return view;
}

Result<ProductRoute> PrepareProductRoute(
    const instructions::MapView& view,
    const std::string& query,
    const RouteStart& start,
    const instructions::LandmarkOptions& landmarks) {
  ProductRoute out;
  GIST_ASSIGN_OR_RETURN(out.target,
                        instructions::FindRouteTarget(view, query, start.p_m));
  GIST_ASSIGN_OR_RETURN(
      out.prep,
      instructions::PrepareRoute(
          view, start.p_m, start.heading_deg, out.target, landmarks));
  return out;
}

nlohmann::json ToJson(const ProductRoute& route,
                      const RouteStart& start,
                      const std::string& method,
                      const std::string& instruction) {
  nlohmann::json lms = nlohmann::json::array();
  for (const auto& m : route.prep.landmarks)
    lms.push_back(instructions::ToJson(m));
  const instructions::RouteTarget& t = route.target;
  return nlohmann::json{
      {"method", method},
      {"instruction", instruction},
      {"target",
       {{"name", t.name},
        {"position_m", {t.position_m.x(), t.position_m.y()}},
        {"zone_estimate", t.zone_estimate},
        {"zone", t.zone_name},
        {"reason", t.reason}}},
      {"start",
       {{"position_m", {start.p_m.x(), start.p_m.y()}},
        {"heading_deg",
         start.heading_deg ? nlohmann::json(*start.heading_deg)
                           : nlohmann::json()},
        {"source", start.source}}},
      {"landmarks", lms},
      {"route", routing::ToJson(route.prep.route)}};
}

std::string ZoneIdAt(const bundle::LoadedMap& map, const Eigen::Vector2d& p_m) {
  if (!map.has_zones) return {};
  const int z = map.zones.ZoneAt(map.grid, p_m);
  return z >= 0 ? map.zones.zone_ids[z] : std::string();
}

nlohmann::json HypothesesJson(const localize::QueryResult& q,
                              const localize::PoseMap& pose_map,
                              const bundle::LoadedMap& map) {
  auto degrees = [](double rad) {
    double d = std::fmod(rad * 180.0 / std::numbers::pi, 360.0);
    return d < 0 ? d + 360.0 : d;
  };
  nlohmann::json hyps = nlohmann::json::array();
  for (const auto& h : q.top) {
    hyps.push_back({{"pose", h.pose},
                    {"x_m", h.p_m.x()},
                    {"y_m", h.p_m.y()},
                    {"heading_deg", degrees(h.heading_rad)},
                    {"score", h.score},
                    {"zone", ZoneIdAt(map, h.p_m)},
                    {"sees", pose_map.Text(h.pose)}});
  }
  return hyps;
}

}  // namespace gist::harness
