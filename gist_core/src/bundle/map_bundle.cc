#include "gist/bundle/map_bundle.h"

#include <cmath>
#include <numbers>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "gist/topology/graph_io.h"

namespace gist::bundle {
namespace fs = std::filesystem;

nlohmann::json DefaultMapConfig() { return ToJson(MapParameters{}); }

nlohmann::json ToJson(const MapParameters& p) {
  return {{"pose_refinement", map::ToJson(p.pose_refinement)},
          {"occupancy", map::ToJson(p.occupancy)},
          {"topology", topology::ToJson(p.topology)},
          {"route", routing::ToJson(p.route)},
          {"semantic", semantic::ToJson(p.semantic)}};
}

Result<MapParameters> MapParametersFromJson(const nlohmann::json& j,
                                            const std::string& source) {
  MapParameters p;
  JsonReader r(j, source);
  const nlohmann::json& refinement = r.Object("pose_refinement");
  const nlohmann::json& occupancy = r.Object("occupancy");
  const nlohmann::json& topology = r.Object("topology");
  const nlohmann::json& route = r.Object("route");
  const nlohmann::json& sem = r.Object("semantic");
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_ASSIGN_OR_RETURN(
      p.pose_refinement,
      map::PoseRefinementOptionsFromJson(refinement, "pose_refinement"));
  GIST_ASSIGN_OR_RETURN(p.occupancy,
                        map::OccupancyOptionsFromJson(occupancy, "occupancy"));
  GIST_ASSIGN_OR_RETURN(
      p.topology, topology::TopologyOptionsFromJson(topology, "topology"));
  GIST_ASSIGN_OR_RETURN(p.route, routing::RouteOptionsFromJson(route, "route"));
  GIST_ASSIGN_OR_RETURN(p.semantic,
                        semantic::SemanticOptionsFromJson(sem, "semantic"));
  return p;
}

namespace {

nlohmann::json StartToJson(const MapStart& start) {
  return {{"position_m", {start.position_m.x(), start.position_m.y()}},
          {"heading_deg",
           start.heading_deg ? nlohmann::json(*start.heading_deg)
                             : nlohmann::json()},
          {"source", "the capture's first pose"}};
}

Result<MapStart> StartFromJson(const nlohmann::json& j,
                               const std::string& source) {
  if (!j.is_object()) return ParseError(source + ": must be an object");
  // heading_deg is a number or null (no heading).
  nlohmann::json rest = j;
  rest.erase("heading_deg");
  MapStart start;
  std::vector<double> position;
  std::string from;
  JsonReader r(rest, source);
  r.Required("position_m", position);
  r.Optional("source", from);
  if (r.ok() && position.size() != 2) r.Fail("position_m", "must be [x, y]");
  for (double v : position) {
    if (r.ok() && !std::isfinite(v)) r.Fail("position_m", "must be finite");
  }
  GIST_RETURN_IF_ERROR(r.Finish());
  if (const auto h = j.find("heading_deg"); h != j.end() && !h->is_null()) {
    if (!h->is_number() || !std::isfinite(h->get<double>()))
      return ParseError(source + ".heading_deg: must be a number or null");
    start.heading_deg = h->get<double>();
  }
  start.position_m = {position[0], position[1]};
  return start;
}

}  // namespace

MapStart StartOf(const capture::Capture& capture) {
  MapStart start;
  if (capture.size() == 0) return start;
  const Eigen::Isometry3d& pose = capture.frame(0).world_T_camera;
  const map::Pose2 floor = map::FloorPose(pose);
  start.position_m = floor.translation();
  // A heading only for a camera that looked ahead (FloorPose falls back to
  // its x axis otherwise).
  if (map::LooksAcrossTheFloor(pose))
    start.heading_deg = floor.yaw * 180.0 / std::numbers::pi;
  return start;
}

namespace {

// The capture folder relative to the bundle, so the bundle reads the same
// from any working folder and moves with its capture (absolute when there is
// no relative path). `bundle_dir` may be the staging sibling of the final
// folder: the same parent, so the same relative path.
std::string CapturePathFromBundle(const std::string& capture_dir,
                                  const fs::path& bundle_dir) {
  std::error_code ec;
  const fs::path absolute = fs::absolute(capture_dir, ec);
  if (ec) return capture_dir;
  const fs::path relative =
      fs::relative(absolute, fs::absolute(bundle_dir), ec);
  if (ec || relative.empty()) return absolute.generic_string();
  return relative.generic_string();
}

}  // namespace

Status WriteMapBundle(const fs::path& dir,
                      const std::string& capture_dir,
                      const capture::Capture& capture,
                      const MapParameters& params,
                      const map::OccupancyBuild& occupancy,
                      const topology::Topology& topology,
                      const SemanticPart* semantic,
                      const map::PoseRefinement* refinement) {
  GIST_RETURN_IF_ERROR(map::WriteRosMap(occupancy.grid, dir, "occupancy"));
  nlohmann::json build = map::ToJson(occupancy);
  build.erase("seconds");  // map.json is byte-identical for equal inputs
  build.erase("options");  // under "parameters"
  nlohmann::json doc = {
      {"format_version", kMapFormatVersion},
      {"capture",
       {{"path", CapturePathFromBundle(capture_dir, dir)},
        {"frames", capture.size()},
        {"has_rgb", capture.has_rgb()},
        {"has_confidence", capture.has_confidence()}}},
      {"parameters", ToJson(params)},
      {"start", StartToJson(StartOf(capture))},
      {"occupancy",
       {{"map", "occupancy.yaml"},
        {"resolution_m", occupancy.grid.resolution_m()},
        {"origin_m",
         {occupancy.grid.origin_m().x(), occupancy.grid.origin_m().y()}},
        {"width", occupancy.grid.width()},
        {"height", occupancy.grid.height()},
        {"build", std::move(build)}}},
      {"topology", {{"stats", topology::ToJson(topology.stats)}}},
      {"graph", topology::GraphToJson(topology.graph)},
  };
  if (semantic != nullptr && semantic->build != nullptr) {
    const semantic::SemanticBuild& b = *semantic->build;
    nlohmann::json mosaics = nlohmann::json::array();
    std::error_code ec;
    fs::create_directories(dir / "mosaics", ec);
    if (ec) {
      return IoError((dir / "mosaics").string() +
                     ": cannot create folder: " + ec.message());
    }
    for (const semantic::Mosaic& m : b.mosaics) {
      const std::string name = StrFormat("mosaics/mosaic_%03d.jpg", m.index);
      GIST_RETURN_IF_ERROR(io::WriteImageAtomic(dir / name, m.image));
      mosaics.push_back(name);
    }
    doc["semantic"] = {
        {"embedder", semantic->embedder},
        {"detector", semantic->detector},
        {"labeler", semantic->labeler},
        {"back_end_options", semantic->sensors},
        {"keyframes", b.keyframes.keyframes},
        {"mosaics", std::move(mosaics)},
        {"stats", semantic::StatsToJson(b)},
        {"unlabelled_tracks", semantic::UnlabelledTracksToJson(b.crops)}};
    doc["products"] = semantic::ProductsToJson(b.products);
    if (b.product_zones.size() == b.products.products.size()) {
      for (size_t i = 0; i < b.product_zones.size(); ++i)
        doc["products"][i]["zone"] = b.product_zones[i];
    }
    if (!b.zones.zone_ids.empty()) {
      doc["zones"] = semantic::ToJson(b.zones);
      doc["zones"]["raster"] = "zones_index.png";
      GIST_RETURN_IF_ERROR(
          semantic::WriteZoneIndexPng(b.zones, dir / "zones_index.png"));
    }
  }
  if (refinement != nullptr) {
    nlohmann::json stats = map::ToJson(*refinement);
    stats.erase("options");  // under "parameters"
    stats["trajectories"] = {{"odometry", "trajectory_odometry.tum"},
                             {"refined", "trajectory_refined.tum"}};
    doc["pose_refinement"] = std::move(stats);
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
        dir / "trajectory_odometry.tum",
        map::TumTrajectory(capture.frames(), refinement->raw)));
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
        dir / "trajectory_refined.tum",
        map::TumTrajectory(capture.frames(), refinement->refined)));
  }
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "map.json", doc.dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
      dir / "graph.geojson",
      topology::GraphToGeoJson(topology.graph, "map").dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
      dir / "graph.graphml", topology::GraphToGraphMl(topology.graph)));
  return Ok();
}

namespace {

// map.json's "occupancy" block describes the grid it was written with; a PGM
// or YAML that disagrees was replaced or edited after the fact.
Status CheckGridAgrees(const nlohmann::json& doc,
                       const map::OccupancyGrid& grid,
                       const fs::path& dir,
                       const std::string& source) {
  if (!doc.contains("occupancy")) return Ok();
  const nlohmann::json& o = doc["occupancy"];
  int64_t width = 0, height = 0;
  double resolution = 0;
  std::vector<double> origin;
  JsonReader r(o, "occupancy");
  r.Required("width", width);
  r.Required("height", height);
  r.Required("resolution_m", resolution);
  r.Required("origin_m", origin);
  if (!r.ok()) {
    GIST_RETURN_IF_ERROR(r.Finish());
  }
  const std::string grid_file = (dir / "occupancy.pgm").string();
  if (width != grid.width() || height != grid.height()) {
    return ParseError(StrFormat(
        "%s: %d × %d cells, but %s says occupancy is %lld × %lld: the grid "
        "was replaced or edited",
        grid_file.c_str(),
        grid.width(),
        grid.height(),
        source.c_str(),
        static_cast<long long>(width),
        static_cast<long long>(height)));
  }
  if (origin.size() != 2 || std::abs(resolution - grid.resolution_m()) > 1e-9 ||
      std::abs(origin[0] - grid.origin_m().x()) > 1e-6 ||
      std::abs(origin[1] - grid.origin_m().y()) > 1e-6) {
    return ParseError((dir / "occupancy.yaml").string() +
                      ": resolution or origin differs from " + source +
                      " occupancy: the grid was replaced or edited");
  }
  return Ok();
}

// GraphFromJson recomputes lengths from the nodes; a stored length that is
// not a positive finite number is a corrupt file, not a value to ignore.
Status CheckEdgeLengths(const nlohmann::json& graph,
                        const std::string& source) {
  if (!graph.is_object() || !graph.contains("edges") ||
      !graph["edges"].is_array())
    return Ok();  // GraphFromJson reports it
  const nlohmann::json& edges = graph["edges"];
  for (size_t i = 0; i < edges.size(); ++i) {
    if (!edges[i].is_object() || !edges[i].contains("length_m")) continue;
    const nlohmann::json& l = edges[i]["length_m"];
    if (!l.is_number() || !std::isfinite(l.get<double>()) ||
        !(l.get<double>() > 0)) {
      return ParseError(
          StrFormat("%s.edges[%zu].length_m = %s: must be a "
                    "positive number of metres",
                    source.c_str(),
                    i,
                    l.dump().c_str()));
    }
  }
  return Ok();
}

}  // namespace

Result<LoadedMap> ReadMapBundle(const fs::path& dir) {
  GIST_RETURN_IF_ERROR(io::CheckFolder(dir, "map bundle folder"));
  const fs::path path = dir / "map.json";
  if (!fs::exists(path)) {
    return NotFound(path.string() +
                    ": no such file (is this a folder written by gist map?)");
  }
  GIST_ASSIGN_OR_RETURN(nlohmann::json doc, ReadJsonFile(path.string()));
  const std::string source = path.string();
  if (!doc.is_object() || !doc.contains("format_version") ||
      !doc["format_version"].is_number_integer()) {
    return ParseError(source + ": format_version missing");
  }
  const int64_t version = doc["format_version"].get<int64_t>();
  if (version < 1 || version > kMapFormatVersion) {
    return ParseError(source + ": format_version " + std::to_string(version) +
                      " is not supported (this build reads 1 to " +
                      std::to_string(kMapFormatVersion) + ")");
  }
  LoadedMap out;
  out.format_version = static_cast<int>(version);
  if (!doc.contains("parameters") || !doc.contains("graph")) {
    return ParseError(source + ": needs \"parameters\" and \"graph\"");
  }
  GIST_ASSIGN_OR_RETURN(
      out.params,
      MapParametersFromJson(doc["parameters"], source + ": parameters"));
  GIST_ASSIGN_OR_RETURN(
      out.graph, topology::GraphFromJson(doc["graph"], source + ": graph"));
  GIST_ASSIGN_OR_RETURN(
      out.grid,
      map::ReadRosMap(dir / "occupancy.yaml", {.gist_values_only = true}));
  GIST_RETURN_IF_ERROR(CheckGridAgrees(doc, out.grid, dir, source));
  GIST_RETURN_IF_ERROR(CheckEdgeLengths(doc["graph"], source + ": graph"));
  if (doc.contains("start")) {
    GIST_ASSIGN_OR_RETURN(out.start,
                          StartFromJson(doc["start"], source + ": start"));
  }
  if (doc.contains("products")) {
    out.has_products = true;
    std::vector<nlohmann::json> entries(doc["products"].begin(),
                                        doc["products"].end());
    for (auto& e : entries) {
      if (e.is_object() && e.contains("zone")) {
        out.product_zones.push_back(e.value("zone", ""));
      } else {
        out.product_zones.push_back("");
      }
    }
    nlohmann::json stripped = nlohmann::json::array();
    for (auto& e : entries) {
      if (e.is_object()) e.erase("zone");
      stripped.push_back(e);
    }
    GIST_ASSIGN_OR_RETURN(
        out.products,
        semantic::ProductsFromJson(stripped, source + ": products"));
    for (const auto& p : out.products) {
      if (p.binding && p.binding->edge_id >= out.graph.num_edges()) {
        return ParseError(
            StrFormat("%s: products[%d].edge = %d: the graph "
                      "has %d edges",
                      source.c_str(),
                      p.id,
                      p.binding->edge_id,
                      out.graph.num_edges()));
      }
    }
  }
  if (doc.contains("zones")) {
    const nlohmann::json& z = doc["zones"];
    if (!z.is_object() || !z.contains("zones") || !z["zones"].is_array())
      return ParseError(source + ": zones: needs a \"zones\" list");
    const std::string raster = z.value("raster", "zones_index.png");
    GIST_ASSIGN_OR_RETURN(
        cv::Mat labels,
        semantic::ReadZoneIndexPng(dir / raster,
                                   static_cast<int>(z["zones"].size())));
    nlohmann::json body = z;
    body.erase("raster");
    GIST_ASSIGN_OR_RETURN(
        out.zones, semantic::ZoneMapFromJson(body, labels, source + ": zones"));
    out.has_zones = true;
  }
  return out;
}

}  // namespace gist::bundle
