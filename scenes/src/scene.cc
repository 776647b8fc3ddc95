#include "gist/scenes/scene.h"

#include <algorithm>
#include <limits>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"

namespace gist::scenes {

NLOHMANN_JSON_SERIALIZE_ENUM(FixtureType,
                             {{FixtureType::kWallShelf, "wall_shelf"},
                              {FixtureType::kGondola, "gondola"},
                              {FixtureType::kEndCap, "end_cap"},
                              {FixtureType::kProduceTable, "produce_table"},
                              {FixtureType::kProduceBin, "produce_bin"},
                              {FixtureType::kCooler, "cooler"},
                              {FixtureType::kFreezer, "freezer"},
                              {FixtureType::kCheckout, "checkout"},
                              {FixtureType::kRack, "rack"},
                              {FixtureType::kRail, "rail"}})
NLOHMANN_JSON_SERIALIZE_ENUM(ClutterType,
                             {{ClutterType::kCart, "cart"},
                              {ClutterType::kCrateStack, "crate_stack"},
                              {ClutterType::kPromoDisplay, "promo_display"},
                              {ClutterType::kWallSection, "wall_section"}})

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ShelfFace, a, b, normal, zone)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(
    Fixture, id, type, name, min_m, max_m, height_m, shelf_heights_m, faces)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Placement,
                                   sku_id,
                                   fixture_id,
                                   face,
                                   level,
                                   offset_m,
                                   facings,
                                   width_m,
                                   position_m,
                                   zone)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(
    Clutter, id, type, center_m, size_m, yaw_rad, height_m, color, transient)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Zone, id, name, color)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(AisleGraph::Node, id, p_m, kind)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(AisleGraph::Edge, a, b, length_m)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(AisleGraph, nodes, edges)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Pose2, p_m, yaw_rad)
// By hand rather than by the macro: "drawn" is optional (scene.json files
// written before it existed read as false); every other key is required.
void to_json(nlohmann::json& j, const Scenario& s) {
  j = {{"id", s.id},
       {"target", s.target},
       {"sku_id", s.sku_id},
       {"paper_distance_m", s.paper_distance_m},
       {"paper_turns", s.paper_turns},
       {"distance_m", s.distance_m},
       {"turns", s.turns},
       {"within_tolerance", s.within_tolerance},
       {"in_zone", s.in_zone},
       {"drawn", s.drawn},
       {"goal_m", s.goal_m},
       {"route_m", s.route_m}};
}
void from_json(const nlohmann::json& j, Scenario& s) {
  j.at("id").get_to(s.id);
  j.at("target").get_to(s.target);
  j.at("sku_id").get_to(s.sku_id);
  j.at("paper_distance_m").get_to(s.paper_distance_m);
  j.at("paper_turns").get_to(s.paper_turns);
  j.at("distance_m").get_to(s.distance_m);
  j.at("turns").get_to(s.turns);
  j.at("within_tolerance").get_to(s.within_tolerance);
  j.at("in_zone").get_to(s.in_zone);
  s.drawn = j.contains("drawn") ? j.at("drawn").get<bool>() : false;
  j.at("goal_m").get_to(s.goal_m);
  j.at("route_m").get_to(s.route_m);
}
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(
    Probe, target, sku_id, bottom_shelf, isolated)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Scene,
                                   format_version,
                                   preset,
                                   seed,
                                   spec,
                                   outline_m,
                                   wall_height_m,
                                   entrance,
                                   zones,
                                   fixtures,
                                   placements,
                                   clutter,
                                   aisle_graph,
                                   scenarios,
                                   probes,
                                   catalogue_file)

// Literals, so the views never dangle (the JSON names above are the same).
std::string_view FixtureTypeName(FixtureType t) {
  switch (t) {
    case FixtureType::kWallShelf:
      return "wall_shelf";
    case FixtureType::kGondola:
      return "gondola";
    case FixtureType::kEndCap:
      return "end_cap";
    case FixtureType::kProduceTable:
      return "produce_table";
    case FixtureType::kProduceBin:
      return "produce_bin";
    case FixtureType::kCooler:
      return "cooler";
    case FixtureType::kFreezer:
      return "freezer";
    case FixtureType::kCheckout:
      return "checkout";
    case FixtureType::kRack:
      return "rack";
    case FixtureType::kRail:
      return "rail";
  }
  return "gondola";
}

std::string_view ClutterTypeName(ClutterType t) {
  switch (t) {
    case ClutterType::kCart:
      return "cart";
    case ClutterType::kCrateStack:
      return "crate_stack";
    case ClutterType::kPromoDisplay:
      return "promo_display";
    case ClutterType::kWallSection:
      return "wall_section";
  }
  return "cart";
}

Eigen::Vector2d Scene::min_m() const {
  Eigen::Vector2d lo =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& p : outline_m) lo = lo.cwiseMin(p);
  return outline_m.empty() ? Eigen::Vector2d::Zero() : lo;
}

Eigen::Vector2d Scene::max_m() const {
  Eigen::Vector2d hi =
      Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& p : outline_m) hi = hi.cwiseMax(p);
  return outline_m.empty() ? Eigen::Vector2d::Zero() : hi;
}

const Fixture* Scene::FindFixture(const std::string& id) const {
  auto it = std::find_if(fixtures.begin(),
                         fixtures.end(),
                         [&](const Fixture& f) { return f.id == id; });
  return it == fixtures.end() ? nullptr : &*it;
}

const Zone* Scene::FindZone(const std::string& id) const {
  auto it = std::find_if(
      zones.begin(), zones.end(), [&](const Zone& z) { return z.id == id; });
  return it == zones.end() ? nullptr : &*it;
}

nlohmann::json SceneToJson(const Scene& scene) { return scene; }

Result<Scene> SceneFromJson(const nlohmann::json& j, std::string_view source) {
  const std::string where(source);
  if (!j.is_object()) return ParseError(where + ": must be a JSON object");
  if (!j.contains("format_version") ||
      j["format_version"] != kSceneFormatVersion) {
    return InvalidArgument(where + ": format_version must be " +
                           std::to_string(kSceneFormatVersion));
  }
  try {
    return j.get<Scene>();
  } catch (const nlohmann::json::exception& e) {
    return ParseError(where + ": " + e.what());
  }
}

std::string SceneToText(const Scene& scene) {
  return SceneToJson(scene).dump(1) + "\n";
}

Result<Scene> ReadScene(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(auto j, ReadJsonFile(path.string()));
  return SceneFromJson(j, path.string());
}

}  // namespace gist::scenes
