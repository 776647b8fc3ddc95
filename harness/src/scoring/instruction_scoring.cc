// metrics.json "instructions" (issue 8; paper §6.2–6.4): for each of the
// scene's scenarios, GIST's instruction (and its ablations), the Naive and
// the NavComposer-style baselines, generated from the map just built (route
// from the entrance to the search's target), judged against the
// ground-truth route and followed by the simulated follower on the truth
// store; the probe targets followed with GIST's instructions; the paper's
// two example scenarios; timing.
//
// Follower trials: 100 per instruction (the issue), 20 on the ci-* presets
// so the CI map test stays fast.
#include <algorithm>
#include <chrono>
#include <map>
#include <memory>

#include "gist/common/strings.h"
#include "gist/generators/simulated_navcomposer.h"
#include "gist/generators/store_generator.h"
#include "gist/instructions/instructions.h"
#include "gist/instructions/navcomposer.h"
#include "gist/instructions/route_instructions.h"
#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"
#include "gist/metrics/instruction_metrics.h"
#include "gist/models/llm_instructions.h"
#include "gist/models/llm_judge.h"
#include "scoring/evaluators.h"

namespace gist::harness {
namespace {

using nlohmann::json;

constexpr const char* kCriteria[] = {
    "ego", "landmark", "cognitive", "safety", "universal"};

struct Sums {
  double c[5] = {0, 0, 0, 0, 0};
  double avg = 0, success = 0, success_3m = 0, spl = 0, ndtw = 0;
  int n = 0;
  void Add(const metrics::InstructionEvaluation& e) {
    const metrics::CriterionScore* s[5] = {&e.judge.ego,
                                           &e.judge.landmark,
                                           &e.judge.cognitive,
                                           &e.judge.safety,
                                           &e.judge.universal};
    for (int k = 0; k < 5; ++k) c[k] += s[k]->score;
    avg += e.judge.avg;
    success += e.follow.success;
    success_3m += e.follow.success_3m;
    spl += e.follow.spl;
    ndtw += e.follow.ndtw;
    ++n;
  }
  // Means over the scenarios; null (not 0) when there were none.
  json ToJson() const {
    json j;
    if (n == 0) {
      for (const char* k : kCriteria) j[k] = nullptr;
      for (const char* k :
           {"avg", "follower_success", "follower_success_3m", "spl", "ndtw"})
        j[k] = nullptr;
      j["scenarios"] = 0;
      return j;
    }
    const double d = n;
    for (int k = 0; k < 5; ++k) j[kCriteria[k]] = c[k] / d;
    j["avg"] = avg / d;
    j["follower_success"] = success / d;
    j["follower_success_3m"] = success_3m / d;
    j["spl"] = spl / d;
    j["ndtw"] = ndtw / d;
    j["scenarios"] = n;
    return j;
  }
};

json Row(const std::string& text, const metrics::InstructionEvaluation& e) {
  return {{"text", text},
          {"ego", e.judge.ego.score},
          {"landmark", e.judge.landmark.score},
          {"cognitive", e.judge.cognitive.score},
          {"safety", e.judge.safety.score},
          {"universal", e.judge.universal.score},
          {"avg", e.judge.avg},
          {"rationale", e.judge.rationale},
          {"follower", metrics::ToJson(e.follow)}};
}

// Means of the llm judge's parsed scores per criterion, with the failures
// counted (a failed criterion is no score, never a midpoint).
struct LlmSums {
  double c[5] = {0, 0, 0, 0, 0};
  int parsed[5] = {0, 0, 0, 0, 0};
  double avg = 0;
  int with_avg = 0, texts = 0, failures = 0;
  void Add(const models::LlmJudgeScores& s) {
    for (int k = 0; k < 5; ++k)
      if (s.criteria[k].score) {
        c[k] += *s.criteria[k].score;
        ++parsed[k];
      }
    if (s.avg) {
      avg += *s.avg;
      ++with_avg;
    }
    failures += s.failures;
    ++texts;
  }
  json ToJson() const {
    json j;
    for (int k = 0; k < 5; ++k)
      j[kCriteria[k]] = parsed[k] ? json(c[k] / parsed[k]) : json(nullptr);
    j["avg"] = with_avg ? json(avg / with_avg) : json(nullptr);
    j["texts"] = texts;
    j["failed_criteria"] = failures;
    return j;
  }
};

constexpr models::VisualInput kVisualInputs[] = {
    models::VisualInput::kFull,
    models::VisualInput::kTopologyOnly,
    models::VisualInput::kMapOnly,
    models::VisualInput::kTextOnly,
    models::VisualInput::kNaiveMap};

}  // namespace

Result<json> ScoreInstructions(const ScoringContext& ctx) {
  if (ctx.semantic == nullptr || ctx.store == nullptr ||
      ctx.ontology == nullptr || ctx.built == nullptr ||
      ctx.topology == nullptr || ctx.params == nullptr)
    return json();  // geometry-only map: nothing to search or name
  const scenes::Scene& scene = ctx.store->scene;
  const scenes::Catalogue& catalogue = ctx.store->catalogue;
  GIST_ASSIGN_OR_RETURN(
      metrics::JudgeConfig judge,
      metrics::JudgeConfig::Load(metrics::JudgeConfig::DefaultPath()));
  metrics::FollowerParams follower;
  if (scene.preset.rfind("ci-", 0) == 0) follower.trials = 20;
  const metrics::TruthStore truth =
      metrics::MakeTruthStore(scene, catalogue, ctx.store->occupancy);

  instructions::MapView view;
  view.grid = ctx.built;
  view.graph = &ctx.topology->graph;
  view.products = &ctx.semantic->products.products;
  view.product_zones = &ctx.semantic->product_zones;
  view.zones =
      ctx.semantic->zones.zone_ids.empty() ? nullptr : &ctx.semantic->zones;
  view.ontology = ctx.ontology;
  view.route = ctx.params->route;
  const instructions::LandmarkOptions landmark_options;
  const double start_heading_deg = scene.entrance.yaw_rad * 180.0 / M_PI;

  // The simulated VLM renders the store: made only when there is a route
  // to describe (ci-small has no scenarios).
  std::unique_ptr<generators::SimulatedFrameDescriber> describer;
  if (!scene.scenarios.empty() || !scene.probes.empty()) {
    GIST_ASSIGN_OR_RETURN(
        describer,
        generators::SimulatedFrameDescriber::Create(
            scene, catalogue, generators::SimulatedDescriberOptions{}));
  }
  const instructions::NavComposerOptions nav_options;

  struct Method {
    const char* key;
    instructions::InstructionOptions options;
  };
  instructions::InstructionOptions text_only, no_dist, no_chunk;
  text_only.landmarks = false;
  no_dist.distances = false;
  no_chunk.chunking = false;
  const Method ablations[] = {{"text_only", text_only},
                              {"no_distances", no_dist},
                              {"no_chunking", no_chunk}};

  // The llm writers (the paper's visual ablation) and judge, when asked.
  std::vector<std::unique_ptr<models::LlmLanguageModel>> llm_writers;
  std::unique_ptr<models::LlmJudge> llm_judge;
  json llm_failures = json::array();
  if (ctx.llm.client && ctx.llm.instructions) {
    for (models::VisualInput v : kVisualInputs)
      llm_writers.push_back(std::make_unique<models::LlmLanguageModel>(
          ctx.llm.client, ctx.built, &ctx.topology->graph, v));
  }
  if (ctx.llm.client && ctx.llm.judge)
    llm_judge = std::make_unique<models::LlmJudge>(ctx.llm.client);
  auto llm_key = [](const models::LlmLanguageModel& w) {
    const std::string n = w.name();
    return "llm_" + n.substr(n.rfind('/') + 1);
  };

  // The instructions for one target, by method; "" when the map cannot
  // route there (judged and followed as an empty text: a failure).
  auto make_texts =
      [&](const std::string& query,
          std::string* why,
          bool with_llm) -> Result<std::map<std::string, std::string>> {
    std::map<std::string, std::string> texts;
    for (const char* m : {"gist",
                          "naive",
                          "navcomposer",
                          "text_only",
                          "no_distances",
                          "no_chunking"})
      texts[m] = "";
    if (with_llm)
      for (const auto& w : llm_writers) texts[llm_key(*w)] = "";
    auto target =
        instructions::FindRouteTarget(view, query, scene.entrance.p_m);
    if (!target) {
      *why = target.error().message;
      return texts;
    }
    GIST_ASSIGN_OR_RETURN(instructions::PreparedRoute prep,
                          instructions::PrepareRoute(view,
                                                     scene.entrance.p_m,
                                                     start_heading_deg,
                                                     *target,
                                                     landmark_options));
    if (!prep.route.ok()) {
      *why = prep.route.message;
      return texts;
    }
    *why = target->reason;
    GIST_ASSIGN_OR_RETURN(
        texts["gist"],
        instructions::TemplateLanguageModel({}).Write(prep.prompt));
    for (const Method& a : ablations) {
      GIST_ASSIGN_OR_RETURN(
          texts[a.key],
          instructions::TemplateLanguageModel(a.options).Write(prep.prompt));
    }
    texts["naive"] = instructions::NaiveInstruction(prep.naive, {});
    const auto frames = instructions::ActionFrames(prep.route, nav_options);
    GIST_ASSIGN_OR_RETURN(auto seen, describer->Describe(frames, target->name));
    texts["navcomposer"] = instructions::ComposeNavComposer(
        frames, seen, target->name, nav_options);
    for (const auto& w : llm_writers) {
      if (!with_llm) break;
      auto text = w->Write(prep.prompt);
      if (!text && text.error().code != ErrorCode::kParse)
        return std::unexpected(text.error());
      if (text) {
        texts[llm_key(*w)] = *text;
      } else {
        // A reply that does not parse: recorded, judged as no text.
        llm_failures.push_back({{"target", query},
                                {"method", llm_key(*w)},
                                {"failure", text.error().message}});
      }
    }
    return texts;
  };

  // The follower personas other than the default (research note §5.5),
  // for the three methods.
  std::vector<std::pair<std::string, metrics::FollowerParams>> personas;
  for (const std::string& name : metrics::FollowerPersonas()) {
    if (name == "sighted_typical") continue;
    GIST_ASSIGN_OR_RETURN(metrics::FollowerParams pp,
                          metrics::ApplyPersona(follower, name));
    personas.emplace_back(name, pp);
  }
  std::map<std::string, std::map<std::string, Sums>> by_persona;
  // For the judge's weight robustness (research note V7).
  const std::vector<std::string> ranked = {"gist", "navcomposer", "naive"};
  std::vector<std::vector<metrics::ParsedInstruction>> ranked_parsed(
      ranked.size());
  std::vector<metrics::TruthRoute> ranked_routes;

  std::map<std::string, Sums> by_method;
  std::map<std::string, LlmSums> llm_by_method;
  std::map<std::string, std::map<std::string, Sums>> by_difficulty;
  json rows = json::array();
  json examples = json::object();
  double main_seconds = 0.0;
  for (const scenes::Scenario& sc : scene.scenarios) {
    const auto s0 = std::chrono::steady_clock::now();
    std::string why;
    GIST_ASSIGN_OR_RETURN(auto texts, make_texts(sc.target, &why, true));
    const metrics::TruthRoute route = metrics::MakeTruthRoute(
        truth, scene.entrance, sc.route_m, sc.goal_m, sc.sku_id, catalogue);
    const std::string difficulty(
        metrics::DifficultyName(metrics::DifficultyOf(sc.distance_m)));
    json row = {{"id", sc.id},
                {"target", sc.target},
                {"distance_m", sc.distance_m},
                {"turns", sc.turns},
                {"difficulty", difficulty},
                {"target_reason", why}};
    for (const auto& [method, text] : texts) {
      const metrics::InstructionEvaluation e =
          metrics::EvaluateInstruction(text,
                                       sc.target,
                                       scene.entrance,
                                       route,
                                       truth,
                                       *ctx.ontology,
                                       judge,
                                       follower,
                                       metrics::SeedOf(sc.id + "/" + method));
      by_method[method].Add(e);
      by_difficulty[difficulty][method].Add(e);
      row[method] = Row(text, e);
      if (llm_judge) {
        GIST_ASSIGN_OR_RETURN(models::LlmJudgeScores ls,
                              llm_judge->Judge(text, sc.target, route));
        llm_by_method[method].Add(ls);
        row[method]["llm_judge"] = models::ToJson(ls);
      }
      const auto r = std::find(ranked.begin(), ranked.end(), method);
      if (r == ranked.end()) continue;
      ranked_parsed[r - ranked.begin()].push_back(e.parsed);
      for (const auto& [name, pp] : personas) {
        metrics::FollowTask task{e.parsed,
                                 scene.entrance,
                                 route,
                                 metrics::SeedOf(sc.id + "/" + method)};
        metrics::InstructionEvaluation pe = e;
        pe.follow = metrics::Follow(task, truth, pp);
        by_persona[name][method].Add(pe);
      }
    }
    ranked_routes.push_back(route);
    if (sc.target == "Mother's Recipe Pickle" ||
        sc.target == "Swad Blackeye Peas") {
      json ex;
      for (const char* m : {"gist", "navcomposer", "naive"})
        ex[m] = row[m]["text"];
      examples[sc.target] = ex;
    }
    rows.push_back(std::move(row));
    main_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - s0)
            .count();
  }

  // Probe targets: GIST's instruction followed to where the product is.
  json probe_rows = json::array();
  int probe_success = 0;
  double probe_rate = 0.0;
  const auto p0 = std::chrono::steady_clock::now();
  const generators::RouteOracle oracle(scene,
                                       ctx.params->route.turn_threshold_deg);
  for (const scenes::Probe& p : scene.probes) {
    const scenes::Placement* placement = nullptr;
    for (const scenes::Placement& pl : scene.placements)
      if (pl.sku_id == p.sku_id) {
        placement = &pl;
        break;
      }
    if (!placement) continue;
    const generators::GroundTruthRoute gt =
        oracle.RouteTo(placement->position_m.head<2>());
    if (!gt.reachable || gt.polyline_m.empty()) continue;
    std::string why;
    GIST_ASSIGN_OR_RETURN(auto texts, make_texts(p.target, &why, false));
    const metrics::TruthRoute route =
        metrics::MakeTruthRoute(truth,
                                scene.entrance,
                                gt.polyline_m,
                                gt.polyline_m.back(),
                                p.sku_id,
                                catalogue);
    const metrics::InstructionEvaluation e =
        metrics::EvaluateInstruction(texts["gist"],
                                     p.target,
                                     scene.entrance,
                                     route,
                                     truth,
                                     *ctx.ontology,
                                     judge,
                                     follower,
                                     metrics::SeedOf("probe/" + p.target));
    const bool ok = e.follow.success >= 0.5;
    probe_success += ok;
    probe_rate += e.follow.success;
    probe_rows.push_back({{"target", p.target},
                          {"bottom_shelf", p.bottom_shelf},
                          {"isolated", p.isolated},
                          {"target_reason", why},
                          {"text", texts["gist"]},
                          {"follower_success", e.follow.success},
                          {"success", ok}});
  }

  const double probe_seconds =
      scene.probes.empty()
          ? 0.0
          : std::chrono::duration<double>(std::chrono::steady_clock::now() - p0)
                .count();
  json out;
  for (const char* m : {"gist", "navcomposer", "naive"})
    out[m] = by_method[m].ToJson();
  json abl;
  for (const Method& a : ablations) abl[a.key] = by_method[a.key].ToJson();
  out["ablations"] = abl;
  if (!llm_writers.empty()) {
    // The paper's visual ablation (§6.4), judged like every method.
    json llm;
    int cardinal = 0;
    for (const auto& w : llm_writers) {
      const std::string k = llm_key(*w);
      llm[k.substr(4)] = by_method[k].ToJson();
      cardinal += w->cardinal_replies();
    }
    out["llm_instructions"] = {{"writer", llm_writers.front()->name()},
                               {"visual_ablation", llm},
                               {"cardinal_replies", cardinal},
                               {"failures", llm_failures}};
  }
  if (llm_judge) {
    json by;
    for (const auto& [m, s] : llm_by_method) by[m] = s.ToJson();
    out["llm_judge"] = {{"judge", llm_judge->name()}, {"by_method", by}};
  }
  json diff;
  for (const auto& [d, methods] : by_difficulty) {
    json dj;
    for (const auto& [m, s] : methods) dj[m] = s.ToJson();
    diff[d] = dj;
  }
  out["by_difficulty"] = diff;
  // Follower figures per persona (the judge's scores do not change).
  json pers = json::object();
  for (const auto& [name, methods] : by_persona) {
    json pj;
    for (const auto& [m, sums] : methods) {
      const json all = sums.ToJson();
      pj[m] = {{"follower_success", all["follower_success"]},
               {"follower_success_3m", all["follower_success_3m"]},
               {"spl", all["spl"]},
               {"ndtw", all["ndtw"]}};
    }
    pers[name] = pj;
  }
  out["personas"] = pers;
  const auto r0 = std::chrono::steady_clock::now();
  if (!ranked_routes.empty())
    out["judge_robustness"] = metrics::JudgeRobustness(ranked,
                                                       ranked_parsed,
                                                       ranked_routes,
                                                       truth,
                                                       judge,
                                                       /*draws=*/200,
                                                       /*seed=*/1);
  const double robustness_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - r0)
          .count();
  out["probe"] = {
      {"targets", static_cast<int>(probe_rows.size())},
      {"success", probe_success},
      {"mean_follower_success",
       probe_rows.empty() ? 0.0 : probe_rate / probe_rows.size()},
      {"rule", "a probe succeeds when at least half its follower trials do"},
      {"rows", probe_rows}};
  out["examples"] = examples;
  out["scenarios"] = rows;
  out["paper"] = metrics::PaperInstructionReference();
  out["config"] = {{"judge", judge.version},
                   {"judge_sha", judge.sha},
                   {"follower", metrics::ToJson(follower)},
                   {"describer", "simulated-vlm"}};
  // Wall time of the scenario loop (every method's instruction, judge and
  // follower trials) and of the probes: timings.json, so that metrics.json
  // stays byte-identical between runs.
  if (ctx.timings != nullptr) {
    (*ctx.timings)["instructions"] = {
        {"scenarios_s", main_seconds},
        {"scenario_count", static_cast<int>(scene.scenarios.size())},
        {"methods_per_scenario", static_cast<int>(by_method.size())},
        {"follower_trials", follower.trials},
        {"probes_s", probe_seconds},
        {"judge_robustness_s", robustness_seconds}};
  }
  return out;
}

}  // namespace gist::harness
