// "search" of metrics.json: the query set of the store's kind
// (scenes/data/queries/<kind>.json) through gist_core's search on the map
// just built, each answer walked from the entrance as `gist search` would,
// scored by metrics/search_metrics.h. Latency goes to timings.json.
#include <algorithm>
#include <chrono>

#include "gist/common/strings.h"
#include "gist/metrics/search_metrics.h"
#include "gist/scenes/queries.h"
#include "gist/semantic/search.h"
#include "gist/semantic/search_route.h"
#include "scoring/evaluators.h"
#include "tasks/submission.h"

namespace gist::harness {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(
      v.size() - 1, static_cast<size_t>(std::ceil(q * double(v.size())) - 1));
  return v[i];
}

}  // namespace

Result<nlohmann::json> ScoreSearchQueries(const ScoringContext& ctx) {
  if (ctx.semantic == nullptr || ctx.ontology == nullptr)
    return nlohmann::json();
  const scenes::Scene& scene = ctx.store->scene;
  const std::string kind = scene.spec.value("kind", std::string("grocery"));
  auto set = scenes::EmbeddedQuerySet(kind);
  if (!set) {
    if (set.error().code == ErrorCode::kNotFound) return nlohmann::json();
    return std::unexpected(set.error());
  }
  const semantic::ZoneMap* zones =
      ctx.semantic->zones.zone_ids.empty() ? nullptr : &ctx.semantic->zones;
  semantic::ProductSearch search(
      *ctx.ontology, ctx.semantic->products.products, zones);
  const Eigen::Vector2d start_m = scene.entrance.p_m;

  std::vector<metrics::QueryRun> runs;
  std::vector<double> search_ms, route_ms;
  using Clock = std::chrono::steady_clock;
  for (const scenes::SearchQuery& q : set->queries) {
    const auto t0 = Clock::now();
    GIST_ASSIGN_OR_RETURN(semantic::SearchAnswer answer, search.Search(q.text));
    const auto t1 = Clock::now();
    GIST_ASSIGN_OR_RETURN(semantic::SearchRoute route,
                          semantic::RouteToTargets(&answer,
                                                   ctx.topology->graph,
                                                   *ctx.built,
                                                   start_m,
                                                   ctx.params->route));
    const auto t2 = Clock::now();
    search_ms.push_back(
        std::chrono::duration<double, std::milli>(t1 - t0).count());
    route_ms.push_back(
        std::chrono::duration<double, std::milli>(t2 - t1).count());
    metrics::QueryRun run;
    run.query = &q;
    run.answer = std::move(answer);
    if (route.plan && route.plan->ok()) run.route_m = route.plan->length_m;
    if (ctx.answers != nullptr) {
      if (!ctx.answers->search) ctx.answers->search.emplace();
      tasks::SubmittedAnswer a{.query = q.id, .route_m = run.route_m};
      for (const semantic::SearchTarget& t : run.answer.targets) {
        if (t.kind == semantic::TargetKind::kProduct) {
          const semantic::SearchHit& h = run.answer.hits[t.hit];
          a.targets.push_back({tasks::TargetKind::kProduct,
                               h.name,
                               t.position_m,
                               h.brand,
                               h.category});
        } else if (t.kind == semantic::TargetKind::kZone) {
          a.targets.push_back(
              {tasks::TargetKind::kZone, t.zone_name, t.position_m});
        }
      }
      ctx.answers->search->push_back(std::move(a));
    }
    runs.push_back(std::move(run));
  }
  metrics::SearchTruth truth;
  truth.scene = &scene;
  truth.catalogue = &ctx.store->catalogue;
  truth.grid = &ctx.store->occupancy;
  truth.zone_raster = &ctx.store->zone_raster;
  truth.products = &ctx.semantic->products.products;
  const metrics::SearchScore score = metrics::ScoreSearch(runs, truth);
  nlohmann::json out = metrics::ToJson(score);
  out["query_set"] = "queries/" + kind + ".json";
  // The paper's two examples, as the search answered them.
  nlohmann::json examples = nlohmann::json::array();
  for (const auto& run : runs) {
    if (run.query->text != "vegan protein" &&
        run.query->text != "biryani ingredients")
      continue;
    nlohmann::json targets = nlohmann::json::array();
    for (const auto& t : run.answer.targets) {
      targets.push_back(
          {{"label", t.label},
           {"kind", std::string(semantic::TargetKindName(t.kind))},
           {"what",
            t.kind == semantic::TargetKind::kProduct
                ? run.answer.hits[t.hit].name
                : t.zone_name},
           {"reason", t.reason}});
    }
    examples.push_back(
        {{"query", run.query->text},
         {"status", std::string(semantic::SearchStatusName(run.answer.status))},
         {"message", run.answer.message},
         {"targets", std::move(targets)}});
  }
  out["examples"] = std::move(examples);
  if (ctx.timings != nullptr) {
    (*ctx.timings)["search"] = {
        {"queries", static_cast<int>(search_ms.size())},
        {"products", static_cast<int>(ctx.semantic->products.products.size())},
        {"query_median_ms", Percentile(search_ms, 0.5)},
        {"query_p99_ms", Percentile(search_ms, 0.99)},
        {"query_max_ms", Percentile(search_ms, 1.0)},
        {"route_median_ms", Percentile(route_ms, 0.5)},
        {"route_p99_ms", Percentile(route_ms, 0.99)}};
    // The slowest queries, to see what the tail is made of.
    std::vector<size_t> order(search_ms.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return search_ms[a] > search_ms[b];
    });
    nlohmann::json slowest = nlohmann::json::array();
    for (size_t k = 0; k < std::min<size_t>(5, order.size()); ++k) {
      const auto& q = *runs[order[k]].query;
      slowest.push_back({{"id", q.id},
                         {"type", q.type},
                         {"text", q.text},
                         {"ms", search_ms[order[k]]}});
    }
    (*ctx.timings)["search"]["slowest"] = std::move(slowest);
  }
  return out;
}

}  // namespace gist::harness
