// The map bundle's geometric part, as `gist map` writes it and `gist route`
// reads it:
//
//   MAP/map.json          format_version, the capture, the parameters used,
//                         occupancy and topology statistics, the graph
//   MAP/occupancy.pgm     ROS map_server map (254 free, 0 occupied, 205
//   MAP/occupancy.yaml      unknown; origin = lower-left pixel)
//   MAP/graph.geojson     nav2 Route Server graph
//   MAP/graph.graphml     the same graph for networkx / Gephi / yEd
//
// Later stages (products, zones, pose map) add their fields and files; the
// harness adds figures and, for simulated captures, metrics.json.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_builder.h"
#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/topology/graph.h"
#include "gist/topology/topology_builder.h"

namespace gist::bundle {

inline constexpr int kMapFormatVersion = 1;

// Every option of the geometric pipeline, grouped as in map.json.
struct MapParameters {
  map::OccupancyOptions occupancy;
  topology::TopologyOptions topology;
  routing::RouteOptions route;
};

// {"occupancy": {...}, "topology": {...}, "route": {...}} with defaults.
nlohmann::json DefaultMapConfig();
nlohmann::json ToJson(const MapParameters& params);
// Strict; `source` names the file or "map options".
Result<MapParameters> MapParametersFromJson(const nlohmann::json& j,
                                            const std::string& source);

// Writes the bundle's files into `dir` (each atomically).
Status WriteMapBundle(const std::filesystem::path& dir,
                      const std::string& capture_dir,
                      const capture::Capture& capture,
                      const MapParameters& params,
                      const map::OccupancyBuild& occupancy,
                      const topology::Topology& topology);

// A bundle read back for routing.
struct LoadedMap {
  MapParameters params;
  map::OccupancyGrid grid;
  topology::Graph graph;
};
Result<LoadedMap> ReadMapBundle(const std::filesystem::path& dir);

}  // namespace gist::bundle
