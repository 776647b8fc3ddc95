#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gist/common/json_eigen.h"
#include "gist/generators/store_generator.h"
#include "gist/io/atomic_file.h"

namespace gist::generators {
namespace {

// RFC 4180 quoting for names with commas or quotes ("Mother's Recipe Pickle").
std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string ScenariosCsv(const scenes::Scene& scene) {
  std::ostringstream os;
  // drawn: picked at random after stocking (no paper reference; its
  // paper_* columns are 0).
  os << "id,target,paper_distance_m,paper_turns,distance_m,turns,within_"
        "tolerance,in_zone,drawn\n";
  for (const auto& s : scene.scenarios) {
    os << s.id << "," << Csv(s.target) << "," << Fixed(s.paper_distance_m, 1)
       << "," << s.paper_turns << "," << Fixed(s.distance_m, 2) << ","
       << s.turns << "," << (s.within_tolerance ? "true" : "false") << ","
       << (s.in_zone ? "true" : "false") << "," << (s.drawn ? "true" : "false")
       << "\n";
  }
  return os.str();
}

std::string ProductsCsv(const scenes::Scene& scene,
                        const scenes::Catalogue& catalogue) {
  std::ostringstream os;
  os << "sku_id,name,brand,category,zone,fixture,face,level,facings,x_m,y_m,z_"
        "m\n";
  for (const auto& p : scene.placements) {
    const scenes::Sku* sku = catalogue.Find(p.sku_id);
    os << p.sku_id << "," << Csv(sku ? sku->name : "") << ","
       << Csv(sku ? sku->brand : "") << "," << (sku ? sku->category : "") << ","
       << p.zone << "," << p.fixture_id << "," << p.face << "," << p.level
       << "," << p.facings << "," << Fixed(p.position_m.x(), 3) << ","
       << Fixed(p.position_m.y(), 3) << "," << Fixed(p.position_m.z(), 3)
       << "\n";
  }
  return os.str();
}

}  // namespace

Status WriteStore(const GeneratedStore& store,
                  const std::filesystem::path& out_dir) {
  GIST_ASSIGN_OR_RETURN(
      auto stage, io::StagedDirectory::Create(out_dir, {.kind = "store"}));
  const auto& dir = stage.path();
  const scenes::Scene& scene = store.scene;
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "scene.json", scenes::SceneToText(scene)));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
      dir / "catalogue.json",
      scenes::CatalogueToJson(store.catalogue).dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "scenarios.csv", ScenariosCsv(scene)));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
      dir / "products.csv", ProductsCsv(scene, store.catalogue)));
  nlohmann::json graph = scenes::SceneToJson(scene)["aisle_graph"];
  graph["format_version"] = 1;
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "aisle_graph.json", graph.dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(map::WriteRosMap(store.occupancy, dir, "occupancy"));

  // zones.png: zone index + 1 per cell (0 none), top row first like the PGM;
  // zones.json the legend.
  cv::Mat zones;
  cv::flip(store.zone_raster, zones, 0);
  GIST_RETURN_IF_ERROR(io::WriteImageAtomic(dir / "zones.png", zones));
  nlohmann::json legend;
  legend["format_version"] = 1;
  legend["image"] = "zones.png";
  legend["resolution"] = store.occupancy.resolution_m();
  legend["origin"] = store.occupancy.origin_m();
  legend["values"] = nlohmann::json::array();
  for (size_t z = 0; z < scene.zones.size(); ++z) {
    legend["values"].push_back({{"value", z + 1},
                                {"zone", scene.zones[z].id},
                                {"name", scene.zones[z].name}});
  }
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "zones.json", legend.dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(io::WriteImageAtomic(
      dir / "store.png", DrawStoreFigure(scene, store.catalogue)));
  return stage.Commit();
}

}  // namespace gist::generators
