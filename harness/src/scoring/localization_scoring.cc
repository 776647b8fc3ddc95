// metrics.json "localization": the one-shot semantic localizer (paper §5,
// Table "Semantic localization translation error") and the semantic particle
// filter, scored against the simulator's truth; MAP/posemap.bin (the pose
// map, so gist localize finds it cached) and MAP/localization.png (true vs
// predicted poses, mirrored views highlighted).
//
// Protocol (LocalizationEval below; all frame samples seeded):
//   paper      20 random shelf-facing frames of the mapping walk (the paper's)
//   frames_200 200 of them (all when fewer)
//   drift_walk a second walk (another trajectory seed, 480 frames at 4 fps)
//              rendered after inventory drift (10 % of placements moved,
//              5 % sold out, 10 % substituted), scored on its shelf-facing
//              frames against the first walk's map
//              (kept in MAP/drift_walk/: the task pack's localization
//              queries and their truth)
//   particle_filter the filter over every frame of the second walk, its
//              error over time against the one-shot top-1 on the same frames
//   aliasing   the mirrored share of top-1 errors over frames_200
//   headline   the drift walk's shelf-facing frames (about 200 on
//              paper-grocery), labelled by a labeller of another seed than
//              the map's: out of sample. R@1 and R@5 within 1, 2 and 5 m
//              with bootstrap 95 % intervals, beside the mean errors; the
//              paper's 20-frame protocol stays as a reproduction row (its
//              frames and labels are the ones that built the map)
// Cheap stores stay cheap: a capture of fewer than small_capture_frames
// frames (ci-small in CI) scores 10 / 40 frames and a 40-frame second walk.
#include <cmath>
#include <filesystem>
#include <numbers>

#include "backends.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_reader.h"
#include "gist/common/parallel.h"
#include "gist/common/strings.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/inventory_drift.h"
#include "gist/io/atomic_file.h"
#include "gist/localize/localizer.h"
#include "gist/localize/particle_filter.h"
#include "gist/localize/pose_map.h"
#include "gist/metrics/instruction_metrics.h"
#include "gist/metrics/localization_metrics.h"
#include "gist/reports/localization_figure.h"
#include "scoring/evaluators.h"
#include "tasks/submission.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

struct LocalizationEval {
  LocalizationEval() { walk.frames = 480; }
  int paper_frames = 20;
  int many_frames = 200;
  uint64_t seed = 1;
  // Below this many capture frames the evaluation shrinks (CI stores).
  int small_capture_frames = 1500;
  int small_paper_frames = 10;
  int small_many_frames = 40;
  int small_walk_frames = 40;
  generators::DriftWalkOptions walk;
  localize::LocalizerOptions localizer;
  localize::ParticleFilterOptions filter;
  metrics::LocalizationScoreOptions score;
};

struct Scored {
  std::vector<metrics::LocalizedFrame> rows;
  std::vector<localize::QueryResult> queries;  // parallel to rows
};

// One set of simulated sensors per worker: a labeller is not thread-safe.
// Their outputs depend only on (seed, frame, detection), never on which
// worker perceives a frame, so the scores are the same on any thread count.
Result<std::vector<SensorBackends>> SensorsPerWorker(
    const fs::path& capture_dir,
    const ScoringContext& ctx,
    int workers,
    uint64_t sensor_seed) {
  std::vector<SensorBackends> out;
  for (int w = 0; w < workers; ++w) {
    GIST_ASSIGN_OR_RETURN(
        SensorBackends s,
        MakeSensorBackends(
            capture_dir, "simulated", "simulated", ctx.sensors, sensor_seed));
    out.push_back(std::move(s));
  }
  return out;
}

// Perceives and localizes each frame, and scores it against the truth, one
// worker per sensor set.
Result<Scored> ScoreFrames(const std::vector<int>& frames,
                           const capture::Capture& capture,
                           const std::vector<localize::Pose2d>& truth,
                           std::vector<SensorBackends>& sensors,
                           const localize::Localizer& localizer,
                           const map::OccupancyGrid& built,
                           const localize::ProductRaster& raster,
                           const generators::GeneratedStore& store,
                           const std::vector<std::string>& zone_ids,
                           const LocalizationEval& eval) {
  Scored out;
  out.rows.resize(frames.size());
  out.queries.resize(frames.size());
  const localize::PoseMap& pm = localizer.map();
  const auto score = [&](int worker, int i) -> Status {
    const int f = frames[i];
    GIST_ASSIGN_OR_RETURN(auto labels,
                          localize::PerceiveFrame(capture,
                                                  f,
                                                  *sensors[worker].detector,
                                                  *sensors[worker].labeler,
                                                  eval.localizer));
    localize::QueryResult q = localizer.Query(labels, eval.localizer.k);
    const localize::Pose2d& t = truth[f];
    const std::string true_zone = metrics::TrueZoneAt(store.occupancy,
                                                      store.zone_raster,
                                                      zone_ids,
                                                      t.p_m,
                                                      eval.score.zone_search_m);
    std::string pred_zone;
    std::vector<uint32_t> seen_true, seen_top1;
    if (!q.top.empty()) {
      pred_zone = metrics::TrueZoneAt(store.occupancy,
                                      store.zone_raster,
                                      zone_ids,
                                      q.top[0].p_m,
                                      eval.score.zone_search_m);
      seen_true = localize::VisibleProducts(
          built, raster, t.p_m, t.heading_rad, pm.options);
      const auto s = pm.products_of(q.top[0].pose);
      seen_top1.assign(s.begin(), s.end());
    }
    out.rows[i] = metrics::ScoreQuery(f,
                                      t,
                                      q.top,
                                      static_cast<int>(labels.size()),
                                      true_zone,
                                      pred_zone,
                                      seen_true,
                                      seen_top1,
                                      eval.score);
    out.queries[i] = std::move(q);
    return Ok();
  };
  GIST_RETURN_IF_ERROR(ParallelFor(static_cast<int>(frames.size()),
                                   static_cast<int>(sensors.size()),
                                   score));
  return out;
}

// The second walk's sensors draw from a stream of their own: its frame
// numbers restart at 0, and with the map's seed frame k of either walk would
// get the same labelling noise.
uint64_t SecondWalkSensorSeed(uint64_t map_seed) {
  return map_seed ^ metrics::SeedOf("second walk sensors");
}

Result<generators::RenderOptions> FirstWalkRender(const fs::path& capture_dir,
                                                  uint64_t* seed) {
  const fs::path path = capture_dir / "ground_truth" / "render.json";
  GIST_ASSIGN_OR_RETURN(nlohmann::json j, ReadJsonFile(path.string()));
  *seed = j.value("seed", uint64_t{1});
  j.erase("seed");
  j.erase("format_version");
  return generators::RenderOptionsFromJson(j, path.string());
}

}  // namespace

Result<nlohmann::json> ScoreLocalization(const ScoringContext& ctx) {
  if (ctx.semantic == nullptr || ctx.semantic->products.products.empty() ||
      ctx.capture == nullptr || !ctx.capture->has_rgb() || ctx.store == nullptr)
    return nlohmann::json();
  LocalizationEval eval;
  const bool small = ctx.capture->size() < eval.small_capture_frames;
  if (small) {
    eval.paper_frames = eval.small_paper_frames;
    eval.many_frames = eval.small_many_frames;
    eval.walk.frames = eval.small_walk_frames;
  }
  // The map as the bundle holds it (occupancy.pgm and .yaml, map.json's
  // products): what `gist localize` and `gist serve` read. So the
  // localizer scored is the one a user gets, and the posemap.bin cached
  // here is current for them (built from the in-memory grid, whose origin
  // differs from the YAML's in the last bit, it was rebuilt by the first
  // `gist localize`).
  GIST_ASSIGN_OR_RETURN(const bundle::LoadedMap bundle_map,
                        bundle::ReadMapBundle(ctx.out_dir));
  const auto& products = bundle_map.products;
  const map::OccupancyGrid& built = bundle_map.grid;

  // The pose map, cached in the bundle for gist localize.
  localize::HashedTfIdfEncoder encoder(eval.localizer.encoder);
  bool rebuilt = false;
  GIST_ASSIGN_OR_RETURN(
      localize::PoseMap pm,
      localize::LoadOrBuildPoseMap(ctx.out_dir / "posemap.bin",
                                   built,
                                   products,
                                   encoder,
                                   eval.localizer,
                                   /*rebuild=*/true,
                                   &rebuilt));
  const localize::Localizer localizer(pm, encoder);
  const localize::ProductRaster raster =
      localize::BuildProductRaster(built, products, eval.localizer);
  std::vector<std::string> zone_ids;
  for (const auto& z : ctx.store->scene.zones) zone_ids.push_back(z.id);

  // Mapping-walk frames.
  GIST_ASSIGN_OR_RETURN(metrics::TruePoses truth,
                        metrics::ReadTruePoses(ctx.capture_dir));
  if (static_cast<int>(truth.poses.size()) != ctx.capture->size()) {
    return FailedPrecondition(StrFormat(
        "%s: %zu true poses for %d frames",
        (ctx.capture_dir / "ground_truth" / "poses.csv").string().c_str(),
        truth.poses.size(),
        ctx.capture->size()));
  }
  const std::vector<int> candidates =
      metrics::ShelfFacingFrames(ctx.store->scene, truth.poses, eval.score);
  const std::vector<int> paper =
      metrics::SampleFrames(candidates, eval.paper_frames, eval.seed);
  const std::vector<int> many =
      metrics::SampleFrames(candidates, eval.many_frames, eval.seed + 1);
  const int workers = WorkerCount(0, static_cast<int>(many.size()));
  GIST_ASSIGN_OR_RETURN(
      std::vector<SensorBackends> sensors,
      SensorsPerWorker(ctx.capture_dir, ctx, workers, ctx.sensor_seed));
  GIST_ASSIGN_OR_RETURN(Scored paper_scored,
                        ScoreFrames(paper,
                                    *ctx.capture,
                                    truth.poses,
                                    sensors,
                                    localizer,
                                    built,
                                    raster,
                                    *ctx.store,
                                    zone_ids,
                                    eval));
  GIST_ASSIGN_OR_RETURN(Scored many_scored,
                        ScoreFrames(many,
                                    *ctx.capture,
                                    truth.poses,
                                    sensors,
                                    localizer,
                                    built,
                                    raster,
                                    *ctx.store,
                                    zone_ids,
                                    eval));
  const auto paper_table = metrics::SummariseOneShot(paper_scored.rows);
  const auto many_table = metrics::SummariseOneShot(many_scored.rows);

  // The second walk through the drifted store.
  uint64_t first_seed = 1;
  GIST_ASSIGN_OR_RETURN(generators::RenderOptions first_walk,
                        FirstWalkRender(ctx.capture_dir, &first_seed));
  first_walk.threads = 0;
  // Kept in the bundle: the task pack's localization queries
  // (gist tasks export) and their truth (gist score).
  const fs::path walk_dir = ctx.out_dir / "drift_walk";
  std::error_code ec;
  fs::remove_all(walk_dir, ec);
  GIST_ASSIGN_OR_RETURN(generators::DriftWalk walk,
                        generators::RenderDriftWalk(ctx.store->scene,
                                                    ctx.store->catalogue,
                                                    first_walk,
                                                    first_seed,
                                                    eval.walk,
                                                    eval.seed,
                                                    walk_dir / "scene",
                                                    walk_dir / "capture",
                                                    *ctx.progress));
  GIST_ASSIGN_OR_RETURN(capture::Capture walk_capture,
                        capture::Capture::Open(walk_dir / "capture"));
  GIST_ASSIGN_OR_RETURN(metrics::TruePoses walk_truth,
                        metrics::ReadTruePoses(walk_dir / "capture"));
  GIST_ASSIGN_OR_RETURN(
      std::vector<SensorBackends> walk_sensors,
      SensorsPerWorker(walk_dir / "capture",
                       ctx,
                       workers,
                       SecondWalkSensorSeed(ctx.sensor_seed)));
  std::vector<int> all_walk(walk_capture.size());
  for (int i = 0; i < walk_capture.size(); ++i) all_walk[i] = i;
  GIST_ASSIGN_OR_RETURN(Scored walk_scored,
                        ScoreFrames(all_walk,
                                    walk_capture,
                                    walk_truth.poses,
                                    walk_sensors,
                                    localizer,
                                    built,
                                    raster,
                                    *ctx.store,
                                    zone_ids,
                                    eval));
  const std::vector<int> walk_facing = metrics::ShelfFacingFrames(
      walk.drifted.scene, walk_truth.poses, eval.score);
  std::vector<metrics::LocalizedFrame> walk_facing_rows;
  for (int f : walk_facing) walk_facing_rows.push_back(walk_scored.rows[f]);
  const auto walk_table = metrics::SummariseOneShot(walk_facing_rows);
  if (ctx.answers != nullptr) {
    auto& answers = ctx.answers->localization.emplace();
    for (int i = 0; i < walk_capture.size(); ++i) {
      const auto& q = walk_scored.queries[i];
      if (q.status != localize::QueryStatus::kOk) continue;
      for (const auto& h : q.top) answers[i].push_back({h.p_m, h.heading_rad});
    }
  }

  // The particle filter over the second walk, on its own (drifting)
  // odometry.
  std::vector<localize::Pose2d> odometry;
  std::vector<std::vector<float>> queries;
  std::vector<localize::Pose2d> one_shot;
  std::vector<bool> has_one_shot;
  for (int i = 0; i < walk_capture.size(); ++i) {
    odometry.push_back(
        localize::CameraPose2d(walk_capture.frame(i).world_T_camera));
    const auto& q = walk_scored.queries[i];
    const bool ok = q.status == localize::QueryStatus::kOk;
    queries.push_back(ok ? q.embedding : std::vector<float>());
    has_one_shot.push_back(ok);
    one_shot.push_back(ok ? localize::Pose2d{q.top[0].p_m, q.top[0].heading_rad}
                          : localize::Pose2d{});
  }
  GIST_ASSIGN_OR_RETURN(
      auto steps,
      localize::RunParticleFilter(localizer, odometry, queries, eval.filter));
  const metrics::FilterScore filter =
      metrics::ScoreFilter(walk_truth.poses,
                           walk_truth.timestamps_s,
                           steps,
                           one_shot,
                           has_one_shot,
                           eval.score);

  // The figure: the frames_200 set.
  std::vector<reports::PoseArrowPair> arrows;
  for (const auto& r : many_scored.rows) {
    if (!r.has_labels) continue;
    arrows.push_back({r.truth.p_m,
                      r.truth.heading_rad,
                      r.top1.p_m,
                      r.top1.heading_rad,
                      r.top1_error,
                      r.mirrored});
  }
  GIST_RETURN_IF_ERROR(io::WriteImageAtomic(
      ctx.out_dir / "localization.png",
      reports::DrawLocalizationFigure(
          built,
          arrows,
          StrFormat("%s seed %llu: true (solid) vs top-1 (hollow) poses, %zu "
                    "shelf-facing frames",
                    ctx.store->scene.preset.c_str(),
                    static_cast<unsigned long long>(ctx.store->scene.seed),
                    arrows.size()))));

  nlohmann::json paper_json = metrics::ToJson(paper_table, &paper_scored.rows);
  nlohmann::json doc = {
      {"protocol",
       StrFormat("%d random shelf-facing frames of the mapping walk (seed "
                 "%llu); top-k error = best of the k hypotheses",
                 eval.paper_frames,
                 static_cast<unsigned long long>(eval.seed))},
      {"top1_m", paper_json["top1_m"]},
      {"top3_m", paper_json["top3_m"]},
      {"top5_m", paper_json["top5_m"]},
      {"top5_correct_zone_m", paper_json["top5_correct_zone_m"]},
      {"zone_accuracy", paper_json["zone_accuracy"]},
      {"paper_frames", paper_json},
      {"headline",
       {{"protocol",
         StrFormat("The %zu shelf-facing frames of a second walk after "
                   "inventory drift, labelled with another sensor seed than "
                   "the map's (out of sample); R@k within r: the share of "
                   "frames whose best of the top k poses is within r m (no "
                   "labels: a miss), bootstrap 95 %% intervals over frames",
                   walk_facing.size())},
        {"frames", static_cast<int>(walk_facing.size())},
        {"top1_m", metrics::ToJson(walk_table)["top1_m"]},
        {"top5_m", metrics::ToJson(walk_table)["top5_m"]},
        {"recall",
         metrics::RecallWithin(walk_facing_rows,
                               {1.0, 2.0, 5.0},
                               1000,
                               metrics::SeedOf("localization/headline"))}}},
      {"reproduction_note",
       "top1_m ... zone_accuracy above are the paper's protocol: 20 frames "
       "of the mapping walk, whose frames and labels built the map (in "
       "sample)"},
      {"frames_200", metrics::ToJson(many_table)},
      {"drift_walk",
       {{"frames", walk_capture.size()},
        {"shelf_facing_frames", walk_facing.size()},
        {"moved", walk.drifted.moved},
        {"out_of_stock", walk.drifted.out_of_stock},
        {"substituted", walk.drifted.substituted},
        {"options", generators::ToJson(eval.walk)},
        {"one_shot", metrics::ToJson(walk_table)}}},
      {"particle_filter", metrics::ToJson(filter)},
      {"aliasing",
       {{"definition",
         StrFormat("a top-1 error (> %.1f m) whose heading differs from the "
                   "truth by > %.0f° while the products the pose-map rays "
                   "reach from both poses overlap (Jaccard >= %.1f); "
                   "'repeated': the overlap with a similar heading",
                   eval.score.error_threshold_m,
                   eval.score.mirror_min_heading_deg,
                   eval.score.mirror_min_overlap)},
        {"frames", many_table.frames},
        {"top1_errors", many_table.top1_errors},
        {"mirrored", many_table.mirrored},
        {"repeated", many_table.repeated},
        {"mirrored_share",
         many_table.top1_errors ? nlohmann::json(many_table.mirrored_share)
                                : nlohmann::json()},
        {"drift_walk_mirrored_share",
         walk_table.top1_errors ? nlohmann::json(walk_table.mirrored_share)
                                : nlohmann::json()}}},
      {"pose_map",
       {{"poses", pm.size()},
        {"cells", pm.size() / std::max(1, pm.options.headings)},
        {"encoder", pm.encoder_name},
        {"options", localize::ToJson(eval.localizer)}}},
      {"particle_filter_options", localize::ToJson(eval.filter)},
      {"small_store_protocol", small},
      {"paper",
       {{"top1_m", 3.78},
        {"top3_m", 2.05},
        {"top5_m", 1.45},
        {"top5_correct_zone_m", 1.04},
        {"zone_accuracy", 0.80}}}};
  return doc;
}

}  // namespace gist::harness
