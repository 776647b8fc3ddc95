#include "gist/metrics/instruction_metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "gist/common/random.h"

namespace gist::metrics {
namespace {

// Gamma(shape, 1) by Marsaglia & Tsang (2000), on the project's Rng so that
// the draws are the same everywhere; shape < 1 through Gamma(shape + 1) ·
// U^(1/shape).
double Gamma(Rng& rng, double shape) {
  if (shape < 1.0) {
    const double u = 1.0 - rng.Uniform();
    return Gamma(rng, shape + 1.0) * std::pow(u, 1.0 / shape);
  }
  const double d = shape - 1.0 / 3.0, c = 1.0 / std::sqrt(9.0 * d);
  for (;;) {
    double x, v;
    do {
      x = rng.Normal();
      v = 1.0 + c * x;
    } while (v <= 0.0);
    v = v * v * v;
    const double u = 1.0 - rng.Uniform();
    if (std::log(u) < 0.5 * x * x + d - d * v + d * std::log(v)) return d * v;
  }
}

}  // namespace

Difficulty DifficultyOf(double route_length_m) {
  if (route_length_m < 5.0) return Difficulty::kShort;
  if (route_length_m < 10.0) return Difficulty::kMedium;
  return Difficulty::kLong;
}

std::string_view DifficultyName(Difficulty d) {
  switch (d) {
    case Difficulty::kShort:
      return "short";
    case Difficulty::kMedium:
      return "medium";
    case Difficulty::kLong:
      break;
  }
  return "long";
}

InstructionEvaluation EvaluateInstruction(const std::string& text,
                                          const std::string& target,
                                          const scenes::Pose2& start,
                                          const TruthRoute& route,
                                          const TruthStore& truth,
                                          const JudgeConfig& judge,
                                          const FollowerParams& params,
                                          uint64_t task_seed) {
  InstructionEvaluation e;
  e.parsed = ParseInstruction(text, judge, target);
  e.judge = Judge(e.parsed, route, truth, judge);
  FollowTask task;
  task.instruction = e.parsed;
  task.start = start;
  task.route = route;
  task.task_seed = task_seed;
  e.follow = Follow(task, truth, params);
  return e;
}

nlohmann::json JudgeRobustness(
    const std::vector<std::string>& methods,
    const std::vector<std::vector<ParsedInstruction>>& parsed,
    const std::vector<TruthRoute>& routes,
    const TruthStore& truth,
    const JudgeConfig& base,
    int draws,
    uint64_t seed) {
  using nlohmann::json;
  const size_t M = methods.size();
  // Means of (overall, safety) per method under one config.
  auto means = [&](const JudgeConfig& cfg) {
    std::vector<std::pair<double, double>> out(M, {0.0, 0.0});
    for (size_t m = 0; m < M; ++m) {
      for (size_t k = 0; k < routes.size(); ++k) {
        const JudgeScores j = Judge(parsed[m][k], routes[k], truth, cfg);
        out[m].first += j.avg;
        out[m].second += j.safety.score;
      }
    }
    return out;
  };
  const auto base_means = means(base);
  std::vector<size_t> order(M);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return base_means[a].first > base_means[b].first;
  });
  std::vector<std::vector<int>> kept_overall(M, std::vector<int>(M, 0)),
      kept_safety(M, std::vector<int>(M, 0));
  int whole = 0;
  Rng root(seed);
  for (int d = 0; d < draws; ++d) {
    Rng rng = root.Fork(static_cast<uint64_t>(d));
    JudgeConfig cfg = base;
    for (auto& [criterion, features] : cfg.weights) {
      double total = 0.0;
      for (const auto& [f, w] : features) total += w;
      if (total <= 0.0) continue;
      std::vector<double> g;
      double gsum = 0.0;
      for (const auto& [f, w] : features) {
        g.push_back(Gamma(rng, std::max(1e-3, 20.0 * w / total)));
        gsum += g.back();
      }
      size_t i = 0;
      for (auto& [f, w] : features) w = total * g[i++] / gsum;
    }
    for (double& t : cfg.thresholds) t += rng.Uniform(-0.05, 0.05);
    std::sort(cfg.thresholds.begin(), cfg.thresholds.end(), std::greater<>());
    static constexpr double kRadii[] = {2.5, 3.0, 3.5};
    cfg.ground_radius_m = kRadii[rng.UniformInt(0, 2)];
    const auto mm = means(cfg);
    bool all = true;
    for (size_t a = 0; a < M; ++a)
      for (size_t b = a + 1; b < M; ++b) {
        const size_t hi = order[a], lo = order[b];
        const bool o = mm[hi].first > mm[lo].first;
        kept_overall[a][b] += o;
        kept_safety[a][b] += mm[hi].second > mm[lo].second;
        all = all && o;
      }
    whole += all;
  }
  json ranking = json::array();
  for (size_t i : order) ranking.push_back(methods[i]);
  json pairs = json::object();
  const double n = std::max(1, draws);
  for (size_t a = 0; a < M; ++a)
    for (size_t b = a + 1; b < M; ++b)
      pairs[methods[order[a]] + ">" + methods[order[b]]] = {
          {"overall", kept_overall[a][b] / n},
          {"safety", kept_safety[a][b] / n},
          {"safety_default",
           base_means[order[a]].second > base_means[order[b]].second}};
  return {{"draws", draws},
          {"default_ranking", ranking},
          {"ranking_kept", whole / n},
          {"pairs", pairs},
          {"perturbation",
           "weights ~ Dirichlet(20 · default share) per criterion, "
           "thresholds ± U(0.05), r_g in {2.5, 3.0, 3.5} m"}};
}

nlohmann::json ToJson(const Interval& i) { return {i.lo, i.hi}; }

namespace {

Interval Percentiles(std::vector<double> means) {
  if (means.empty()) return {};
  std::sort(means.begin(), means.end());
  auto at = [&](double q) {
    const double x = q * static_cast<double>(means.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(x));
    const size_t j = std::min(i + 1, means.size() - 1);
    return means[i] + (x - static_cast<double>(i)) * (means[j] - means[i]);
  };
  return {at(0.025), at(0.975)};
}

}  // namespace

Interval BootstrapSuccess(const std::vector<FollowOutcome>& per_route,
                          int draws,
                          uint64_t seed) {
  if (per_route.empty() || draws < 1) return {};
  const Rng root(seed);
  const int64_t n = static_cast<int64_t>(per_route.size());
  std::vector<double> means;
  means.reserve(static_cast<size_t>(draws));
  for (int d = 0; d < draws; ++d) {
    Rng rng = root.Fork(static_cast<uint64_t>(d));
    double sum = 0.0;
    for (int64_t k = 0; k < n; ++k) {
      const FollowOutcome& o =
          per_route[static_cast<size_t>(rng.UniformInt(0, n - 1))];
      if (o.trials < 1) continue;
      const double p = static_cast<double>(o.successes) / o.trials;
      int hits = 0;
      for (int t = 0; t < o.trials; ++t) hits += rng.Bernoulli(p);
      sum += static_cast<double>(hits) / o.trials;
    }
    means.push_back(sum / static_cast<double>(n));
  }
  return Percentiles(std::move(means));
}

Interval BootstrapMean(const std::vector<double>& values,
                       int draws,
                       uint64_t seed) {
  if (values.empty() || draws < 1) return {};
  const Rng root(seed);
  const int64_t n = static_cast<int64_t>(values.size());
  std::vector<double> means;
  means.reserve(static_cast<size_t>(draws));
  for (int d = 0; d < draws; ++d) {
    Rng rng = root.Fork(static_cast<uint64_t>(d));
    double sum = 0.0;
    for (int64_t k = 0; k < n; ++k)
      sum += values[static_cast<size_t>(rng.UniformInt(0, n - 1))];
    means.push_back(sum / static_cast<double>(n));
  }
  return Percentiles(std::move(means));
}

std::optional<double> Spearman(const std::vector<double>& a,
                               const std::vector<double>& b) {
  const size_t n = std::min(a.size(), b.size());
  if (n < 3) return std::nullopt;
  auto ranks = [n](const std::vector<double>& v) {
    std::vector<size_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](size_t x, size_t y) {
      return v[x] < v[y];
    });
    std::vector<double> r(n);
    for (size_t i = 0; i < n;) {
      size_t j = i;
      while (j + 1 < n && v[idx[j + 1]] == v[idx[i]]) ++j;
      const double avg = 0.5 * static_cast<double>(i + j) + 1.0;
      for (size_t k = i; k <= j; ++k) r[idx[k]] = avg;
      i = j + 1;
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n;
  const double mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  if (saa <= 0.0 || sbb <= 0.0) return std::nullopt;
  return sab / std::sqrt(saa * sbb);
}

nlohmann::json PaperInstructionReference() {
  using nlohmann::json;
  auto row = [](json ego, json lm, json cog, json safe, json uni, json avg) {
    return json{{"ego", ego},
                {"landmark", lm},
                {"cognitive", cog},
                {"safety", safe},
                {"universal", uni},
                {"avg", avg}};
  };
  return {
      {"source",
       "paper §6.2 (text of the multi-criteria figure), Table visual-ablation, "
       "Table difficulty, §6.4 probe"},
      {"gist", row(5.00, 4.51, 4.31, 3.87, 4.47, 4.43)},
      {"navcomposer", row(nullptr, nullptr, nullptr, 1.80, nullptr, nullptr)},
      {"naive", row(nullptr, nullptr, nullptr, nullptr, nullptr, nullptr)},
      {"ablations",
       {{"topology_only", row(5.00, 4.60, 4.56, 4.00, 4.60, 4.55)},
        {"map_only", row(4.87, 4.62, 4.33, 3.98, 4.64, 4.49)},
        {"text_only", row(4.78, 3.78, 4.98, 3.07, 4.91, 4.30)},
        {"naive_map", row(4.93, 2.89, 4.56, 3.00, 4.24, 3.92)}}},
      {"by_difficulty",
       {{"short", {{"gist", 4.31}, {"navcomposer", 3.64}, {"naive", 3.27}}},
        {"medium", {{"gist", 4.10}, {"navcomposer", 3.82}, {"naive", 2.58}}},
        {"long", {{"gist", 4.59}, {"navcomposer", 3.75}, {"naive", 2.73}}}}},
      {"probe",
       {{"success", 8},
        {"targets", 10},
        {"failed", {"Ragi", "Gud (Jaggery)"}},
        {"why", "both on the bottom shelf, below the scan's view"}}},
  };
}

uint64_t SeedOf(std::string_view key) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (char c : key) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001b3ull;
  return h;
}

void InstructionSummary::Add(const InstructionEvaluation& e) {
  const CriterionScore* s[5] = {&e.judge.ego,
                                &e.judge.landmark,
                                &e.judge.cognitive,
                                &e.judge.safety,
                                &e.judge.universal};
  for (int k = 0; k < 5; ++k) c[k] += s[k]->score;
  avg += e.judge.avg;
  success += e.follow.success;
  success_3m += e.follow.success_3m;
  oracle += e.follow.oracle_success;
  spl += e.follow.spl;
  ndtw += e.follow.ndtw;
  sdtw += e.follow.sdtw;
  cls += e.follow.cls;
  ne += e.follow.navigation_error_m;
  outcomes.push_back(e.follow);
  avgs.push_back(e.judge.avg);
  ++n;
}

nlohmann::json InstructionSummary::ToJson(const std::string& seed) const {
  nlohmann::json j;
  if (n == 0) {
    for (const char* k : kCriteria) j[k] = nullptr;
    j["avg"] = j["avg_ci95"] = nullptr;
    for (const char* k : kFollowerKeys) j[k] = nullptr;
    j["scenarios"] = 0;
    return j;
  }
  const double d = n;
  for (int k = 0; k < 5; ++k) j[kCriteria[k]] = c[k] / d;
  j["avg"] = avg / d;
  j["avg_ci95"] = metrics::ToJson(
      BootstrapMean(avgs, kBootstrapDraws, SeedOf("avg/" + seed)));
  j["follower_success"] = success / d;
  j["follower_success_ci95"] = metrics::ToJson(
      BootstrapSuccess(outcomes, kBootstrapDraws, SeedOf("success/" + seed)));
  j["follower_success_3m"] = success_3m / d;
  j["oracle_success"] = oracle / d;
  j["spl"] = spl / d;
  j["ndtw"] = ndtw / d;
  j["sdtw"] = sdtw / d;
  j["cls"] = cls / d;
  j["navigation_error_m"] = ne / d;
  j["scenarios"] = n;
  return j;
}

}  // namespace gist::metrics
