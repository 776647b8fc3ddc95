#include "tasks/grading.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "gist/capture/capture.h"
#include "gist/common/kd_tree_2d.h"
#include "gist/common/strings.h"
#include "gist/localize/particle_filter.h"
#include "gist/metrics/instruction_metrics.h"
#include "gist/metrics/occupancy_metrics.h"
#include "gist/metrics/product_metrics.h"
#include "gist/metrics/search_metrics.h"
#include "gist/metrics/topology_metrics.h"
#include "gist/scenes/queries.h"
#include "map_scoring.h"

namespace gist::harness::tasks {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Resamples of the bootstrap intervals.
constexpr int kBootstrapDraws = 1000;

constexpr const char* kTaskNames[] = {
    "mapping", "products", "search", "localization", "instructions"};

json Rate(int k, int n) { return n > 0 ? json(double(k) / n) : json(nullptr); }

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(); }

// The submission in the truth's frame.
Submission Aligned(const Submission& s, const FloorTransform& t) {
  if (t.identity()) return s;
  Submission out = s;
  if (out.occupancy) out.occupancy = MoveGrid(*s.occupancy, t);
  if (out.graph) {
    topology::Graph g;
    for (const auto& n : s.graph->nodes())
      g.AddNode(t.Apply(n.position_m), n.kind);
    for (const auto& e : s.graph->edges()) g.AddEdge(e.a, e.b);
    out.graph = std::move(g);
  }
  if (out.products)
    for (auto& p : *out.products) p.position_m = t.Apply(p.position_m);
  if (out.search)
    for (auto& a : *out.search)
      for (auto& target : a.targets)
        target.position_m = t.Apply(target.position_m);
  if (out.localization) {
    for (auto& [frame, poses] : *out.localization) {
      for (auto& p : poses) {
        p.p_m = t.Apply(p.p_m);
        p.yaw_rad += t.yaw_rad;
      }
    }
  }
  return out;
}

semantic::Product AsMapProduct(const SubmittedProduct& p, int id) {
  semantic::Product out;
  out.id = id;
  out.label.is_product = true;
  out.label.name = p.label;
  out.label.brand = p.brand;
  out.label.category = p.category;
  out.position_m = p.position_m;
  out.raw_position_m = p.position_m;
  out.sharp = p.sharp;
  out.count = 1;
  return out;
}

std::vector<semantic::Product> AsMapProducts(
    const std::optional<std::vector<SubmittedProduct>>& products) {
  std::vector<semantic::Product> out;
  if (!products) return out;
  for (size_t i = 0; i < products->size(); ++i)
    out.push_back(AsMapProduct((*products)[i], static_cast<int>(i)));
  return out;
}

json GradeMapping(const Submission& s, const TaskTruth& truth) {
  const scenes::Scene& scene = truth.store.scene;
  json out = json::object();
  if (s.occupancy) {
    out["occupancy"] = metrics::ToJson(
        metrics::ScoreOccupancy(*s.occupancy, truth.store.occupancy));
  }
  if (s.graph) {
    out["topology"] = metrics::ToJson(metrics::ScoreTopology(
        *s.graph, scene.aisle_graph, truth.store.occupancy));
  }
  if (s.occupancy && s.graph) {
    const auto rows =
        metrics::ScoreScenarios(*s.graph, *s.occupancy, scene, truth.route);
    json summary = metrics::ToJson(metrics::Summarise(rows));
    // Reach over no routed scenario is no figure (not 0 m).
    if (summary["routed"] == 0) {
      for (const char* k : {"mean_reach_m",
                            "max_reach_m",
                            "mean_reach_no_virtual_m",
                            "max_reach_no_virtual_m",
                            "mean_abs_distance_error_m"})
        summary[k] = nullptr;
    }
    out["scenarios"] = std::move(summary);
  }
  return out;
}

json GradeProducts(const std::vector<SubmittedProduct>& products,
                   const TaskTruth& truth) {
  const scenes::Scene& scene = truth.store.scene;
  const scenes::Catalogue& catalogue = truth.store.catalogue;
  std::vector<Eigen::Vector2d> at;
  std::vector<const scenes::Sku*> sku_of;
  for (const scenes::Placement& pl : scene.placements) {
    at.push_back(pl.position_m.head<2>());
    sku_of.push_back(catalogue.Find(pl.sku_id));
  }
  const KdTree2d tree(at);
  std::vector<bool> found(at.size(), false);
  std::vector<double> errors;
  int correct = 0, sharp = 0;
  std::vector<int> near;
  for (const SubmittedProduct& p : products) {
    sharp += p.sharp ? 1 : 0;
    const semantic::ProductLabel label = AsMapProduct(p, 0).label;
    near.clear();
    tree.Radius(
        p.position_m, kProductMatchRadiusM * kProductMatchRadiusM, &near);
    double best = std::numeric_limits<double>::infinity();
    for (const int i : near) {
      const scenes::Sku* sku = sku_of[i];
      if (sku == nullptr) continue;
      if (metrics::MatchLabel(label, *sku, scene) !=
          metrics::LabelMatch::kExact)
        continue;
      found[i] = true;
      best = std::min(best, (at[i] - p.position_m).norm());
    }
    if (std::isfinite(best)) {
      ++correct;
      errors.push_back(best);
    }
  }
  int placements_found = 0, levels = 0;
  std::set<std::string> stocked, skus_found;
  for (size_t i = 0; i < at.size(); ++i) {
    stocked.insert(scene.placements[i].sku_id);
    levels = std::max(levels, scene.placements[i].level + 1);
    if (!found[i]) continue;
    ++placements_found;
    skus_found.insert(scene.placements[i].sku_id);
  }
  json by_level = json::array();
  for (int level = 0; level < levels; ++level) {
    int n = 0, k = 0;
    for (size_t i = 0; i < at.size(); ++i) {
      if (scene.placements[i].level != level) continue;
      ++n;
      k += found[i] ? 1 : 0;
    }
    by_level.push_back({{"level", level},
                        {"placements", n},
                        {"found", k},
                        {"recall", Rate(k, n)}});
  }
  const int entries = static_cast<int>(products.size());
  return {
      {"match_radius_m", kProductMatchRadiusM},
      {"entries", entries},
      {"sharp_entries", sharp},
      {"entries_naming_a_placement", correct},
      {"label_precision", Rate(correct, entries)},
      {"placements", static_cast<int>(at.size())},
      {"placements_found", placements_found},
      {"placement_recall", Rate(placements_found, static_cast<int>(at.size()))},
      {"skus_stocked", static_cast<int>(stocked.size())},
      {"skus_found", static_cast<int>(skus_found.size())},
      {"sku_recall",
       Rate(static_cast<int>(skus_found.size()),
            static_cast<int>(stocked.size()))},
      {"position_error_median_m", NumberOrNull(metrics::Stats(errors).median)},
      {"recall_by_level", std::move(by_level)}};
}

Result<json> GradeSearch(const std::vector<SubmittedAnswer>& answers,
                         const std::vector<semantic::Product>& products,
                         const TaskTruth& truth) {
  const scenes::Scene& scene = truth.store.scene;
  const std::string kind = scene.spec.value("kind", std::string("grocery"));
  GIST_ASSIGN_OR_RETURN(const scenes::QuerySet set,
                        scenes::EmbeddedQuerySet(kind));
  std::vector<metrics::QueryRun> runs;
  for (const scenes::SearchQuery& q : set.queries) {
    const auto a = std::find_if(answers.begin(),
                                answers.end(),
                                [&](const auto& x) { return x.query == q.id; });
    metrics::QueryRun run;
    run.query = &q;
    bool zone = false;
    if (a != answers.end()) {
      for (const SubmittedTarget& t : a->targets) {
        semantic::SearchTarget st;
        st.label = t.label;
        st.kind = t.kind == TargetKind::kProduct
                      ? semantic::TargetKind::kProduct
                      : semantic::TargetKind::kZone;
        st.position_m = t.position_m;
        if (t.kind == TargetKind::kProduct) {
          // The label the strict reading checks.
          st.hit = static_cast<int>(run.answer.hits.size());
          semantic::SearchHit hit;
          hit.name = t.label;
          hit.brand = t.brand;
          hit.category = t.category;
          hit.position_m = t.position_m;
          run.answer.hits.push_back(std::move(hit));
        }
        zone = zone || t.kind == TargetKind::kZone;
        run.answer.targets.push_back(std::move(st));
      }
      run.route_m = a->route_m;
    }
    run.answer.status = run.answer.targets.empty()
                            ? semantic::SearchStatus::kNotFound
                        : zone ? semantic::SearchStatus::kZoneEstimate
                               : semantic::SearchStatus::kFound;
    runs.push_back(std::move(run));
  }
  metrics::SearchTruth st;
  st.scene = &scene;
  st.catalogue = &truth.store.catalogue;
  st.grid = &truth.store.occupancy;
  st.zone_raster = &truth.store.zone_raster;
  st.products = &products;
  json out = metrics::ToJson(metrics::ScoreSearch(runs, st));
  out["query_set"] = "queries/" + kind + ".json";
  return out;
}

json GradeLocalization(const std::map<int, std::vector<SubmittedPose>>& poses,
                       const TaskTruth& truth) {
  const std::vector<int> facing = metrics::ShelfFacingFrames(
      truth.walk_scene, truth.walk_poses, truth.localization);
  std::vector<std::string> zone_ids;
  for (const auto& z : truth.store.scene.zones) zone_ids.push_back(z.id);
  std::vector<metrics::LocalizedFrame> rows;
  for (int f : facing) {
    std::vector<localize::Hypothesis> top;
    if (auto it = poses.find(f); it != poses.end()) {
      for (const SubmittedPose& p : it->second)
        top.push_back({.p_m = p.p_m, .heading_rad = p.yaw_rad});
    }
    const localize::Pose2d& t = truth.walk_poses[f];
    const auto zone_at = [&](const Eigen::Vector2d& p) {
      return metrics::TrueZoneAt(truth.store.occupancy,
                                 truth.store.zone_raster,
                                 zone_ids,
                                 p,
                                 truth.localization.zone_search_m);
    };
    const std::string pred = top.empty() ? std::string() : zone_at(top[0].p_m);
    rows.push_back(metrics::ScoreQuery(f,
                                       t,
                                       top,
                                       static_cast<int>(top.size()),
                                       zone_at(t.p_m),
                                       pred,
                                       {},
                                       {},
                                       truth.localization));
  }
  json out = metrics::ToJson(metrics::SummariseOneShot(rows));
  out.erase("aliasing");
  const int n = static_cast<int>(facing.size());
  out["recall"] = metrics::RecallWithin(
      rows, {1.0, 2.0, 5.0}, kBootstrapDraws, metrics::SeedOf("task/recall"));
  out["walk_frames"] = truth.walk_frames;
  out["scored_frames"] = n;
  out["answered_frames"] = static_cast<int>(poses.size());
  return out;
}

Result<json> GradeInstructions(const std::map<std::string, std::string>& texts,
                               const TaskTruth& truth) {
  const scenes::Scene& scene = truth.store.scene;
  GIST_ASSIGN_OR_RETURN(
      const metrics::JudgeConfig judge,
      metrics::JudgeConfig::Load(metrics::JudgeConfig::DefaultPath()));
  metrics::FollowerParams follower;
  follower.trials = truth.follower_trials;
  const metrics::TruthStore store = metrics::MakeTruthStore(
      scene, truth.store.catalogue, truth.store.occupancy);
  metrics::InstructionSummary sums;
  int unanswered = 0;
  json rows = json::array();
  for (const scenes::Scenario& sc : scene.scenarios) {
    const auto it = texts.find(sc.id);
    const std::string text = it == texts.end() ? std::string() : it->second;
    unanswered += it == texts.end() ? 1 : 0;
    const metrics::TruthRoute route =
        metrics::MakeTruthRoute(store,
                                scene.entrance,
                                sc.route_m,
                                sc.goal_m,
                                sc.sku_id,
                                truth.store.catalogue,
                                judge);
    const metrics::InstructionEvaluation e =
        metrics::EvaluateInstruction(text,
                                     sc.target,
                                     scene.entrance,
                                     route,
                                     store,
                                     judge,
                                     follower,
                                     metrics::SeedOf(sc.id + "/task"));
    sums.Add(e);
    rows.push_back({{"id", sc.id},
                    {"avg", e.judge.avg},
                    {"follower_success", e.follow.success}});
  }
  // The same seed for every system: their intervals are over the same draws.
  json out = sums.ToJson("task");
  out["unanswered"] = unanswered;
  out["judge"] = judge.version;
  out["follower_version"] = metrics::kFollowerVersion;
  out["follower_trials"] = follower.trials;
  out["rows"] = std::move(rows);
  return out;
}

localize::Pose2d FirstPose(const capture::Capture& c) {
  return localize::CameraPose2d(c.frame(0).world_T_camera);
}

}  // namespace

bool FloorTransform::identity() const {
  return std::abs(yaw_rad) < 1e-9 && t_m.norm() < 1e-9;
}

Eigen::Vector2d FloorTransform::Apply(const Eigen::Vector2d& p) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * p.x() - s * p.y() + t_m.x(), s * p.x() + c * p.y() + t_m.y()};
}

FloorTransform FloorTransform::Inverse() const {
  FloorTransform inv;
  inv.yaw_rad = -yaw_rad;
  const double c = std::cos(-yaw_rad), s = std::sin(-yaw_rad);
  inv.t_m =
      -Eigen::Vector2d(c * t_m.x() - s * t_m.y(), s * t_m.x() + c * t_m.y());
  return inv;
}

map::OccupancyGrid MoveGrid(const map::OccupancyGrid& g,
                            const FloorTransform& t) {
  const double res = g.resolution_m();
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (int cx : {0, g.width()}) {
    for (int cy : {0, g.height()}) {
      const Eigen::Vector2d p =
          t.Apply(g.origin_m() + Eigen::Vector2d(cx * res, cy * res));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  const int w =
      std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / res)));
  const int h =
      std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / res)));
  map::OccupancyGrid out(w, h, res, lo, map::Cell::kUnknown);
  const FloorTransform inv = t.Inverse();
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const Eigen::Vector2i c = g.CellOf(inv.Apply(out.CenterOf(col, row)));
      if (g.Contains(c.x(), c.y())) out.set(col, row, g.at(c.x(), c.y()));
    }
  }
  return out;
}

Result<TaskTruth> LoadTaskTruth(const fs::path& capture_dir,
                                const fs::path& map_dir,
                                const routing::RouteOptions& route) {
  TaskTruth truth;
  GIST_ASSIGN_OR_RETURN(
      truth.store,
      RegenerateStore(capture_dir / "ground_truth" / "scene.json"));
  truth.route = route;
  if (truth.store.scene.preset.rfind("ci-", 0) == 0) truth.follower_trials = 20;
  // The map frame: the capture's first reported pose against its truth.
  GIST_ASSIGN_OR_RETURN(const capture::Capture capture,
                        capture::Capture::Open(capture_dir));
  GIST_ASSIGN_OR_RETURN(const metrics::TruePoses first,
                        metrics::ReadTruePoses(capture_dir));
  if (capture.size() == 0 || first.poses.empty())
    return FailedPrecondition(capture_dir.string() + ": no frames");
  const localize::Pose2d reported = FirstPose(capture);
  const localize::Pose2d& real = first.poses[0];
  FloorTransform rot{.yaw_rad = real.heading_rad - reported.heading_rad};
  truth.world_from_map = {.yaw_rad = rot.yaw_rad,
                          .t_m = real.p_m - rot.Apply(reported.p_m)};
  // The second walk, kept by the localization scoring (none for a
  // geometry-only map: no localization task).
  const fs::path walk = map_dir / "drift_walk";
  std::error_code ec;
  if (!fs::is_directory(walk, ec)) return truth;
  GIST_ASSIGN_OR_RETURN(truth.walk_scene,
                        scenes::ReadScene(walk / "scene" / "scene.json"));
  GIST_ASSIGN_OR_RETURN(const metrics::TruePoses walk_truth,
                        metrics::ReadTruePoses(walk / "capture"));
  truth.walk_poses = walk_truth.poses;
  truth.walk_frames = static_cast<int>(walk_truth.poses.size());
  return truth;
}

Result<TaskIds> IdsOf(const TaskTruth& truth) {
  TaskIds ids;
  const std::string kind =
      truth.store.scene.spec.value("kind", std::string("grocery"));
  auto set = scenes::EmbeddedQuerySet(kind);
  if (set) {
    for (const auto& q : set->queries) ids.queries.push_back(q.id);
  } else if (set.error().code != ErrorCode::kNotFound) {
    return std::unexpected(set.error());
  }
  ids.walk_frames = truth.walk_frames;
  for (const auto& sc : truth.store.scene.scenarios)
    ids.scenarios.push_back(sc.id);
  return ids;
}

Result<json> GradeSubmission(const Submission& submission,
                             const TaskTruth& truth) {
  const Submission s = Aligned(submission, truth.world_from_map);
  json out = {{"version", kTasksVersion}, {"submission", s.name}};
  if (s.occupancy || s.graph) out["mapping"] = GradeMapping(s, truth);
  if (s.products) out["products"] = GradeProducts(*s.products, truth);
  if (s.search && !truth.store.scene.placements.empty()) {
    GIST_ASSIGN_OR_RETURN(
        out["search"],
        GradeSearch(*s.search, AsMapProducts(s.products), truth));
  }
  if (s.localization && truth.walk_frames > 0)
    out["localization"] = GradeLocalization(*s.localization, truth);
  if (s.instructions && !truth.store.scene.scenarios.empty()) {
    GIST_ASSIGN_OR_RETURN(out["instructions"],
                          GradeInstructions(*s.instructions, truth));
  }
  json covered = json::array(), missing = json::array();
  for (const char* task : kTaskNames)
    (out.contains(task) ? covered : missing).push_back(task);
  out["covered"] = std::move(covered);
  out["missing"] = std::move(missing);
  return out;
}

}  // namespace gist::harness::tasks
