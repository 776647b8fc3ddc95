#include "map_scoring.h"

#include <chrono>
#include <cmath>
#include <numbers>

#include "gist/common/strings.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/generators/store_generator.h"
#include "gist/io/atomic_file.h"
#include "gist/metrics/localization_metrics.h"
#include "gist/metrics/occupancy_metrics.h"
#include "gist/metrics/product_metrics.h"
#include "gist/metrics/topology_metrics.h"
#include "gist/metrics/trajectory_metrics.h"
#include "gist/metrics/zone_metrics.h"
#include "gist/reports/map_figures.h"
#include "gist/reports/sweep_figure.h"
#include "gist/scenes/scene.h"
#include "gist/semantic/tracks.h"
#include "scoring/evaluators.h"
#include "tasks/grading.h"
#include "tasks/submission.h"

namespace gist::harness {
namespace {

// SKU recall against labeller calls for both crop strategies over the same
// detections (issue 25): the paper's rule at 1–4 crops per keyframe and
// pass, the tracks at a range of labeller-call budgets. Labelled by a fresh
// simulated labeller at the run's options; each point is labelled, placed
// and scored like the map.
struct CurvePoint {
  std::string strategy;
  int setting = 0;  // crops_per_pass (paper) or max_labeler_calls (tracks)
  int calls = 0;
  metrics::ProductScore score;
};

Result<std::vector<CurvePoint>> RecallAgainstCalls(
    const semantic::SemanticBuild& semantic,
    const bundle::MapParameters& params,
    const capture::Capture& capture,
    const map::OccupancyGrid& built,
    double floor_height_m,
    const std::filesystem::path& capture_dir,
    const nlohmann::json& sensors,
    uint64_t sensor_seed,
    const std::vector<int>& record_truth,
    const scenes::Scene& scene,
    const scenes::Catalogue& catalogue,
    const topology::Graph& graph) {
  const std::vector<semantic::DetectionRecord>& records =
      semantic.crops.records;
  const int cells = params.semantic.mosaics.grid * params.semantic.mosaics.grid;
  GIST_ASSIGN_OR_RETURN(
      auto labeler_options,
      generators::SimulatedLabelerOptionsFromJson(
          sensors.value("simulated_labeler", nlohmann::json::object()),
          "simulated_labeler"));
  std::vector<CurvePoint> out;
  // Labels, places and scores crops made of records (record index each).
  // The tracks over the records (the map's own under kTracks), as a stage
  // for the second labelling round.
  semantic::CropStage stage;
  stage.strategy = semantic::CropStrategy::kTracks;
  stage.records = records;
  stage.tracks = semantic.crops.tracks;
  if (semantic.crops.strategy != semantic::CropStrategy::kTracks) {
    GIST_ASSIGN_OR_RETURN(
        stage.tracks, semantic::BuildTracks(records, params.semantic.tracks));
  }
  auto score = [&](const std::vector<int>& chosen,
                   const std::vector<int>& tracks,
                   int budget) -> Result<CurvePoint> {
    std::vector<semantic::Crop> crops;
    metrics::CropTruth truth;
    for (size_t i = 0; i < chosen.size(); ++i) {
      semantic::Crop c = semantic::CropOfRecord(records[chosen[i]]);
      c.track = tracks.empty() ? -1 : tracks[i];
      c.record = chosen[i];  // for the truth below
      crops.push_back(std::move(c));
    }
    std::vector<semantic::Mosaic> mosaics;
    for (size_t i = 0; i < crops.size(); ++i) {
      if (i % cells == 0) {
        mosaics.emplace_back();
        mosaics.back().index = static_cast<int>(mosaics.size()) - 1;
      }
      mosaics.back().crops.push_back(static_cast<int>(i));
      mosaics.back().cells.push_back(cv::Rect());
    }
    GIST_ASSIGN_OR_RETURN(auto labeler,
                          generators::MakeSimulatedLabeler(
                              capture_dir, labeler_options, sensor_seed));
    GIST_ASSIGN_OR_RETURN(
        auto labels,
        semantic::LabelMosaics(mosaics, crops, *labeler, NullProgress()));
    if (!tracks.empty()) {
      semantic::SemanticOptions o = params.semantic;
      o.tracks.max_labeler_calls = budget;
      GIST_RETURN_IF_ERROR(semantic::LabelDoubtfulAnswersAgain(capture,
                                                               stage,
                                                               o,
                                                               false,
                                                               *labeler,
                                                               &crops,
                                                               &mosaics,
                                                               &labels,
                                                               NullProgress()));
    }
    for (const semantic::Crop& c : crops)
      truth.placement.push_back(record_truth[static_cast<size_t>(c.record)]);
    GIST_ASSIGN_OR_RETURN(auto located,
                          semantic::LocateProducts(capture,
                                                   built,
                                                   floor_height_m,
                                                   crops,
                                                   labels,
                                                   params.semantic.products));
    CurvePoint p;
    p.calls = static_cast<int>(mosaics.size());
    p.score = metrics::ScoreProducts(located, graph, truth, scene, catalogue);
    return p;
  };
  // Paper: records of one frame and pass are contiguous.
  for (int k = 1; k <= 4; ++k) {
    std::vector<int> chosen;
    for (size_t a = 0; a < records.size();) {
      size_t b = a;
      while (b < records.size() && records[b].frame == records[a].frame &&
             records[b].pass == records[a].pass)
        ++b;
      const std::vector<semantic::DetectionRecord> group(
          records.begin() + static_cast<std::ptrdiff_t>(a),
          records.begin() + static_cast<std::ptrdiff_t>(b));
      for (int i : semantic::PaperCropOrder(group, k))
        chosen.push_back(static_cast<int>(a) + i);
      a = b;
    }
    std::sort(chosen.begin(), chosen.end());
    GIST_ASSIGN_OR_RETURN(CurvePoint p, score(chosen, {}, 0));
    p.strategy = "paper";
    p.setting = k;
    out.push_back(std::move(p));
  }
  const semantic::TrackSet& tracks = stage.tracks;
  for (int budget : {10, 20, 40, 80, 160, 320, 0}) {
    semantic::TrackOptions o = params.semantic.tracks;
    o.max_labeler_calls = budget;
    const semantic::TrackSelection sel =
        semantic::SelectTrackViews(records, tracks, o, cells);
    std::vector<semantic::TrackView> views = sel.views;
    std::sort(views.begin(), views.end(), [](const auto& a, const auto& b) {
      return a.record < b.record;
    });
    std::vector<int> chosen, track_of;
    for (const auto& v : views) {
      chosen.push_back(v.record);
      track_of.push_back(v.track);
    }
    GIST_ASSIGN_OR_RETURN(CurvePoint p, score(chosen, track_of, budget));
    p.strategy = "tracks";
    p.setting = budget;
    out.push_back(std::move(p));
    if (budget > 0 && p.calls < budget) break;  // the budget no longer binds
  }
  return out;
}

}  // namespace

Result<generators::GeneratedStore> RegenerateStore(
    const std::filesystem::path& scene_json) {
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
  return store;
}

Result<std::string> ScoreMapAgainstTruth(
    const std::filesystem::path& dir,
    const std::filesystem::path& scene_json,
    const bundle::MapParameters& params,
    const map::OccupancyGrid& built,
    const topology::Topology& topology,
    const semantic::SemanticBuild* semantic,
    const semantic::Ontology* ontology,
    const capture::Capture& capture,
    double floor_height_m,
    const std::filesystem::path& capture_dir,
    const nlohmann::json& sensors,
    uint64_t sensor_seed,
    const LlmScoring& llm,
    const map::PoseRefinement* refinement) {
  // Wall time of each part of the scoring, for timings.json (never
  // metrics.json, which stays byte-identical between runs).
  nlohmann::json parts_s = nlohmann::json::object();
  auto lap = [&parts_s,
              t = std::chrono::steady_clock::now()](const char* part) mutable {
    const auto now = std::chrono::steady_clock::now();
    parts_s[part] = std::chrono::duration<double>(now - t).count();
    t = now;
  };
  GIST_ASSIGN_OR_RETURN(generators::GeneratedStore store,
                        RegenerateStore(scene_json));
  const scenes::Scene& scene = store.scene;
  const metrics::OccupancyScore occupancy =
      metrics::ScoreOccupancy(built, store.occupancy);
  const metrics::TopologyScore topo = metrics::ScoreTopology(
      topology.graph, scene.aisle_graph, store.occupancy);
  const std::vector<metrics::ScenarioScore> rows =
      metrics::ScoreScenarios(topology.graph, built, scene, params.route);
  const metrics::ScenarioSummary summary = metrics::Summarise(rows);

  nlohmann::json scenario_rows = nlohmann::json::array();
  for (const auto& r : rows) scenario_rows.push_back(metrics::ToJson(r));
  nlohmann::json doc = {
      {"format_version", 1},
      {"scene", {{"preset", scene.preset}, {"seed", scene.seed}}},
      {"occupancy", metrics::ToJson(occupancy)},
      {"topology", metrics::ToJson(topo)},
      {"scenarios",
       {{"summary", metrics::ToJson(summary)},
        {"rows", std::move(scenario_rows)}}},
  };
  if (refinement != nullptr) {
    GIST_ASSIGN_OR_RETURN(const metrics::TruePoses truth_poses,
                          metrics::ReadTruePoses(capture_dir));
    GIST_ASSIGN_OR_RETURN(
        const metrics::TrajectoryError raw,
        metrics::ScoreTrajectory(refinement->raw, truth_poses.world_T_camera));
    GIST_ASSIGN_OR_RETURN(const metrics::TrajectoryError refined,
                          metrics::ScoreTrajectory(refinement->refined,
                                                   truth_poses.world_T_camera));
    GIST_ASSIGN_OR_RETURN(const metrics::ClosureScore closures,
                          metrics::ScoreClosures(refinement->closure_attempts,
                                                 truth_poses.world_T_camera));
    doc["trajectory"] = {{"refinement_enabled", refinement->options.enabled},
                         {"odometry", metrics::ToJson(raw)},
                         {"refined", metrics::ToJson(refined)},
                         {"closures", metrics::ToJson(closures)}};
    // The map's frame is the first pose's, so a map that is right in itself
    // but turned by the drift of the walk's first passes scores low on
    // the IoU above. Scored again with the gauge removed: the map rebuilt
    // on the refined poses moved by the ATE alignment, restricted to the
    // floor (a rotation about +y and a floor translation).
    const Eigen::Isometry3d& a = refined.truth_T_estimate;
    const double yaw = std::atan2(a.linear()(0, 2), a.linear()(0, 0));
    Eigen::Isometry3d gauge = Eigen::Isometry3d::Identity();
    gauge.linear() =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    gauge.translation() =
        Eigen::Vector3d(a.translation().x(), 0, a.translation().z());
    std::vector<Eigen::Isometry3d> aligned;
    aligned.reserve(refinement->refined.size());
    for (const auto& p : refinement->refined) aligned.push_back(gauge * p);
    GIST_ASSIGN_OR_RETURN(const capture::Capture aligned_capture,
                          capture.WithPoses(aligned));
    GIST_ASSIGN_OR_RETURN(
        const map::OccupancyBuild aligned_build,
        map::BuildOccupancy(aligned_capture, params.occupancy));
    nlohmann::json aligned_score = metrics::ToJson(
        metrics::ScoreOccupancy(aligned_build.grid, store.occupancy));
    aligned_score["alignment"] = {
        {"yaw_deg", yaw * 180.0 / std::numbers::pi},
        {"floor_translation_m", {a.translation().x(), -a.translation().z()}}};
    doc["occupancy_aligned"] = std::move(aligned_score);
    // The same graph moved by the alignment: aisle coverage and edges
    // through shelving with the gauge removed.
    doc["topology_aligned"] = metrics::ToJson(
        metrics::ScoreTopology(metrics::MovedGraph(topology.graph, gauge),
                               scene.aisle_graph,
                               store.occupancy));
  }
  lap("store_and_geometry");
  std::string product_summary, zone_summary;
  if (semantic != nullptr) {
    GIST_ASSIGN_OR_RETURN(
        scenes::Catalogue catalogue,
        scenes::ReadCatalogue(scene_json.parent_path() / scene.catalogue_file));
    GIST_ASSIGN_OR_RETURN(
        metrics::CropTruth truth,
        metrics::CropTruth::Load(capture_dir, semantic->crops.crops));
    const metrics::ProductScore score = metrics::ScoreProducts(
        semantic->products, topology.graph, truth, scene, catalogue);
    nlohmann::json products = metrics::ToJson(score);
    products["pipeline"] = semantic::StatsToJson(*semantic);
    // Sensitivity to the labeller's accuracy: the same keyframes, crops and
    // mosaics, labelled again and placed again.
    if (semantic->labels.size() == semantic->crops.crops.size()) {
      nlohmann::json rows_p = nlohmann::json::array();
      for (double p : {1.0, 0.9, 0.7}) {
        nlohmann::json lj =
            sensors.value("simulated_labeler", nlohmann::json::object());
        lj["accuracy"] = p;
        GIST_ASSIGN_OR_RETURN(auto lo,
                              generators::SimulatedLabelerOptionsFromJson(
                                  lj, "simulated_labeler"));
        GIST_ASSIGN_OR_RETURN(
            auto labeler,
            generators::MakeSimulatedLabeler(capture_dir, lo, sensor_seed));
        GIST_ASSIGN_OR_RETURN(auto labels,
                              semantic::LabelMosaics(semantic->mosaics,
                                                     semantic->crops.crops,
                                                     *labeler,
                                                     NullProgress()));
        GIST_ASSIGN_OR_RETURN(
            auto located,
            semantic::LocateProducts(capture,
                                     built,
                                     floor_height_m,
                                     semantic->crops.crops,
                                     labels,
                                     params.semantic.products));
        semantic::BindProducts(topology.graph, built, &located);
        nlohmann::json row = metrics::ToJson(metrics::ScoreProducts(
            located, topology.graph, truth, scene, catalogue));
        row["labeler_accuracy"] = p;
        rows_p.push_back(std::move(row));
      }
      products["labeler_sensitivity"] = std::move(rows_p);
    }
    lap("products_and_labeler_sensitivity");
    // Per-level coverage and the recall-vs-calls curves, over every
    // detection recorded (the same keyframes and detector for both
    // strategies).
    std::vector<semantic::Crop> detections;
    for (const semantic::DetectionRecord& d : semantic->crops.records)
      detections.push_back(semantic::CropOfRecord(d));
    GIST_ASSIGN_OR_RETURN(const metrics::CropTruth record_truth,
                          metrics::CropTruth::Load(capture_dir, detections));
    GIST_ASSIGN_OR_RETURN(const std::vector<metrics::LevelCoverage> coverage,
                          metrics::ScoreCoverage(capture_dir,
                                                 semantic->keyframes.keyframes,
                                                 detections,
                                                 score,
                                                 scene));
    products["coverage_by_level"] = metrics::ToJson(coverage);
    lap("coverage");
    if (!semantic->crops.records.empty()) {
      GIST_ASSIGN_OR_RETURN(const std::vector<CurvePoint> curve,
                            RecallAgainstCalls(*semantic,
                                               params,
                                               capture,
                                               built,
                                               floor_height_m,
                                               capture_dir,
                                               sensors,
                                               sensor_seed,
                                               record_truth.placement,
                                               scene,
                                               catalogue,
                                               topology.graph));
      nlohmann::json rows_c = nlohmann::json::array();
      reports::PlotSeries paper{"paper", {}, {}, {}, {}};
      reports::PlotSeries tracks{"tracks", {}, {}, {}, {}};
      for (const CurvePoint& p : curve) {
        const double recall = static_cast<double>(p.score.distinct_skus_found) /
                              std::max(1, p.score.skus_stocked);
        const double exact = static_cast<double>(p.score.label_exact) /
                             std::max(1, p.score.products_true);
        nlohmann::json levels = nlohmann::json::array();
        for (const auto& l : p.score.by_level) {
          levels.push_back(l.placements ? double(l.found) / l.placements : 0.0);
        }
        rows_c.push_back(
            {{"strategy", p.strategy},
             {p.strategy == "paper" ? "crops_per_pass" : "max_labeler_calls",
              p.setting},
             {"labeler_calls", p.calls},
             {"sku_recall", recall},
             {"placements_found", p.score.placements_found},
             {"recall_by_level", std::move(levels)},
             {"label_exact_share", exact},
             {"position_error_median_m", p.score.error_snapped.median_m}});
        reports::PlotSeries& series = p.strategy == "paper" ? paper : tracks;
        series.x.push_back(p.calls);
        series.mean.push_back(recall);
        series.low.push_back(recall);
        series.high.push_back(recall);
      }
      products["recall_vs_calls"] = std::move(rows_c);
      GIST_RETURN_IF_ERROR(io::WriteImageAtomic(
          dir / "recall_vs_calls.png",
          reports::DrawSweepPlot(
              {StrFormat("SKU recall vs labeller calls, %s seed %llu",
                         scene.preset.c_str(),
                         static_cast<unsigned long long>(scene.seed)),
               StrFormat("paper: 1-4 crops per keyframe; tracks: call "
                         "budgets; the map ran '%s'",
                         std::string(semantic::CropStrategyName(
                                         semantic->crops.strategy))
                             .c_str()),
               "labeller calls (5x5 mosaics)",
               "SKU recall",
               {}},
              {paper, tracks})));
    }
    doc["products"] = std::move(products);
    lap("recall_vs_calls");
    if (!semantic->zones.zone_ids.empty()) {
      std::vector<std::string> truth_ids;
      for (const auto& z : scene.zones) truth_ids.push_back(z.id);
      GIST_ASSIGN_OR_RETURN(metrics::ZoneScore zs,
                            metrics::ScoreZones(semantic->zones,
                                                built,
                                                store.occupancy,
                                                store.zone_raster,
                                                truth_ids));
      doc["zones"] = metrics::ToJson(zs);
      zone_summary = StrFormat(", zones: pixel accuracy %.1f %%, macro-F1 %.2f",
                               100.0 * zs.accuracy,
                               zs.macro_f1);
    }
    product_summary = StrFormat(
        ", products: %d entries, %d/%d placements found, labels exact %.0f "
        "%%, position error median %.2f m (raw %.2f m), side %.0f %%",
        score.products,
        score.placements_found,
        score.placements,
        100.0 * score.label_exact / std::max(1, score.products_true),
        score.error_snapped.median_m,
        score.error_raw.median_m,
        100.0 * score.side_correct / std::max(1, score.side_checked));
  }
  product_summary += zone_summary;
  lap("zones");

  ScoringContext sctx;
  sctx.out_dir = dir;
  sctx.capture_dir = capture_dir;
  sctx.scene_json = scene_json;
  sctx.store = &store;
  sctx.params = &params;
  sctx.built = &built;
  sctx.topology = &topology;
  sctx.semantic = semantic;
  sctx.ontology = ontology;
  sctx.capture = &capture;
  sctx.floor_height_m = floor_height_m;
  sctx.sensors = sensors;
  sctx.sensor_seed = sensor_seed;
  sctx.llm = llm;
  nlohmann::json timings = nlohmann::json::object();
  sctx.timings = &timings;
  tasks::Submission answers;
  answers.name = "GIST";
  answers.description =
      "gist map on the capture, with the simulated detector and labeller";
  sctx.answers = &answers;
  struct Evaluator {
    const char* key;
    Result<nlohmann::json> (*run)(const ScoringContext&);
  };
  for (const Evaluator& e : {Evaluator{"search", ScoreSearchQueries},
                             Evaluator{"localization", ScoreLocalization},
                             Evaluator{"instructions", ScoreInstructions}}) {
    GIST_ASSIGN_OR_RETURN(nlohmann::json block, e.run(sctx));
    if (!block.is_null()) doc[e.key] = std::move(block);
    lap(e.key);
  }
  // GIST's answers as a submission (MAP/submission/, what `gist tasks
  // submission` hands out), graded from the files as `gist score` grades
  // any system's.
  answers.occupancy = built;
  answers.graph = topology.graph;
  if (semantic != nullptr) {
    auto& products = answers.products.emplace();
    for (const semantic::Product& p : semantic->products.products) {
      if (!p.label.is_product || p.label.name.empty()) continue;
      products.push_back({p.label.name,
                          p.label.brand,
                          p.label.category,
                          p.position_m,
                          p.sharp});
    }
  }
  if (doc.contains("instructions") &&
      doc["instructions"].contains("scenarios")) {
    auto& texts = answers.instructions.emplace();
    for (const auto& row : doc["instructions"]["scenarios"]) {
      if (row.contains("gist") && row["gist"].contains("text"))
        texts[row["id"].get<std::string>()] = row["gist"]["text"];
    }
  }
  {
    const std::filesystem::path sub = dir / "submission";
    std::error_code ec;
    std::filesystem::remove_all(sub, ec);
    std::filesystem::create_directories(sub, ec);
    if (ec) {
      return IoError(sub.string() + ": cannot create folder: " + ec.message());
    }
    GIST_RETURN_IF_ERROR(tasks::WriteSubmission(answers, sub));
    GIST_ASSIGN_OR_RETURN(const tasks::TaskTruth task_truth,
                          tasks::LoadTaskTruth(capture_dir, dir, params.route));
    GIST_ASSIGN_OR_RETURN(const tasks::TaskIds ids, tasks::IdsOf(task_truth));
    GIST_ASSIGN_OR_RETURN(const tasks::Submission read,
                          tasks::ReadSubmission(sub, ids));
    GIST_ASSIGN_OR_RETURN(doc["tasks"],
                          tasks::GradeSubmission(read, task_truth));
    lap("tasks");
  }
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
  lap("routes_figure");
  timings["scoring_s"] = std::move(parts_s);
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "timings.json", timings.dump(1) + "\n"));
  return StrFormat(
      "free IoU %.3f, occupied IoU %.3f, aisle coverage %.1f %%, %d edges "
      "through obstacles, %d/%d scenarios routed, mean reach %.2f m (%.2f m "
      "without virtual nodes)%s",
      occupancy.free.iou,
      occupancy.occupied.iou,
      100.0 * topo.coverage,
      topo.edges_through_obstacles,
      summary.routed,
      summary.scenarios,
      summary.mean_reach_m,
      summary.mean_reach_no_virtual_m,
      product_summary.c_str());
}

}  // namespace gist::harness
