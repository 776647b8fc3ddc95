#include "map_scoring.h"

#include "gist/common/strings.h"
#include "gist/generators/store_generator.h"
#include "gist/io/atomic_file.h"
#include "gist/metrics/occupancy_metrics.h"
#include "gist/metrics/topology_metrics.h"
#include "gist/reports/map_figures.h"
#include "gist/scenes/scene.h"

namespace gist::harness {

Result<std::string> ScoreMapAgainstTruth(
    const std::filesystem::path& dir,
    const std::filesystem::path& scene_json,
    const bundle::MapParameters& params,
    const map::OccupancyGrid& built,
    const topology::Topology& topology) {
  GIST_ASSIGN_OR_RETURN(scenes::Scene scene, scenes::ReadScene(scene_json));
  GIST_ASSIGN_OR_RETURN(generators::StoreSpec spec,
                        generators::StoreSpecFromJson(
                            scene.spec, scene_json.string() + ": spec"));
  GIST_ASSIGN_OR_RETURN(generators::GeneratedStore store,
                        generators::GenerateStore(spec, scene.seed));
  if (scenes::SceneToText(store.scene) != scenes::SceneToText(scene)) {
    return FailedPrecondition(
        scene_json.string() +
        ": the store generated from its spec and seed differs from it (made "
        "by another version of the generator?); no ground-truth raster to "
        "score against");
  }
  const metrics::OccupancyScore occupancy =
      metrics::ScoreOccupancy(built, store.occupancy);
  const metrics::TopologyScore topo = metrics::ScoreTopology(
      topology.graph, scene.aisle_graph, store.occupancy);
  const std::vector<metrics::ScenarioScore> rows =
      metrics::ScoreScenarios(topology.graph, built, scene, params.route);
  const metrics::ScenarioSummary summary = metrics::Summarise(rows);

  nlohmann::json scenario_rows = nlohmann::json::array();
  for (const auto& r : rows) scenario_rows.push_back(metrics::ToJson(r));
  const nlohmann::json doc = {
      {"format_version", 1},
      {"scene", {{"preset", scene.preset}, {"seed", scene.seed}}},
      {"occupancy", metrics::ToJson(occupancy)},
      {"topology", metrics::ToJson(topo)},
      {"scenarios",
       {{"summary", metrics::ToJson(summary)},
        {"rows", std::move(scenario_rows)}}},
  };
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "metrics.json", doc.dump(1) + "\n"));

  std::vector<reports::LabelledRoute> routes;
  routing::Router router;
  for (const auto& r : rows) {
    auto route = router.Route(
        topology.graph, built, scene.entrance.p_m, r.product_m, params.route);
    if (!route) continue;
    routes.push_back({r.id, *std::move(route), r.product_m});
  }
  GIST_RETURN_IF_ERROR(io::WriteImageAtomic(
      dir / "routes.png",
      reports::DrawRoutesFigure(
          built,
          topology.graph,
          routes,
          StrFormat("%s seed %llu: the %zu scenarios from the entrance",
                    scene.preset.c_str(),
                    static_cast<unsigned long long>(scene.seed),
                    rows.size()))));
  return StrFormat(
      "free IoU %.3f, occupied IoU %.3f, aisle coverage %.1f %%, %d edges "
      "through obstacles, %d/%d scenarios routed, mean reach %.2f m (%.2f m "
      "without virtual nodes)",
      occupancy.free.iou,
      occupancy.occupied.iou,
      100.0 * topo.coverage,
      topo.edges_through_obstacles,
      summary.routed,
      summary.scenarios,
      summary.mean_reach_m,
      summary.mean_reach_no_virtual_m);
}

}  // namespace gist::harness
