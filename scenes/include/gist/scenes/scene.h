// The scene contract: what a generated store is (scene.json), written by
// generators/ and read by renderers and metrics. Ground truth: gist_core never
// includes this header.
//
// Plan frame: metres on the floor. Origin at the outer lower-left corner of the
// store outline, +x along the front (entrance) wall, +y into the store, heights
// as z up from the floor. The ARKit-style world frame of captures (+y up) is
// world = (x, z, -y); the ROS map frame equals the plan frame.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"

namespace gist::scenes {

inline constexpr int kSceneFormatVersion = 1;

enum class FixtureType {
  kWallShelf,  // single-sided shelving against a perimeter wall
  kGondola,    // double-sided island shelving between aisles
  kEndCap,     // the short display at a gondola's end, facing the cross-aisle
  kProduceTable,  // low table of loose produce
  kProduceBin,    // low bin of loose produce
  kCooler,        // upright glass-door refrigerator (dairy)
  kFreezer,       // upright glass-door freezer
  kCheckout,      // checkout counter near the entrance
  kRack,          // warehouse pallet racking
  kRail,          // an unstocked barrier (entry rail, lane end)
};

// One stocked side of a fixture: the segment a→b on the fixture's outline,
// with the aisle on the side of `normal`.
struct ShelfFace {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  Eigen::Vector2d normal =
      Eigen::Vector2d::UnitY();  // unit, pointing into the aisle
  std::string zone;              // ground-truth zone of what it holds
};

// Axis-aligned in the plan frame (stores are laid out on a grid).
struct Fixture {
  std::string id;  // "F012"
  FixtureType type = FixtureType::kGondola;
  std::string name;  // "gondola 3 (front half)", for figures and logs
  Eigen::Vector2d min_m = Eigen::Vector2d::Zero();  // footprint lower-left
  Eigen::Vector2d max_m = Eigen::Vector2d::Zero();  // footprint upper-right
  double height_m = 1.9;
  std::vector<double>
      shelf_heights_m;  // top surface of each level, bottom first
  std::vector<ShelfFace> faces;
};

// A run of facings of one SKU on one shelf level of one face.
struct Placement {
  std::string sku_id;
  std::string fixture_id;
  int face = 0;           // index into the fixture's faces
  int level = 0;          // 0 = bottom shelf
  double offset_m = 0.0;  // start of the run along the face, from face.a
  int facings = 1;
  double width_m = 0.1;  // of the whole run
  // Centre of the run's front, plan x,y and height z above the floor.
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  std::string zone;  // ground-truth zone of the product
};

enum class ClutterType { kCart, kCrateStack, kPromoDisplay, kWallSection };

// Things a visual-sequence baseline latches onto but which move or change.
struct Clutter {
  std::string id;
  ClutterType type = ClutterType::kCart;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d size_m =
      Eigen::Vector2d::Ones();  // footprint (wall sections: length × 0)
  double yaw_rad = 0.0;
  double height_m = 1.0;
  Rgb color{200, 40, 40};
  bool transient = true;
};

struct Zone {
  std::string id;    // "lentils_beans_pulses"
  std::string name;  // "Lentils, beans & pulses"
  Rgb color{128, 128, 128};
};

// The aisle-centreline graph: nodes at intersections and dead ends, edges
// along aisle centrelines. Routes and the topology GIST extracts are measured
// against it.
struct AisleGraph {
  struct Node {
    int id = 0;
    Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
    std::string kind;  // "junction", "end", "entrance"
  };
  struct Edge {
    int a = 0;
    int b = 0;
    double length_m = 0.0;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
};

struct Pose2 {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;  // heading, counter-clockwise from +x
};

// One of the paper's navigation scenarios placed in this store.
struct Scenario {
  std::string id;      // "s01"
  std::string target;  // "Laxmi Chana Dal"
  std::string sku_id;
  double paper_distance_m = 0.0;
  int paper_turns = 0;
  double distance_m = 0.0;  // ground-truth walking route from the entrance
  int turns = 0;
  bool within_tolerance = false;
  bool in_zone = true;  // placed within its category's zone
  // Drawn at random among the stocked products after stocking (a scenario
  // set's "draw"), so the store was not fitted to it: there is no paper
  // reference (paper_distance_m and paper_turns are 0), and the reference a
  // map's route is held to is the ground-truth route (distance_m, turns).
  // Absent in scene.json before this field existed: false.
  bool drawn = false;
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();  // where a shopper stands
  std::vector<Eigen::Vector2d> route_m;  // entrance → goal polyline
};

// A target of the paper's formative probe.
struct Probe {
  std::string target;  // "Ragi"
  std::string sku_id;
  bool bottom_shelf = false;  // placed on level 0
  bool isolated = false;      // placed away from its category's zone
};

struct Scene {
  int format_version = kSceneFormatVersion;
  std::string preset;
  uint64_t seed = 0;
  nlohmann::json spec;  // the store spec it was generated from, as given
  std::vector<Eigen::Vector2d> outline_m;  // store walls, counter-clockwise
  double wall_height_m = 3.0;
  Pose2 entrance;
  std::vector<Zone> zones;
  std::vector<Fixture> fixtures;
  std::vector<Placement> placements;
  std::vector<Clutter> clutter;
  AisleGraph aisle_graph;
  std::vector<Scenario> scenarios;
  std::vector<Probe> probes;
  std::string catalogue_file = "catalogue.json";  // beside scene.json

  // Outline bounding box.
  Eigen::Vector2d min_m() const;
  Eigen::Vector2d max_m() const;
  const Fixture* FindFixture(const std::string& id) const;
  const Zone* FindZone(const std::string& id) const;
};

std::string_view FixtureTypeName(FixtureType t);
std::string_view ClutterTypeName(ClutterType t);

nlohmann::json SceneToJson(const Scene& scene);
Result<Scene> SceneFromJson(const nlohmann::json& j, std::string_view source);
// Serialises exactly as the generator writes it (sorted keys, 1-space indent):
// byte-identical for equal scenes.
std::string SceneToText(const Scene& scene);
Result<Scene> ReadScene(const std::filesystem::path& path);

}  // namespace gist::scenes
