#include "bench/bench_results.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>
#include <thread>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"

namespace gist::harness::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReadSmallFile(const fs::path& p) {
  auto text = io::ReadFileBounded(p, 64 << 20, "a small text file");
  return text ? *std::move(text) : std::string();
}

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' ||
                        s.back() == ' ' || s.back() == '\t'))
    s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

// The git folder of the repository `start` lies in ("" when none): a .git
// folder, or a .git file "gitdir: PATH" (worktrees, submodules).
fs::path FindGitDir(fs::path start) {
  std::error_code ec;
  start = fs::weakly_canonical(start, ec);
  for (fs::path p = start; !p.empty(); p = p.parent_path()) {
    const fs::path g = p / ".git";
    if (fs::is_directory(g, ec)) return g;
    if (fs::is_regular_file(g, ec)) {
      const std::string text = Trim(ReadSmallFile(g));
      if (text.starts_with("gitdir:")) {
        fs::path dir = Trim(text.substr(7));
        return dir.is_absolute() ? dir : p / dir;
      }
    }
    if (p == p.parent_path()) break;
  }
  return {};
}

bool IsHexSha(const std::string& s) {
  return s.size() == 40 && std::all_of(s.begin(), s.end(), [](char c) {
           return std::isxdigit(c);
         });
}

// HEAD → the commit: a detached sha, or "ref: refs/heads/x" resolved through
// the ref file or packed-refs (of the common dir for worktrees).
std::string CommitOf(const fs::path& git_dir) {
  if (git_dir.empty()) return "unknown";
  const std::string head = Trim(ReadSmallFile(git_dir / "HEAD"));
  if (IsHexSha(head)) return head;
  if (!head.starts_with("ref:")) return "unknown";
  const std::string ref = Trim(head.substr(4));
  std::vector<fs::path> dirs = {git_dir};
  const std::string common = Trim(ReadSmallFile(git_dir / "commondir"));
  if (!common.empty()) dirs.push_back(git_dir / common);
  for (const fs::path& d : dirs) {
    const std::string sha = Trim(ReadSmallFile(d / ref));
    if (IsHexSha(sha)) return sha;
    std::istringstream packed(ReadSmallFile(d / "packed-refs"));
    std::string line;
    while (std::getline(packed, line)) {
      if (line.size() > 41 && line[40] == ' ' && line.substr(41) == ref &&
          IsHexSha(line.substr(0, 40)))
        return line.substr(0, 40);
    }
  }
  return "unknown";
}

std::string CommandLine() {
  std::string raw = ReadSmallFile("/proc/self/cmdline");
  std::string out;
  size_t start = 0;
  while (start < raw.size()) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string arg = raw.substr(start, end - start);
    if (!out.empty()) out += ' ';
    if (arg.empty() || arg.find_first_of(" \t\"'$\\") != std::string::npos) {
      std::string q = "'";
      for (char c : arg)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      out += q + "'";
    } else {
      out += arg;
    }
    start = end + 1;
  }
  return out;
}

std::string CpuModel() {
  std::istringstream in(ReadSmallFile("/proc/cpuinfo"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with("model name")) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return Trim(line.substr(colon + 1));
    }
  }
  return "unknown";
}

double MemTotalGb() {
  std::istringstream in(ReadSmallFile("/proc/meminfo"));
  std::string key;
  long long kb = 0;
  while (in >> key >> kb) {
    if (key == "MemTotal:") return kb / (1024.0 * 1024.0);
    in.ignore(1 << 20, '\n');
  }
  return 0.0;
}

std::string DateUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// The value at a dotted path ("a.b.c"), or null.
json At(const json& j, std::string_view dotted) {
  const json* cur = &j;
  size_t start = 0;
  while (start <= dotted.size()) {
    size_t dot = dotted.find('.', start);
    if (dot == std::string_view::npos) dot = dotted.size();
    const std::string key(dotted.substr(start, dot - start));
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &(*cur)[key];
    start = dot + 1;
  }
  return *cur;
}

json Median(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json Mean(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

json Max(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  return *std::max_element(v.begin(), v.end());
}

json Ratio(const json& num, const json& den) {
  if (!num.is_number() || !den.is_number() || den.get<double>() <= 0)
    return nullptr;
  return num.get<double>() / den.get<double>();
}

// `j` without its long arrays (per-frame rows, trajectories: more than
// kCompactArray elements), recursively; what stays are the summary figures.
constexpr size_t kCompactArray = 40;
json Compact(const json& j) {
  if (j.is_object()) {
    json o = json::object();
    for (const auto& [k, v] : j.items()) {
      if (v.is_array() && v.size() > kCompactArray) continue;
      o[k] = Compact(v);
    }
    return o;
  }
  if (j.is_array()) {
    json a = json::array();
    for (const json& v : j) a.push_back(Compact(v));
    return a;
  }
  return j;
}

// Relative tolerance of the paper's scenario distances (as the generator's
// scenario set and metrics::ScenarioSummary::distance_within_15pct).
constexpr double kScenarioDistanceTolerance = 0.15;

// The capabilities not built yet and their keys.
const std::vector<std::string>& PendingCandidates() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k = {"zones.pixel_accuracy",
                                  "search.success_rate",
                                  "localization.top1_m",
                                  "localization.top3_m",
                                  "localization.top5_m",
                                  "localization.zone_accuracy"};
    for (const char* method : {"gist", "navcomposer", "naive"}) {
      for (const char* c : {"ego",
                            "landmark",
                            "cognitive",
                            "safety",
                            "universal",
                            "avg",
                            "follower_success"})
        k.push_back(StrFormat("instructions.%s.%s", method, c));
    }
    return k;
  }();
  return keys;
}

void SetDotted(json& j, std::string_view dotted, json value) {
  json* cur = &j;
  size_t start = 0;
  while (true) {
    size_t dot = dotted.find('.', start);
    const std::string key(dotted.substr(
        start,
        dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) {
      (*cur)[key] = std::move(value);
      return;
    }
    if (!cur->contains(key) || !(*cur)[key].is_object())
      (*cur)[key] = json::object();
    cur = &(*cur)[key];
    start = dot + 1;
  }
}

void Flatten(const json& j,
             const std::string& prefix,
             std::vector<std::pair<std::string, double>>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      Flatten(
          it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i)
      Flatten(j[i], prefix + "[" + std::to_string(i) + "]", out);
  } else if (j.is_number()) {
    out.emplace_back(prefix, j.get<double>());
  } else if (j.is_boolean()) {
    out.emplace_back(prefix, j.get<bool>() ? 1.0 : 0.0);
  }
}

}  // namespace

nlohmann::json Provenance(const std::string& gist_version) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::error_code ec;
  fs::path git =
      FindGitDir(fs::read_symlink("/proc/self/exe", ec).parent_path());
  if (git.empty()) git = FindGitDir(fs::current_path(ec));
  return {{"command", CommandLine()},
          {"gist_version", gist_version},
          {"commit", CommitOf(git)},
          {"machine",
           {{"hostname", host[0] ? host : "unknown"},
            {"nproc", static_cast<int>(std::thread::hardware_concurrency())},
            {"cpu_model", CpuModel()},
            {"memory_gb", std::round(MemTotalGb() * 10) / 10}}},
          {"date_utc", DateUtc()}};
}

Status CollectResults(const CollectInput& in, nlohmann::json& r) {
  const fs::path metrics_path = in.map_dir / "metrics.json";
  const fs::path map_path = in.map_dir / "map.json";
  GIST_ASSIGN_OR_RETURN(json metrics, ReadJsonFile(metrics_path.string()));
  GIST_ASSIGN_OR_RETURN(json map, ReadJsonFile(map_path.string()));
  GIST_ASSIGN_OR_RETURN(json scene,
                        ReadJsonFile((in.store_dir / "scene.json").string()));
  // The map stage's wall-clock figures (absent on maps without ground truth).
  json timings;
  if (const fs::path tp = in.map_dir / "timings.json"; fs::exists(tp)) {
    GIST_ASSIGN_OR_RETURN(timings, ReadJsonFile(tp.string()));
  }
  // Where the scoring's time went.
  if (At(timings, "scoring_s").is_object())
    r["timings_s"]["evaluate_parts"] = At(timings, "scoring_s");
  auto require = [&](const json& doc,
                     const fs::path& file,
                     std::string_view key) -> Result<json> {
    json v = At(doc, key);
    if (v.is_null())
      return ParseError(file.string() + ": no " + std::string(key));
    return v;
  };

  // Store.
  {
    json fixtures = At(scene, "fixtures");
    json placements = At(scene, "placements");
    r["store"] = {
        {"preset", At(scene, "preset")},
        {"fixtures", fixtures.is_array() ? json(fixtures.size()) : json()},
        {"placements",
         placements.is_array() ? json(placements.size()) : json()}};
  }

  // Occupancy and topology.
  GIST_ASSIGN_OR_RETURN(json occ, require(metrics, metrics_path, "occupancy"));
  r["occupancy"] = {
      {"iou_occupied", At(occ, "occupied.iou")},
      {"precision_occupied", At(occ, "occupied.precision")},
      {"recall_occupied", At(occ, "occupied.recall")},
      {"iou_free", At(occ, "free.iou")},
      {"precision_free", At(occ, "free.precision")},
      {"recall_free", At(occ, "free.recall")},
      {"f1_occupied_within_tolerance", At(occ, "occupied_within_tolerance.f1")},
      {"coverage", At(occ, "coverage")},
      {"resolution_m", At(occ, "resolution_m")},
      {"frames_used", At(map, "occupancy.build.frames_used")},
      // The map rebuilt with its frame aligned to the truth's (the first
      // pose's gauge removed; map_scoring.cc), beside the strict IoU above.
      {"iou_occupied_aligned", At(metrics, "occupancy_aligned.occupied.iou")},
      {"iou_free_aligned", At(metrics, "occupancy_aligned.free.iou")},
      {"alignment_yaw_deg", At(metrics, "occupancy_aligned.alignment.yaw_deg")},
  };
  GIST_ASSIGN_OR_RETURN(json topo, require(metrics, metrics_path, "topology"));
  r["topology"] = {
      {"gt_aisle_coverage", At(topo, "coverage")},
      {"graph_nodes", At(topo, "graph_nodes")},
      {"graph_edges", At(topo, "graph_edges")},
      {"graph_length_m", At(topo, "graph_length_m")},
      {"spurious_edges", At(topo, "spurious_edges")},
      {"spurious_length_m", At(topo, "spurious_length_m")},
      {"edges_through_obstacles", At(topo, "edges_through_obstacles")},
      {"coverage_tolerance_m", At(topo, "coverage_tolerance_m")},
      // The same graph moved by the trajectory's alignment to the truth
      // (map_scoring.cc), as occupancy.iou_occupied_aligned.
      {"gt_aisle_coverage_aligned", At(metrics, "topology_aligned.coverage")},
      {"edges_through_obstacles_aligned",
       At(metrics, "topology_aligned.edges_through_obstacles")},
  };

  // Pose refinement: what it did (map.json) and the trajectories' errors
  // against the true poses (metrics.json).
  r["trajectory"] = {
      {"refinement_enabled", At(metrics, "trajectory.refinement_enabled")},
      {"ate_odometry_m", At(metrics, "trajectory.odometry.ate_m.rmse")},
      {"ate_refined_m", At(metrics, "trajectory.refined.ate_m.rmse")},
      {"end_error_odometry_m", At(metrics, "trajectory.odometry.end_error_m")},
      {"end_error_refined_m", At(metrics, "trajectory.refined.end_error_m")},
      {"yaw_rmse_odometry_deg",
       At(metrics, "trajectory.odometry.yaw_rmse_deg")},
      {"yaw_rmse_refined_deg", At(metrics, "trajectory.refined.yaw_rmse_deg")},
      {"rpe_odometry_m", At(metrics, "trajectory.odometry.rpe.rmse_m")},
      {"rpe_refined_m", At(metrics, "trajectory.refined.rpe.rmse_m")},
      {"nodes", At(map, "pose_refinement.nodes")},
      {"loops_accepted", At(map, "pose_refinement.loop_closures.accepted")},
      {"loops_attempted", At(map, "pose_refinement.loop_closures.attempts")},
      {"loops_ambiguous",
       At(map, "pose_refinement.loop_closures.rejected_ambiguous")},
      {"loops_discounted",
       At(map, "pose_refinement.loop_closures.discounted_by_robust_loss")},
      // The closures scored against the true poses (wrong: off by more than
      // closures_right_within_m / _deg).
      {"loops_accepted_wrong",
       At(metrics, "trajectory.closures.accepted_wrong")},
      {"loops_active", At(metrics, "trajectory.closures.active")},
      {"loops_active_wrong", At(metrics, "trajectory.closures.active_wrong")},
      {"loops_ambiguous_right",
       At(metrics, "trajectory.closures.ambiguous_right")},
      {"loop_error_median_m",
       At(metrics, "trajectory.closures.active_error_m.median")},
      {"closures_right_within_m",
       At(metrics, "trajectory.closures.right_within.m")},
      {"closures_right_within_deg",
       At(metrics, "trajectory.closures.right_within.deg")},
  };

  // Scenarios and reach: our routes on the built map against the paper's
  // distance and turns, and the generated store's ground-truth routes.
  json rows = At(metrics, "scenarios.rows");
  if (!rows.is_array())
    return ParseError(metrics_path.string() + ": no scenarios.rows");
  json scene_scenarios = At(scene, "scenarios");
  int within = 0, truth_within = 0, routed = 0, drawn = 0;
  std::vector<double> reach, reach_nv;
  json out_rows = json::array();
  for (const json& row : rows) {
    const bool ok = row.value("status", "") == "ok";
    const double paper_d = row.value("paper_distance_m", 0.0);
    const double d = row.value("distance_m", 0.0);
    // The reference: the paper's table, or the ground-truth route for a
    // scenario drawn at random (no paper figure).
    const bool is_drawn = row.value("drawn", false);
    const double reference_d =
        is_drawn ? row.value("truth_distance_m", 0.0) : paper_d;
    const int reference_turns =
        is_drawn ? row.value("truth_turns", -2) : row.value("paper_turns", -2);
    const bool in_tol =
        ok && row.value("turns", -1) == reference_turns && reference_d > 0 &&
        std::abs(d - reference_d) <= kScenarioDistanceTolerance * reference_d;
    within += in_tol;
    drawn += is_drawn;
    routed += ok;
    if (ok) reach.push_back(row.value("reach_m", 0.0));
    if (row.value("status_no_virtual", "") == "ok")
      reach_nv.push_back(row.value("reach_no_virtual_m", 0.0));
    json o = {
        {"id", row.value("id", "")},
        {"target", row.value("target", "")},
        {"drawn", is_drawn},
        {"paper_distance_m", is_drawn ? json() : json(paper_d)},
        {"paper_turns", is_drawn ? json() : json(row.value("paper_turns", 0))},
        {"truth_distance_m", row.value("truth_distance_m", 0.0)},
        {"truth_turns", row.value("truth_turns", 0)},
        {"status", row.value("status", "")},
        {"distance_m", ok ? json(d) : json()},
        {"turns", ok ? json(row.value("turns", 0)) : json()},
        {"within_tolerance", in_tol},
        {"reach_m", ok ? json(row.value("reach_m", 0.0)) : json()},
        {"status_no_virtual", row.value("status_no_virtual", "")},
        {"reach_no_virtual_m",
         row.value("status_no_virtual", "") == "ok"
             ? json(row.value("reach_no_virtual_m", 0.0))
             : json()},
        {"side_correct", row.value("side_correct", false)}};
    out_rows.push_back(std::move(o));
  }
  if (scene_scenarios.is_array()) {
    for (const json& s : scene_scenarios)
      truth_within += s.value("within_tolerance", false);
  }
  r["scenarios"] = {
      {"count", rows.size()},
      {"drawn", drawn},
      {"within_tolerance", within},
      {"routed", routed},
      {"turns_match_paper", At(metrics, "scenarios.summary.turns_match_paper")},
      {"distance_within_15pct",
       At(metrics, "scenarios.summary.distance_within_15pct")},
      {"mean_abs_distance_error_m",
       rows.empty()
           ? json()
           : At(metrics, "scenarios.summary.mean_abs_distance_error_m")},
      {"side_correct", At(metrics, "scenarios.summary.side_correct")},
      {"truth_within_tolerance", truth_within},
      {"tolerance",
       drawn == 0 ? StrFormat("turns equal and distance within %.0f %% of "
                              "the paper's",
                              100 * kScenarioDistanceTolerance)
                  : StrFormat("turns equal and distance within %.0f %% of "
                              "the reference (the paper's; for a scenario "
                              "drawn at random, the store's true route)",
                              100 * kScenarioDistanceTolerance)},
      {"rows", std::move(out_rows)}};
  r["reach"] = {
      {"virtual_median_m", Median(reach)},
      {"no_virtual_median_m", Median(reach_nv)},
      {"virtual_mean_m", Mean(reach)},
      {"no_virtual_mean_m", Mean(reach_nv)},
      {"virtual_max_m", Max(reach)},
      {"no_virtual_max_m", Max(reach_nv)},
      {"within_0_5_m", At(metrics, "scenarios.summary.reach_within_0_5_m")}};

  // Keyframes, crops, mosaics (map.json semantic.stats).
  json stats = At(map, "semantic.stats");
  r["keyframes"] = {
      {"frames", At(stats, "frames_considered")},
      {"keyframes", At(stats, "keyframes")},
      {"reduction", At(stats, "keyframe_reduction")},
      {"detections_shelf", At(stats, "detections_shelf")},
      {"detections_produce", At(stats, "detections_produce")},
      {"crops", At(stats, "crops")},
      {"mosaics", At(stats, "mosaics")},
      {"labeler_calls", At(stats, "labeler_calls")},
      {"crop_strategy", At(stats, "crop_strategy")},
      {"tracks", At(stats, "tracks")},
      {"tracks_doubtful", At(stats, "tracks_doubtful")},
      {"tracks_unlabelled_blurred", At(stats, "tracks_unlabelled_blurred")},
      {"tracks_unlabelled_budget", At(stats, "tracks_unlabelled_budget")},
  };

  // The product map.
  json p = At(metrics, "products");
  json levels = json::array();
  for (const json& l : At(p, "recall_by_level").is_array()
                           ? At(p, "recall_by_level")
                           : json::array())
    levels.push_back(l);
  json sensitivity = json::array();
  json sens = At(p, "labeler_sensitivity");
  if (sens.is_array()) {
    for (const json& s : sens) {
      sensitivity.push_back(
          {{"labeler_accuracy", At(s, "labeler_accuracy")},
           {"label_exact_share", At(s, "labels.exact_share")},
           {"sku_recall",
            Ratio(At(s, "distinct_skus_found"), At(s, "skus_stocked"))},
           {"placement_recall", At(s, "placement_recall")},
           {"products", At(s, "products")},
           {"position_error_median_m",
            At(s, "position_error_snapped.median_m")}});
    }
  }
  r["semantic_map"] = {
      {"sku_recall",
       Ratio(At(p, "distinct_skus_found"), At(p, "skus_stocked"))},
      {"skus_stocked", At(p, "skus_stocked")},
      {"distinct_skus_found", At(p, "distinct_skus_found")},
      {"placement_recall", At(p, "placement_recall")},
      {"products", At(p, "products")},
      {"products_true", At(p, "products_true")},
      {"products_background", At(p, "products_background")},
      {"position_error_median_m", At(p, "position_error_snapped.median_m")},
      {"position_error_p90_m", At(p, "position_error_snapped.p90_m")},
      {"position_error_mean_m", At(p, "position_error_snapped.mean_m")},
      {"position_error_raw_median_m", At(p, "position_error_raw.median_m")},
      {"position_error_raw_p90_m", At(p, "position_error_raw.p90_m")},
      {"position_error_raw_mean_m", At(p, "position_error_raw.mean_m")},
      {"position_error_n", At(p, "position_error_snapped.n")},
      {"labels", At(p, "labels")},
      {"side_accuracy", At(p, "side.accuracy")},
      {"edge_near_truth_share", At(p, "edge_near_truth.share")},
      {"recall_by_level", std::move(levels)},
      {"labeler_sensitivity", std::move(sensitivity)},
      {"coverage_by_level", At(p, "coverage_by_level")},
      {"recall_vs_calls", At(p, "recall_vs_calls")}};

  // Zones (metrics.json "zones", when the map has a zone raster).
  json z = At(metrics, "zones");
  if (z.is_object()) {
    r["zones"] = {{"pixel_accuracy", At(z, "accuracy")},
                  {"coverage", At(z, "coverage")},
                  {"macro_f1", At(z, "macro_f1")},
                  {"organic_recall", At(z, "focus.truth_predicted_share")},
                  {"organic_precision", At(z, "focus.predicted_truth_share")}};
  }

  // Search (metrics.json "search": the query set through the map's search;
  // latency from timings.json, when the map stage wrote one).
  json sr = At(metrics, "search");
  if (sr.is_object()) {
    json by_type = json::array();
    if (At(sr, "by_type").is_array()) {
      for (const json& t : At(sr, "by_type")) {
        by_type.push_back(
            {{"type", At(t, "type")},
             {"queries", At(t, "queries")},
             {"success_rate", At(t, "success_rate")},
             {"exact_hit_rate", At(t, "exact_hit_rate")},
             {"fallback_correct_rate", At(t, "fallback_correct_rate")},
             {"unmapped", At(t, "unmapped")},
             {"failures", At(t, "failures")},
             {"lenient", At(t, "lenient")}});
      }
    }
    r["search"] = {{"queries", At(sr, "queries")},
                   {"success_rate", At(sr, "success_rate")},
                   {"exact_hit_rate", At(sr, "exact_hit_rate")},
                   {"fallback_correct_rate", At(sr, "fallback_correct_rate")},
                   {"target_success_rate", At(sr, "target_success_rate")},
                   {"unmapped_queries", At(sr, "unmapped_queries")},
                   {"unmapped_success_rate", At(sr, "unmapped_success_rate")},
                   {"mean_route_m", At(sr, "mean_route_m")},
                   {"failures", At(sr, "failures")},
                   {"scoring", At(sr, "scoring")},
                   {"lenient", At(sr, "lenient")},
                   {"by_type", std::move(by_type)}};
    // The same figures per split (dev: search changes may cite it; test:
    // held out), as metrics.json has them.
    const json splits = At(sr, "splits");
    if (splits.is_array()) {
      r["search"]["splits"] = splits;
      for (const json& split : splits) {
        if (!split.is_string()) continue;
        const std::string name = split.get<std::string>();
        r["search"][name] = At(sr, name);
      }
    }
    if (!timings.is_null()) {
      r["search"]["query_median_ms"] = At(timings, "search.query_median_ms");
      r["search"]["query_p99_ms"] = At(timings, "search.query_p99_ms");
    }
  }

  // Localization and instructions (metrics.json "localization" and
  // "instructions", issues 7 and 8): their summary figures as written, long
  // per-frame and per-scenario lists left in metrics.json.
  for (const char* key : {"localization", "instructions"}) {
    json block = At(metrics, key);
    if (block.is_object()) r[key] = Compact(block);
  }
  return Ok();
}

namespace {

// The dotted names of the null leaves under `j` (objects only), in key
// order; the paper's reference figures (instructions.paper, null where the
// paper gives none) are not ours to fill.
void NullLeaves(const json& j, const std::string& prefix, json* out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (key == "instructions.paper" || key == "pending") continue;
    if (it->is_null()) {
      out->push_back(key);
    } else if (it->is_object()) {
      NullLeaves(*it, key, out);
    }
  }
}

}  // namespace

void MarkPending(nlohmann::json& results) {
  for (const std::string& key : PendingCandidates()) {
    if (At(results, key).is_null()) SetDotted(results, key, nullptr);
  }
  json pending = json::array();
  NullLeaves(results, "", &pending);
  results["pending"] = std::move(pending);
}

void LabelCalibrations(nlohmann::json& results) {
  const std::string preset = results.value("preset", std::string());
  const uint64_t seed = results.value("seed", uint64_t{0});
  const json& config = results["config"];
  auto on = [&](std::initializer_list<std::pair<const char*, uint64_t>> sets) {
    for (const auto& [p, s] : sets)
      if (preset == p && seed == s) return true;
    return false;
  };
  auto value_at = [&](const char* dotted) { return At(config, dotted); };
  json list = json::array();
  {
    const json v = value_at("map.semantic.keyframes.similarity_threshold");
    const bool is_default = v == json(0.781);
    list.push_back(
        {{"id", "keyframe_threshold"},
         {"kind", "calibrated"},
         {"parameter", "map.semantic.keyframes.similarity_threshold"},
         {"value", v},
         {"default", 0.781},
         {"calibrated_on", "paper-grocery seed 1"},
         {"how",
          "swept over 0.300-0.999 until the walk kept 661 of its 8,700 "
          "frames (the paper: 660 of 8,668); the keyframe and mosaic counts "
          "there are the fit, not a result"},
         {"figures",
          {"keyframes.keyframes",
           "keyframes.reduction",
           "keyframes.crops",
           "keyframes.mosaics",
           "keyframes.labeler_calls"}},
         {"in_sample", is_default && on({{"paper-grocery", 1}})}});
  }
  // Fitted only where a listed (paper) scenario exists: drawn ones are
  // picked after stocking and the store is not built to them.
  const auto count_of = [&](const char* key) {
    const json v = At(results, key);
    return v.is_number() ? v.get<int>() : 0;
  };
  const bool has_scenarios =
      count_of("scenarios.count") > count_of("scenarios.drawn");
  list.push_back(
      {{"id", "scenario_fit"},
       {"kind", "fitted"},
       {"parameter", "scenes/data/scenarios/paper.json"},
       {"calibrated_on", "the paper's table of 15 navigation scenarios"},
       {"how",
        "the generator places each target where the store's true route from "
        "the entrance has the paper's turns and distance within 15 %: "
        "'within tolerance' compares a map against a store built to agree "
        "with the paper, routing to the true product position"},
       {"figures",
        {"scenarios.within_tolerance",
         "scenarios.truth_within_tolerance",
         "scenarios.turns_match_paper",
         "scenarios.distance_within_15pct",
         "scenarios.mean_abs_distance_error_m"}},
       {"in_sample", has_scenarios}});
  const bool has_probe =
      At(results, "instructions.probe.targets").is_number() &&
      At(results, "instructions.probe.targets").get<int>() > 0;
  list.push_back(
      {{"id", "probe_failures"},
       {"kind", "engineered"},
       {"parameter", "scenes/data/scenarios/paper.json probes[].bottom_shelf"},
       {"calibrated_on", "the paper's formative probe (section 6.4)"},
       {"how",
        "Ragi and Gud are stocked on the bottom shelf on purpose, where the "
        "paper's in-situ probe failed; the probe's successes and failures "
        "are partly placed"},
       {"figures",
        {"instructions.probe.success",
         "instructions.probe.mean_follower_success"}},
       {"in_sample", has_probe}});
  list.push_back(
      {{"id", "labeler_accuracy"},
       {"kind", "assumed"},
       {"parameter", "map.simulated_labeler.accuracy"},
       {"value", value_at("map.simulated_labeler.accuracy")},
       {"default", 0.9},
       {"calibrated_on",
        "nothing: a simulator parameter, not measured on a VLM"},
       {"how",
        "the simulated labeller names a product right with probability p; "
        "label accuracy echoes p (semantic_map.labeler_sensitivity reruns "
        "labelling at p = 1.0, 0.9, 0.7)"},
       {"figures",
        {"semantic_map.labels",
         "semantic_map.sku_recall",
         "search.success_rate"}},
       {"in_sample", true}});
  list.push_back(
      {{"id", "navcomposer_salience"},
       {"kind", "assumed"},
       {"parameter", "map.simulated_navcomposer"},
       {"value",
        [&] {
          // "clutter 4, wall 3, product 1.5, fixture 0.5; 4 objects"
          auto g = [&](const char* k) {
            const json v = value_at(
                (std::string("map.simulated_navcomposer.") + k).c_str());
            return v.is_number() ? StrFormat("%g", v.get<double>())
                                 : std::string("?");
          };
          return "clutter " + g("clutter_weight") + ", wall " +
                 g("wall_section_weight") + ", product " + g("product_weight") +
                 ", fixture " + g("fixture_weight") + "; " + g("max_objects") +
                 " objects";
        }()},
       {"calibrated_on",
        "nothing: how often a VLM names clutter, walls, products or "
        "shelving in a store frame is not measured "
        "(generators/simulated_navcomposer.h)"},
       {"how",
        "the NavComposer baseline's simulated VLM ranks what it sees by "
        "area x an assumed weight per kind; the navcomposer-salience sweep "
        "(8 random draws of the weights, paper-grocery seed 1, 2026-12-25) "
        "moved its judge average over 3.39-3.83 (default 3.43) and its "
        "sighted follower success over 0.55-0.64 (default 0.535), GIST's "
        "4.49 and 0.569 unchanged"},
       {"figures",
        {"instructions.navcomposer",
         "instructions.personas",
         "instructions.judge_validity"}},
       {"in_sample", true}});
  list.push_back(
      {{"id", "pose_refinement"},
       {"kind", "tuned"},
       {"parameter", "map.pose_refinement"},
       {"calibrated_on",
        "paper-grocery seeds 1 (drift-free capture), 2, 3 and 11, ci-small "
        "seeds 1 and 3"},
       {"how",
        "the loop-closure exclusion (0.35 m), the relocalisation-jump "
        "thresholds and the structure-axis option (left off) were chosen on "
        "paper-grocery seed 11 and ci-small seeds 1 and 3, the yaw-rate-bias "
        "option (left off) on paper-grocery seed 11; local matching (on) on "
        "paper-grocery seeds 2 and 3 and its "
        "overlap rule (local_min_overlap 0.3) on seeds 1, 2 and 11; seeds 4 "
        "and 5 of paper-grocery were held out"},
       {"figures",
        {"occupancy.iou_occupied",
         "occupancy.iou_occupied_aligned",
         "topology.gt_aisle_coverage",
         "topology.gt_aisle_coverage_aligned",
         "trajectory"}},
       {"in_sample",
        on({{"paper-grocery", 1},
            {"paper-grocery", 2},
            {"paper-grocery", 3},
            {"paper-grocery", 11},
            {"ci-small", 1},
            {"ci-small", 3}})}});
  list.push_back(
      {{"id", "product_tracks"},
       {"kind", "tuned"},
       {"parameter", "map.semantic.tracks"},
       {"value", value_at("map.semantic.crops.strategy")},
       {"calibrated_on", "ci-small seed 1, paper-grocery seed 11"},
       {"how",
        "the association thresholds (box overlap 0.8, height gap 0.06 m, "
        "appearance 0.95), the view score and the partial-answer merge were "
        "chosen on these captures; paper-grocery seeds 1-3 were held out"},
       {"figures",
        {"semantic_map.sku_recall",
         "semantic_map.placement_recall",
         "semantic_map.recall_by_level",
         "keyframes.labeler_calls"}},
       {"in_sample", on({{"ci-small", 1}, {"paper-grocery", 11}})}});
  results["calibrations"] = std::move(list);
}

const std::vector<std::string>& RequiredKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k = {"format_version",
                                  "preset",
                                  "seed",
                                  "config",
                                  "provenance.command",
                                  "provenance.commit",
                                  "provenance.machine",
                                  "provenance.date_utc",
                                  "timings_s.generate",
                                  "timings_s.render",
                                  "timings_s.map",
                                  "timings_s.evaluate",
                                  "timings_s.total",
                                  "scenarios.count",
                                  "scenarios.within_tolerance",
                                  "keyframes.frames",
                                  "keyframes.keyframes",
                                  "keyframes.reduction",
                                  "occupancy.iou_occupied",
                                  "topology.gt_aisle_coverage",
                                  "reach.virtual_median_m",
                                  "reach.no_virtual_median_m",
                                  "semantic_map.sku_recall",
                                  "semantic_map.position_error_median_m"};
    for (const std::string& p : PendingCandidates()) k.push_back(p);
    return k;
  }();
  return keys;
}

std::vector<std::pair<std::string, double>> NumericLeaves(
    const nlohmann::json& j) {
  std::vector<std::pair<std::string, double>> out;
  Flatten(j, "", out);
  return out;
}

std::string CompareResultsTable(const nlohmann::json& a,
                                const nlohmann::json& b,
                                const std::string& a_name,
                                const std::string& b_name) {
  std::vector<std::pair<std::string, double>> la = NumericLeaves(a);
  std::vector<std::pair<std::string, double>> lb = NumericLeaves(b);
  std::vector<std::string> order;
  std::map<std::string, double> ma, mb;
  for (const auto& [k, v] : la) {
    if (!ma.count(k)) order.push_back(k);
    ma[k] = v;
  }
  for (const auto& [k, v] : lb) {
    if (!ma.count(k) && !mb.count(k)) order.push_back(k);
    mb[k] = v;
  }
  size_t width = 3;
  for (const auto& k : order) width = std::max(width, k.size());
  std::string out =
      StrFormat("# A: %s\n# B: %s\n", a_name.c_str(), b_name.c_str());
  out += StrFormat("%-*s %14s %14s %14s %10s\n",
                   static_cast<int>(width),
                   "key",
                   "A",
                   "B",
                   "B-A",
                   "rel");
  auto num = [](double v) { return StrFormat("%.6g", v); };
  for (const auto& k : order) {
    const bool ha = ma.count(k), hb = mb.count(k);
    std::string sa = ha ? num(ma[k]) : "-", sb = hb ? num(mb[k]) : "-";
    std::string d = "-", rel = "-";
    if (ha && hb) {
      const double diff = mb[k] - ma[k];
      d = num(diff);
      if (ma[k] != 0) {
        rel = StrFormat("%+.2f%%", 100.0 * diff / std::abs(ma[k]));
      } else {
        rel = diff == 0 ? "0" : "-";
      }
    }
    out += StrFormat("%-*s %14s %14s %14s %10s\n",
                     static_cast<int>(width),
                     k.c_str(),
                     sa.c_str(),
                     sb.c_str(),
                     d.c_str(),
                     rel.c_str());
  }
  return out;
}

}  // namespace gist::harness::bench
