// The map bundle's geometric part, as `gist map` writes it and `gist route`
// reads it:
//
//   MAP/map.json          format_version, the capture, the parameters used,
//                         occupancy and topology statistics, the graph
//   MAP/occupancy.pgm     ROS map_server map (254 free, 0 occupied, 205
//   MAP/occupancy.yaml      unknown; origin = lower-left pixel)
//   MAP/graph.geojson     nav2 Route Server graph
//   MAP/graph.graphml     the same graph for networkx / Gephi / yEd
//   MAP/trajectory_odometry.tum, MAP/trajectory_refined.tum
//                         camera-to-world per frame as the capture's
//                         odometry has it and after pose refinement (TUM
//                         RGB-D format, for evo and the TUM scripts)
//   MAP/mosaics/          the labeller's 5×5 mosaics (mosaic_000.jpg, ...)
//                         when the semantic stages ran
//   MAP/zones_index.png   the zone raster (uint16 zone index + 1, 0 none;
//                         top row first like the PGM), map.json "zones"
//
// map.json "start" is where the walk began (the capture's first pose, after
// refinement), the default start of routes and searches on the map.
// map.json format 2 adds "semantic" (back ends, statistics) and "products"
// (the product map); format 1 bundles (geometry only) still load. Later
// stages (zones, pose map) add their fields and files; the harness adds
// figures and, for simulated captures, metrics.json.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_builder.h"
#include "gist/map/occupancy_grid.h"
#include "gist/map/pose_refinement.h"
#include "gist/routing/route.h"
#include "gist/semantic/product_map.h"
#include "gist/semantic/semantic_map.h"
#include "gist/topology/graph.h"
#include "gist/topology/topology_builder.h"

namespace gist::bundle {

// 3: capture.path is relative to the bundle folder (or absolute); 1 and 2
// wrote it as given to `gist map`, relative to its working folder.
inline constexpr int kMapFormatVersion = 3;

// Every option of the geometric pipeline, grouped as in map.json.
struct MapParameters {
  map::PoseRefinementOptions pose_refinement;
  map::OccupancyOptions occupancy;
  topology::TopologyOptions topology;
  routing::RouteOptions route;
  semantic::SemanticOptions semantic;
};

// {"pose_refinement": {...}, "occupancy": {...}, "topology": {...},
// "route": {...}, "semantic": {...}} with defaults.
nlohmann::json DefaultMapConfig();
nlohmann::json ToJson(const MapParameters& params);
// Strict; `source` names the file or "map options".
Result<MapParameters> MapParametersFromJson(const nlohmann::json& j,
                                            const std::string& source);

// The semantic stages' output and which back ends made it.
struct SemanticPart {
  const semantic::SemanticBuild* build = nullptr;
  std::string embedder;  // FrameEmbedder::name()
  std::string detector;  // Detector::name()
  std::string labeler;   // Labeler::name()
  // Options of the back ends that are not core parameters (the simulated
  // sensors' models), recorded as given; may be null.
  nlohmann::json sensors;
};

// Writes the bundle's files into `dir` (each atomically). `semantic` may be
// null (geometry only: a capture without RGB, or no detector). With
// `refinement`, map.json gets its statistics ("pose_refinement") and the
// bundle the odometry's and the refined trajectories in TUM format
// (trajectory_odometry.tum, trajectory_refined.tum).
Status WriteMapBundle(const std::filesystem::path& dir,
                      const std::string& capture_dir,
                      const capture::Capture& capture,
                      const MapParameters& params,
                      const map::OccupancyBuild& occupancy,
                      const topology::Topology& topology,
                      const SemanticPart* semantic,
                      const map::PoseRefinement* refinement = nullptr);

// Where the map's capture began, in the map frame: the default start of a
// walk on the map (a scan starts at the door). From the first frame's pose
// (map::FloorPose); no heading when the camera looked straight up or down.
struct MapStart {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  std::optional<double> heading_deg;  // counter-clockwise from +x
};
MapStart StartOf(const capture::Capture& capture);

// A bundle read back for routing and search.
struct LoadedMap {
  int format_version = kMapFormatVersion;
  MapParameters params;
  map::OccupancyGrid grid;
  topology::Graph graph;
  bool has_products = false;  // the semantic stages ran
  std::vector<semantic::Product> products;
  std::vector<std::string> product_zones;  // parallel to products; "" none
  bool has_zones = false;
  semantic::ZoneMap zones;
  // Absent in bundles written before map.json had "start".
  std::optional<MapStart> start;
};
Result<LoadedMap> ReadMapBundle(const std::filesystem::path& dir);

}  // namespace gist::bundle
