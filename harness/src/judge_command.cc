// gist judge: scores route instructions of one's own with the rubric judge
// and the simulated follower, on the ground truth of the simulated store a
// map was built from (issue 24; research note instruction-evaluation.md).
// It is the door another instruction generator enters by, the same one
// GIST's own instructions go through in `gist map`'s metrics.
//
//   gist judge MAP --instructions FILE.json [--json] [--trials N]
//
// FILE.json is an object keyed by the submitter's own ids:
//
//   {"mine-1": {"scenario": "s02", "text": "Walk ..."},
//    "mine-2": {"from": [3.5, 1.0], "to": "Swad Blackeye Peas",
//               "text": "..."}}
//
// A scenario id is one of the scene's (scenarios.csv); its route is the
// scenario's ground-truth route from the entrance. With "from" and "to" the
// route is the ground-truth shortest walk on the store's aisle graph from the
// aisle node nearest `from` (map frame metres; the walker starts there facing
// along the route's first leg) to the product named exactly (any case) by
// "to", its placement nearest `from`. For every id: the five criteria, the
// overall score and the rationale, the parse, and the follower's SR, SR@3 m,
// OSR, SPL, nDTW, SDTW and CLS for each persona; a table, or with --json an
// object keyed by the same ids. Errors name the file and the id; exit 1.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/generators/store_generator.h"
#include "gist/io/bounded_read.h"
#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"
#include "gist/metrics/instruction_metrics.h"
#include "map_answers.h"
#include "map_scoring.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct JudgeArgs {
  std::string map_dir;
  std::string instructions;
  bool json = false;
  int trials = 100;
};

std::string LowerCase(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// One submitted instruction with its ground-truth route.
struct Entry {
  std::string id, text, target;
  scenes::Pose2 start;
  metrics::TruthRoute route;
};

Result<Entry> ReadEntry(const std::string& source,
                        const std::string& id,
                        const json& v,
                        const generators::GeneratedStore& store,
                        const metrics::TruthStore& truth,
                        const metrics::JudgeConfig& judge) {
  const std::string where = source + ": \"" + id + "\"";
  if (!v.is_object())
    return InvalidArgument(where + ": must be an object with \"text\"");
  Entry e;
  e.id = id;
  std::string scenario, to;
  std::vector<double> from;
  JsonReader r(v, where);
  r.Required("text", e.text);
  r.Optional("scenario", scenario);
  r.Optional("from", from);
  r.Optional("to", to);
  GIST_RETURN_IF_ERROR(r.Finish());
  const scenes::Scene& scene = store.scene;
  if (!scenario.empty()) {
    if (!from.empty() || !to.empty())
      return InvalidArgument(where +
                             ": give \"scenario\" or \"from\" and \"to\", "
                             "not both");
    const scenes::Scenario* sc = nullptr;
    for (const auto& s : scene.scenarios)
      if (s.id == scenario) sc = &s;
    if (sc == nullptr) {
      std::string known;
      for (const auto& s : scene.scenarios)
        known += (known.empty() ? "" : ", ") + s.id;
      return InvalidArgument(where + ": scenario \"" + scenario +
                             "\" is not one of the scene's (" +
                             (known.empty() ? "none" : known) + ")");
    }
    e.target = sc->target;
    e.start = scene.entrance;
    e.route = metrics::MakeTruthRoute(truth,
                                      scene.entrance,
                                      sc->route_m,
                                      sc->goal_m,
                                      sc->sku_id,
                                      store.catalogue,
                                      judge);
    return e;
  }
  if (from.size() != 2 || to.empty() || !std::isfinite(from[0]) ||
      !std::isfinite(from[1]))
    return InvalidArgument(where +
                           ": needs \"scenario\", or \"from\": [x, y] (finite "
                           "metres) and \"to\": a product name");
  const Eigen::Vector2d from_m(from[0], from[1]);
  const scenes::Sku* sku = nullptr;
  for (const scenes::Sku& s : store.catalogue.skus)
    if (LowerCase(s.name) == LowerCase(to)) {
      sku = &s;
      break;
    }
  if (sku == nullptr)
    return InvalidArgument(where + ": no product named \"" + to +
                           "\" in the store's catalogue");
  const scenes::Placement* placement = nullptr;
  for (const scenes::Placement& p : scene.placements)
    if (p.sku_id == sku->id &&
        (placement == nullptr ||
         (p.position_m.head<2>() - from_m).norm() <
             (placement->position_m.head<2>() - from_m).norm()))
      placement = &p;
  if (placement == nullptr)
    return InvalidArgument(where + ": \"" + to + "\" is not on the shelves");
  // The oracle routes from the aisle graph's entrance node: a copy of the
  // scene whose entrance is the node nearest `from`.
  scenes::Scene moved = scene;
  int nearest = -1;
  for (size_t n = 0; n < moved.aisle_graph.nodes.size(); ++n) {
    auto& node = moved.aisle_graph.nodes[n];
    if (node.kind == "entrance") node.kind = "junction";
    if (nearest < 0 ||
        (node.p_m - from_m).norm() <
            (moved.aisle_graph.nodes[nearest].p_m - from_m).norm())
      nearest = static_cast<int>(n);
  }
  if (nearest < 0)
    return FailedPrecondition(where + ": the store has no aisle graph");
  moved.aisle_graph.nodes[nearest].kind = "entrance";
  const generators::GroundTruthRoute gt =
      generators::RouteOracle(moved, judge.turn_threshold_deg)
          .RouteTo(placement->position_m.head<2>());
  if (!gt.reachable || gt.polyline_m.size() < 2)
    return InvalidArgument(where + ": no walk from (" +
                           StrFormat("%.2f, %.2f", from[0], from[1]) +
                           ") to \"" + to + "\" on the aisle graph");
  const Eigen::Vector2d first = gt.polyline_m[1] - gt.polyline_m[0];
  e.start.p_m = gt.polyline_m[0];
  e.start.yaw_rad = std::atan2(first.y(), first.x());
  e.target = sku->name;
  e.route = metrics::MakeTruthRoute(truth,
                                    e.start,
                                    gt.polyline_m,
                                    gt.polyline_m.back(),
                                    sku->id,
                                    store.catalogue,
                                    judge);
  return e;
}

int RunJudge(const JudgeArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("judge", e); };
  auto text = io::ReadFileBounded(args.instructions, 16 << 20, "instructions");
  if (!text) return fail(text.error());
  auto doc = ParseJson(*text, args.instructions);
  if (!doc) return fail(doc.error());
  if (!doc->is_object() || doc->empty())
    return fail(
        InvalidArgument(args.instructions +
                        ": must be a non-empty object {\"<id>\": {\"scenario\" "
                        "| \"from\" + \"to\", \"text\"}}")
            .error());
  metrics::FollowerParams follower;
  follower.trials = args.trials;
  if (auto s = follower.Validate(); !s)
    return fail(InvalidArgument("--trials: " + s.error().message).error());
  auto judge = metrics::JudgeConfig::Load(metrics::JudgeConfig::DefaultPath());
  if (!judge) return fail(judge.error());
  auto scene = ReadCaptureScene(args.map_dir);
  if (!scene) return fail(scene.error());
  if (!scene->scene_json)
    return fail(
        FailedPrecondition(
            args.map_dir +
            ": the judge scores against the store's ground truth "
            "(ground_truth/scene.json beside the capture the map was built "
            "from), which this map's capture does not have; it is for "
            "simulated "
            "captures only")
            .error());
  ctx.Info("judge: regenerating the store from " + scene->scene_json->string());
  auto store = RegenerateStore(*scene->scene_json);
  if (!store) return fail(store.error());
  const metrics::TruthStore truth =
      metrics::MakeTruthStore(store->scene, store->catalogue, store->occupancy);
  std::vector<Entry> entries;
  for (const auto& [id, v] : doc->items()) {
    auto e = ReadEntry(args.instructions, id, v, *store, truth, *judge);
    if (!e) return fail(e.error());
    entries.push_back(std::move(*e));
  }
  std::vector<std::pair<std::string, metrics::FollowerParams>> personas;
  for (const std::string& name : metrics::FollowerPersonas()) {
    auto p = metrics::ApplyPersona(follower, name);
    if (!p) return fail(p.error());
    personas.emplace_back(name, *p);
  }
  json out = json::object();
  std::string table =
      StrFormat("%-16s %2s %2s %2s %2s %2s %5s | %-16s %5s %5s %5s %5s %5s\n",
                "id",
                "EC",
                "LU",
                "CL",
                "SC",
                "UD",
                "avg",
                "persona",
                "SR",
                "SR3m",
                "SPL",
                "nDTW",
                "CLS");
  for (const Entry& e : entries) {
    const uint64_t seed = metrics::SeedOf("judge/" + e.id);
    const metrics::InstructionEvaluation ev = metrics::EvaluateInstruction(
        e.text, e.target, e.start, e.route, truth, *judge, follower, seed);
    json per = json::object();
    bool first = true;
    for (const auto& [name, p] : personas) {
      const metrics::FollowOutcome o =
          name == "sighted_typical"
              ? ev.follow
              : metrics::Follow({ev.parsed, e.start, e.route, seed}, truth, p);
      per[name] = metrics::ToJson(o);
      table += first ? StrFormat("%-16s %2d %2d %2d %2d %2d %5.2f | ",
                                 e.id.substr(0, 16).c_str(),
                                 ev.judge.ego.score,
                                 ev.judge.landmark.score,
                                 ev.judge.cognitive.score,
                                 ev.judge.safety.score,
                                 ev.judge.universal.score,
                                 ev.judge.avg)
                     : StrFormat("%-16s %2s %2s %2s %2s %2s %5s | ",
                                 "",
                                 "",
                                 "",
                                 "",
                                 "",
                                 "",
                                 "");
      table += StrFormat("%-16s %5.2f %5.2f %5.2f %5.2f %5.2f\n",
                         name.c_str(),
                         o.success,
                         o.success_3m,
                         o.spl,
                         o.ndtw,
                         o.cls);
      first = false;
    }
    out[e.id] = {{"target", e.target},
                 {"route_length_m", e.route.length_m},
                 {"decision_points", e.route.decision_points},
                 {"goal_side", e.route.goal_side},
                 {"judge", metrics::ToJson(ev.judge)},
                 {"parse", metrics::ToJson(ev.parsed)},
                 {"follower", per},
                 {"judge_version", judge->version},
                 {"follower_version", metrics::kFollowerVersion}};
  }
  if (args.json) {
    std::cout << out.dump(1) << "\n";
  } else {
    std::cout << table
              << StrFormat("judge %s, follower %s, %d trials per persona\n",
                           judge->version.c_str(),
                           metrics::kFollowerVersion,
                           follower.trials);
  }
  return 0;
}

}  // namespace

void AddJudgeCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<JudgeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "judge",
      "Score route instructions of your own (FILE.json: {id: {\"scenario\": "
      "\"s02\" | \"from\": [x, y], \"to\": product, \"text\": ...}}) with the "
      "rubric judge and the simulated follower on the ground truth of a "
      "simulated map's store");
  cmd->add_option("map_dir", args->map_dir, "Folder written by `gist map`")
      ->required();
  cmd->add_option(
         "--instructions", args->instructions, "The instructions, JSON")
      ->required();
  cmd->add_option(
         "--trials", args->trials, "Follower trials per persona (default 100)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag(
      "--json", args->json, "Print an object keyed by the file's ids");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunJudge(*args, ctx); });
}

}  // namespace gist::harness
