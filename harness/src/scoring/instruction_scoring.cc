// metrics.json "instructions" (issue 8; paper §6.2–6.4): for each of the
// scene's scenarios, GIST's instruction (and its ablations), the Naive and
// the NavComposer-style baselines, generated from the map just built (route
// from the entrance to the search's target), judged against the
// ground-truth route and followed by the simulated follower on the truth
// store; the probe targets followed with GIST's instructions; the paper's
// two example scenarios; timing.
//
// Follower trials: 100 per instruction (the issue), 20 on the ci-* presets
// so the CI map test stays fast. Every figure carries the judge's and the
// follower's versions (judge_version, follower_version); success comes with
// a two-level bootstrap 95 % interval (routes, then trials), the overall
// score with one over routes. "judge_validity" holds the research note's V3
// (the parser's F1 per style on the hand-annotated gold set,
// metrics/parser_gold.h), V6 (Spearman ρ between each criterion and
// follower success, per instruction) and V7 (1,000 perturbed judge
// configs).
#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <set>

#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_navcomposer.h"
#include "gist/generators/store_generator.h"
#include "gist/instructions/instructions.h"
#include "gist/instructions/navcomposer.h"
#include "gist/instructions/route_instructions.h"
#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"
#include "gist/metrics/instruction_metrics.h"
#include "gist/metrics/judge_validity.h"
#include "gist/metrics/parser_gold.h"
#include "gist/models/llm_instructions.h"
#include "gist/models/llm_judge.h"
#include "gist/models/llm_navcomposer.h"
#include "scoring/evaluators.h"

namespace gist::harness {
namespace {

using nlohmann::json;

// The research note's V7 asks for 1,000 draws.
constexpr int kRobustnessDraws = 1000;
// Probe targets drawn at random beside the paper's ten (issue 23).
constexpr size_t kRandomProbes = 20;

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
      j[metrics::InstructionSummary::kCriteria[k]] =
          parsed[k] ? json(c[k] / parsed[k]) : json(nullptr);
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
  // ctx.ontology is GIST's (the method's) knowledge: its generators read
  // it, the judge and the follower never do (they have their own
  // vocabulary, metrics/data/judge_v2.json).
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
  // Its salience weights are assumptions (simulated_navcomposer.h): the map
  // configuration's "simulated_navcomposer" section sets them, so that a
  // sweep (scenes/data/sweeps/navcomposer-salience.json) shows how much the
  // baseline's scores depend on them.
  std::unique_ptr<generators::SimulatedFrameDescriber> describer;
  if (!scene.scenarios.empty() || !scene.probes.empty()) {
    GIST_ASSIGN_OR_RETURN(
        const generators::SimulatedDescriberOptions vlm_options,
        generators::SimulatedDescriberOptionsFromJson(
            ctx.sensors.value("simulated_navcomposer", json::object()),
            "simulated_navcomposer"));
    GIST_ASSIGN_OR_RETURN(describer,
                          generators::SimulatedFrameDescriber::Create(
                              scene, catalogue, vlm_options));
  }
  const instructions::NavComposerOptions nav_options;

  struct Method {
    const char* key;
    instructions::InstructionOptions options;
  };
  // Template ablations. no_landmarks drops the landmarks; it is not the
  // paper's Text-Only (text inputs with product names, no map image): the
  // template reads only the text prompt, so the paper's Text-Only of the
  // template is GIST's own text, and the real one is the LLM writer's
  // (llm_instructions.visual_ablation.text_only, with --llm).
  instructions::InstructionOptions no_landmarks, no_dist, no_chunk;
  no_landmarks.landmarks = false;
  no_dist.distances = false;
  no_chunk.chunking = false;
  const Method ablations[] = {{"no_landmarks", no_landmarks},
                              {"no_distances", no_dist},
                              {"no_chunking", no_chunk}};

  // The llm writers (the paper's visual ablation) and judge, when asked.
  std::vector<std::unique_ptr<models::LlmLanguageModel>> llm_writers;
  // NavComposer's own summariser step (an LLM over its key-frame trace),
  // scored as "navcomposer_llm" beside the composer's offline text.
  std::unique_ptr<models::LlmNavComposerSummarizer> llm_summarizer;
  std::unique_ptr<models::LlmJudge> llm_judge;
  json llm_failures = json::array();
  if (ctx.llm.client && ctx.llm.instructions) {
    for (models::VisualInput v : kVisualInputs)
      llm_writers.push_back(std::make_unique<models::LlmLanguageModel>(
          ctx.llm.client, ctx.built, &ctx.topology->graph, v));
    llm_summarizer =
        std::make_unique<models::LlmNavComposerSummarizer>(ctx.llm.client);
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
                          "no_landmarks",
                          "no_distances",
                          "no_chunking"})
      texts[m] = "";
    if (with_llm) {
      for (const auto& w : llm_writers) texts[llm_key(*w)] = "";
      if (llm_summarizer) texts["navcomposer_llm"] = "";
    }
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
    const auto frames = instructions::ActionFrames(
        prep.route, nav_options, prep.prompt.start_heading_deg);
    GIST_ASSIGN_OR_RETURN(auto seen, describer->Describe(frames, target->name));
    texts["navcomposer"] = instructions::ComposeNavComposer(
        frames, seen, target->name, nav_options);
    if (with_llm && llm_summarizer) {
      auto text = llm_summarizer->Summarize(
          instructions::NavComposerTrace(
              frames, seen, target->name, nav_options),
          target->name);
      if (!text && text.error().code != ErrorCode::kParse)
        return std::unexpected(text.error());
      if (text) {
        texts["navcomposer_llm"] = *text;
      } else {
        llm_failures.push_back({{"target", query},
                                {"method", "navcomposer_llm"},
                                {"failure", text.error().message}});
      }
    }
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
  std::map<std::string, std::map<std::string, metrics::InstructionSummary>>
      by_persona;
  // For the judge's weight robustness (research note V7).
  const std::vector<std::string> ranked = {"gist", "navcomposer", "naive"};
  std::vector<std::vector<metrics::ParsedInstruction>> ranked_parsed(
      ranked.size());
  std::vector<metrics::TruthRoute> ranked_routes;
  // For V6: per instruction of the ranked methods, the five criteria and
  // the overall score, and follower success (sighted, blind).
  std::vector<std::array<double, 6>> v6_scores;
  std::vector<double> v6_sighted, v6_blind;
  // For V5: per style, the sum of (rewrite − GIST) and |rewrite − GIST| per
  // criterion and overall, over the scenarios GIST could route.
  struct V5Sums {
    double delta[6] = {0, 0, 0, 0, 0, 0}, abs_delta[6] = {0, 0, 0, 0, 0, 0};
    int routes = 0, sentences = 0, rewritten = 0;
  };
  std::map<std::string, V5Sums> v5;

  std::map<std::string, metrics::InstructionSummary> by_method;
  std::map<std::string, LlmSums> llm_by_method;
  std::map<std::string, std::map<std::string, metrics::InstructionSummary>>
      by_difficulty;
  json rows = json::array();
  json examples = json::object();
  double main_seconds = 0.0;
  for (const scenes::Scenario& sc : scene.scenarios) {
    const auto s0 = std::chrono::steady_clock::now();
    std::string why;
    GIST_ASSIGN_OR_RETURN(auto texts, make_texts(sc.target, &why, true));
    const metrics::TruthRoute route = metrics::MakeTruthRoute(truth,
                                                              scene.entrance,
                                                              sc.route_m,
                                                              sc.goal_m,
                                                              sc.sku_id,
                                                              catalogue,
                                                              judge);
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
      v6_scores.push_back({static_cast<double>(e.judge.ego.score),
                           static_cast<double>(e.judge.landmark.score),
                           static_cast<double>(e.judge.cognitive.score),
                           static_cast<double>(e.judge.safety.score),
                           static_cast<double>(e.judge.universal.score),
                           e.judge.avg});
      v6_sighted.push_back(e.follow.success);
      if (method == "gist" && !text.empty()) {
        for (const metrics::StyleRewrite& rw :
             metrics::RewriteGistStyles(text)) {
          const metrics::JudgeScores js = metrics::Judge(
              metrics::ParseInstruction(rw.text, judge, sc.target),
              route,
              truth,
              judge);
          const double a[6] = {static_cast<double>(js.ego.score),
                               static_cast<double>(js.landmark.score),
                               static_cast<double>(js.cognitive.score),
                               static_cast<double>(js.safety.score),
                               static_cast<double>(js.universal.score),
                               js.avg};
          const auto& g = v6_scores.back();
          V5Sums& v = v5[rw.style];
          for (int k = 0; k < 6; ++k) {
            v.delta[k] += a[k] - g[k];
            v.abs_delta[k] += std::abs(a[k] - g[k]);
          }
          ++v.routes;
          v.sentences += rw.sentences;
          v.rewritten += rw.rewritten;
          row["gist"]["v5_" + rw.style] = {{"text", rw.text},
                                           {"judge", metrics::ToJson(js)}};
        }
      }
      for (const auto& [name, pp] : personas) {
        metrics::FollowTask task{e.parsed,
                                 scene.entrance,
                                 route,
                                 metrics::SeedOf(sc.id + "/" + method)};
        metrics::InstructionEvaluation pe = e;
        pe.follow = metrics::Follow(task, truth, pp);
        by_persona[name][method].Add(pe);
        if (name == "blind_cane") v6_blind.push_back(pe.follow.success);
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
  // One probe: GIST's instruction to `target`, followed from the entrance to
  // `placement` (nullopt: no ground-truth route to it).
  auto run_probe =
      [&](const std::string& target,
          const scenes::Placement& placement,
          const std::string& seed_key) -> Result<std::optional<json>> {
    const generators::GroundTruthRoute gt =
        oracle.RouteTo(placement.position_m.head<2>());
    if (!gt.reachable || gt.polyline_m.empty()) return std::optional<json>();
    std::string why;
    GIST_ASSIGN_OR_RETURN(auto texts, make_texts(target, &why, false));
    const metrics::TruthRoute route =
        metrics::MakeTruthRoute(truth,
                                scene.entrance,
                                gt.polyline_m,
                                gt.polyline_m.back(),
                                placement.sku_id,
                                catalogue,
                                judge);
    const metrics::InstructionEvaluation e =
        metrics::EvaluateInstruction(texts["gist"],
                                     target,
                                     scene.entrance,
                                     route,
                                     truth,
                                     judge,
                                     follower,
                                     metrics::SeedOf(seed_key));
    return std::optional<json>(json{{"target", target},
                                    {"level", placement.level},
                                    {"target_reason", why},
                                    {"text", texts["gist"]},
                                    {"follower_success", e.follow.success},
                                    {"success", e.follow.success >= 0.5}});
  };
  for (const scenes::Probe& p : scene.probes) {
    const scenes::Placement* placement = nullptr;
    for (const scenes::Placement& pl : scene.placements)
      if (pl.sku_id == p.sku_id) {
        placement = &pl;
        break;
      }
    if (!placement) continue;
    GIST_ASSIGN_OR_RETURN(std::optional<json> row,
                          run_probe(p.target, *placement, "probe/" + p.target));
    if (!row) continue;
    (*row)["bottom_shelf"] = p.bottom_shelf;
    (*row)["isolated"] = p.isolated;
    probe_success += (*row)["success"].get<bool>();
    probe_rate += (*row)["follower_success"].get<double>();
    probe_rows.push_back(std::move(*row));
  }
  // Random probes (issue 23): placements drawn at random on any shelf level,
  // none of the paper's probe products, scored like the paper's; nothing
  // about them is placed on purpose.
  json random_rows = json::array();
  int random_success = 0;
  double random_rate = 0.0;
  if (!scene.probes.empty()) {
    std::set<std::string> paper_skus;
    for (const scenes::Probe& p : scene.probes) paper_skus.insert(p.sku_id);
    std::vector<const scenes::Placement*> pool;
    for (const scenes::Placement& pl : scene.placements)
      if (!paper_skus.count(pl.sku_id)) pool.push_back(&pl);
    Rng rng(metrics::SeedOf(StrFormat(
        "random_probes/%llu", static_cast<unsigned long long>(scene.seed))));
    for (size_t i = 0; i < pool.size() && random_rows.size() < kRandomProbes;
         ++i) {
      const size_t j = i + static_cast<size_t>(rng.UniformInt(
                               0, static_cast<int64_t>(pool.size() - i) - 1));
      std::swap(pool[i], pool[j]);
      const scenes::Sku* sku = catalogue.Find(pool[i]->sku_id);
      if (sku == nullptr) continue;
      GIST_ASSIGN_OR_RETURN(
          std::optional<json> row,
          run_probe(sku->name, *pool[i], "random_probe/" + sku->id));
      if (!row) continue;
      random_success += (*row)["success"].get<bool>();
      random_rate += (*row)["follower_success"].get<double>();
      random_rows.push_back(std::move(*row));
    }
  }

  const double probe_seconds =
      scene.probes.empty()
          ? 0.0
          : std::chrono::duration<double>(std::chrono::steady_clock::now() - p0)
                .count();
  json out;
  out["judge_version"] = judge.version;
  out["follower_version"] = metrics::kFollowerVersion;
  for (const char* m : {"gist", "navcomposer", "naive"})
    out[m] = by_method[m].ToJson(m);
  json abl;
  for (const Method& a : ablations) abl[a.key] = by_method[a.key].ToJson(a.key);
  out["ablations"] = abl;
  if (!llm_writers.empty()) {
    // The paper's visual ablation (§6.4), judged like every method.
    json llm;
    int cardinal = 0;
    for (const auto& w : llm_writers) {
      const std::string k = llm_key(*w);
      llm[k.substr(4)] = by_method[k].ToJson(k);
      cardinal += w->cardinal_replies();
    }
    out["llm_instructions"] = {
        {"writer", llm_writers.front()->name()},
        {"visual_ablation", llm},
        {"navcomposer_summarizer", llm_summarizer->name()},
        {"navcomposer_llm",
         by_method["navcomposer_llm"].ToJson("navcomposer_llm")},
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
    for (const auto& [m, s] : methods) dj[m] = s.ToJson(d + "/" + m);
    diff[d] = dj;
  }
  out["by_difficulty"] = diff;
  // Follower figures per persona (the judge's scores do not change).
  json pers = json::object();
  for (const auto& [name, methods] : by_persona) {
    json pj;
    for (const auto& [m, sums] : methods) {
      const json all = sums.ToJson(name + "/" + m);
      json f;
      for (const char* k : metrics::InstructionSummary::kFollowerKeys)
        f[k] = all[k];
      pj[m] = std::move(f);
    }
    pers[name] = pj;
  }
  out["personas"] = pers;
  const auto r0 = std::chrono::steady_clock::now();
  if (!ranked_routes.empty()) {
    out["judge_robustness"] = metrics::JudgeRobustness(ranked,
                                                       ranked_parsed,
                                                       ranked_routes,
                                                       truth,
                                                       judge,
                                                       kRobustnessDraws,
                                                       /*seed=*/1);
    // V6: convergent validity with the follower, per instruction of the
    // three methods (research note §6; its target ρ(SC, SR) ≥ 0.4 is an
    // assumption, GROKE found |r| = 0.31).
    json rho = json::object();
    const char* names[] = {
        "ego", "landmark", "cognitive", "safety", "universal", "avg"};
    for (int k = 0; k < 6; ++k) {
      std::vector<double> col;
      for (const auto& row : v6_scores) col.push_back(row[k]);
      auto r = metrics::Spearman(col, v6_sighted);
      rho[names[k]] = r ? json(*r) : json(nullptr);
    }
    std::vector<double> ud;
    for (const auto& row : v6_scores) ud.push_back(row[4]);
    const auto rho_ud_blind = metrics::Spearman(ud, v6_blind);
    // System ranking by the judge's overall mean and by follower success.
    std::vector<std::string> by_judge = ranked, by_follower = ranked;
    std::stable_sort(
        by_judge.begin(), by_judge.end(), [&](const auto& a, const auto& b) {
          return by_method[a].avg > by_method[b].avg;
        });
    std::stable_sort(by_follower.begin(),
                     by_follower.end(),
                     [&](const auto& a, const auto& b) {
                       return by_method[a].success > by_method[b].success;
                     });
    const json& v7 = out["judge_robustness"];
    json pairs = v7["pairs"];
    json v7_safety = nullptr;
    if (pairs.contains("gist>navcomposer"))
      v7_safety = pairs["gist>navcomposer"]["safety"];
    json v5j = json::object();
    for (const auto& [style, v] : v5) {
      json d, ad;
      for (int k = 0; k < 6; ++k) {
        d[names[k]] = v.delta[k] / v.routes;
        ad[names[k]] = v.abs_delta[k] / v.routes;
      }
      double worst = 0.0;
      for (int k = 0; k < 5; ++k)
        worst = std::max(worst, std::abs(v.delta[k] / v.routes));
      v5j[style] = {
          {"routes", v.routes},
          {"sentences_rewritten",
           v.sentences ? json(static_cast<double>(v.rewritten) / v.sentences)
                       : json(nullptr)},
          {"mean_delta", d},
          {"mean_abs_delta", ad},
          {"within_0_5", worst <= 0.5}};
    }
    // V1 and V4 on the scenarios' ground-truth routes (metrics/
    // judge_validity.h): one-fault edits of a plain reference must lower
    // their criterion by >= 1; must-fail texts must score <= 2 overall.
    auto scores_of = [](const metrics::JudgeScores& j) {
      return std::array<double, 6>{static_cast<double>(j.ego.score),
                                   static_cast<double>(j.landmark.score),
                                   static_cast<double>(j.cognitive.score),
                                   static_cast<double>(j.safety.score),
                                   static_cast<double>(j.universal.score),
                                   j.avg};
    };
    struct CaseSums {
      int routes = 0, hits = 0, at_most_2 = 0;
      std::string targets;
      double delta[6] = {0, 0, 0, 0, 0, 0};
    };
    std::map<std::string, CaseSums> v1, v4;
    double ref_sum[6] = {0, 0, 0, 0, 0, 0};
    const size_t nr = ranked_routes.size();
    std::vector<std::string> references(nr);
    for (size_t k = 0; k < nr; ++k)
      references[k] =
          metrics::MakeValiditySet(
              ranked_routes[k], truth, judge, scene.scenarios[k].target, "")
              .reference;
    for (size_t k = 0; k < nr; ++k) {
      const std::string& target = scene.scenarios[k].target;
      const metrics::ValiditySet set =
          metrics::MakeValiditySet(ranked_routes[k],
                                   truth,
                                   judge,
                                   target,
                                   nr > 1 ? references[(k + 1) % nr] : "");
      auto judged = [&](const std::string& t) {
        return scores_of(
            metrics::Judge(metrics::ParseInstruction(t, judge, target),
                           ranked_routes[k],
                           truth,
                           judge));
      };
      const auto ref = judged(set.reference);
      for (int c = 0; c < 6; ++c) ref_sum[c] += ref[c];
      for (const metrics::ValidityCase& vc : set.v1) {
        const auto got = judged(vc.text);
        CaseSums& cs = v1[vc.name];
        cs.targets = vc.targets;
        ++cs.routes;
        bool hit = false;
        for (int c = 0; c < 5; ++c) {
          cs.delta[c] += got[c] - ref[c];
          if (ref[c] - got[c] >= 1.0 &&
              ("|" + vc.targets + "|")
                      .find("|" + std::string(names[c]) + "|") !=
                  std::string::npos)
            hit = true;
        }
        cs.delta[5] += got[5] - ref[5];
        cs.hits += hit;
      }
      for (const metrics::ValidityCase& vc : set.v4) {
        const auto got = judged(vc.text);
        CaseSums& cs = v4[vc.name];
        ++cs.routes;
        cs.at_most_2 += got[5] <= 2.0;
        for (int c = 0; c < 6; ++c) cs.delta[c] += got[c];
      }
    }
    json v1j = json::object(), v4j = json::object(), refj = json::object();
    for (int c = 0; c < 6; ++c) refj[names[c]] = nr ? ref_sum[c] / nr : 0.0;
    for (const auto& [name, cs] : v1) {
      json d;
      for (int c = 0; c < 6; ++c) d[names[c]] = cs.delta[c] / cs.routes;
      v1j[name] = {
          {"targets", cs.targets},
          {"routes", cs.routes},
          {"targeted_drop_share", static_cast<double>(cs.hits) / cs.routes},
          {"mean_delta", d}};
    }
    for (const auto& [name, cs] : v4) {
      json m;
      for (int c = 0; c < 6; ++c) m[names[c]] = cs.delta[c] / cs.routes;
      v4j[name] = {{"routes", cs.routes},
                   {"share_overall_at_most_2",
                    static_cast<double>(cs.at_most_2) / cs.routes},
                   {"mean", m}};
    }
    // V3: the parser against the hand-annotated gold set (metrics/
    // parser_gold.h); it does not depend on the scene.
    GIST_ASSIGN_OR_RETURN(
        const metrics::ParserGold parser_gold,
        metrics::ParserGold::Load(metrics::ParserGold::DefaultPath()));
    out["judge_validity"] = {
        {"judge_version", judge.version},
        {"v3", metrics::ToJson(metrics::ScoreParserGold(parser_gold, judge))},
        {"follower_version", metrics::kFollowerVersion},
        {"v1",
         {{"reference_mean", refj},
          {"edits", v1j},
          {"target",
           "the targeted criterion drops by >= 1 on >= 90 % of routes"}}},
        {"v4", {{"cases", v4j}, {"target", "overall <= 2.0 for every case"}}},
        {"v5",
         {{"styles", v5j},
          {"rule",
           "GIST's instruction rewritten by fixed rules into other styles "
           "with the same content (metrics/judge_validity.h); mean_delta = "
           "rewrite - GIST per criterion"},
          {"target", "|mean delta| <= 0.5 per criterion"}}},
        {"v6",
         {{"instructions", static_cast<int>(v6_sighted.size())},
          {"methods", ranked},
          {"spearman_vs_sighted_success", rho},
          {"spearman_universal_vs_blind_success",
           rho_ud_blind ? json(*rho_ud_blind) : json(nullptr)},
          {"target", "rho(safety, success) >= 0.4 [assumption]"},
          {"ranking_by_judge", by_judge},
          {"ranking_by_follower", by_follower},
          {"rankings_agree", by_judge == by_follower}}},
        {"v7",
         {{"draws", v7["draws"]},
          {"ranking_kept", v7["ranking_kept"]},
          {"gist_above_navcomposer_on_safety", v7_safety},
          {"target", ">= 0.95 of draws"}}}};
  }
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
  out["random_probes"] = {
      {"targets", static_cast<int>(random_rows.size())},
      {"success", random_success},
      {"mean_follower_success",
       random_rows.empty() ? 0.0 : random_rate / random_rows.size()},
      {"rule",
       StrFormat("%d stocked placements drawn at random (any shelf level; "
                 "not the paper's probe products), scored like the probe",
                 static_cast<int>(kRandomProbes))},
      {"rows", random_rows}};
  out["examples"] = examples;
  out["scenarios"] = rows;
  out["paper"] = metrics::PaperInstructionReference();
  out["config"] = {
      {"judge", judge.version},
      {"judge_sha", judge.sha},
      {"follower_version", metrics::kFollowerVersion},
      {"follower_sha", metrics::FollowerConfigHash()},
      {"follower", metrics::ToJson(follower)},
      {"navcomposer", instructions::ToJson(nav_options)},
      {"describer", "simulated-vlm"},
      {"describer_options",
       generators::ToJson(generators::SimulatedDescriberOptions{})},
      {"bootstrap_draws", metrics::InstructionSummary::kBootstrapDraws}};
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
