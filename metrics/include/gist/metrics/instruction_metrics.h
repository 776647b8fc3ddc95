// Route-instruction evaluation of one text (judge + follower) and the
// paper's reference numbers (paper §6.2–6.4) to print beside ours.
//
//   InstructionEvaluation e = EvaluateInstruction(text, "Swad Blackeye Peas",
//                                                 start, route, truth,
//                                                 judge_cfg, follower, seed);
//   e.judge.avg; e.follow.success;
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"

namespace gist::metrics {

// The paper's difficulty classes by ground-truth route length: short
// < 5 m, medium < 10 m, long otherwise.
enum class Difficulty { kShort, kMedium, kLong };
Difficulty DifficultyOf(double route_length_m);
std::string_view DifficultyName(Difficulty d);  // "short", "medium", "long"

struct InstructionEvaluation {
  ParsedInstruction parsed;
  JudgeScores judge;
  FollowOutcome follow;
};

// Parses `text`, judges it against `route` and follows it `params.trials`
// times (streams seeded by params.seed and task_seed).
InstructionEvaluation EvaluateInstruction(const std::string& text,
                                          const std::string& target,
                                          const scenes::Pose2& start,
                                          const TruthRoute& route,
                                          const TruthStore& truth,
                                          const JudgeConfig& judge,
                                          const FollowerParams& params,
                                          uint64_t task_seed);

// Research note §6, V7: is the ranking of the methods a property of the
// instructions or of the judge's weights? `draws` perturbed judge configs:
// each criterion's weights drawn from a Dirichlet centred on the defaults
// (concentration 20), each score threshold moved by U(−0.05, 0.05) (kept in
// order), the grounding radius r_g drawn from {2.5, 3.0, 3.5} m. Every
// method's instructions (parsed once; `parsed[m][k]` is method m's on
// `routes[k]`) are judged again on each draw. The result names the default
// ranking by overall mean and, for each pair in that order, the share of
// draws that keep it on the overall mean and on Safety & Completeness; and
// the share of draws that keep the whole ranking.
nlohmann::json JudgeRobustness(
    const std::vector<std::string>& methods,
    const std::vector<std::vector<ParsedInstruction>>& parsed,
    const std::vector<TruthRoute>& routes,
    const TruthStore& truth,
    const JudgeConfig& base,
    int draws,
    uint64_t seed);

// A 95 % interval: the 2.5th and 97.5th percentiles of bootstrap means.
struct Interval {
  double lo = 0.0, hi = 0.0;
};
nlohmann::json ToJson(const Interval& i);  // [lo, hi]

// A method's mean follower success over routes with a two-level bootstrap
// (research note §6: "over routes, and over trials for the follower"): each
// of `draws` resamples the routes with replacement and, within each drawn
// route, its trials (a Binomial(trials, successes / trials) draw).
// Deterministic in `seed`. Empty input: {0, 0}.
Interval BootstrapSuccess(const std::vector<FollowOutcome>& per_route,
                          int draws,
                          uint64_t seed);

// Percentile bootstrap of the mean of `values` (one per route).
Interval BootstrapMean(const std::vector<double>& values,
                       int draws,
                       uint64_t seed);

// Spearman's rank correlation (average ranks for ties); nullopt when fewer
// than 3 pairs or either side is constant.
std::optional<double> Spearman(const std::vector<double>& a,
                               const std::vector<double>& b);

// The paper's numbers: the multi-criteria figure's values quoted in its text
// (GIST Visual 4.43 overall, 5/5 ego; NavComposer 1.80 safety), the visual
// ablation table (GIST Visual, Topology/Map only, Text-only, Naive + Map),
// the difficulty table and the probe (8/10). Values the paper does not print
// are null.
nlohmann::json PaperInstructionReference();

// A stable 64-bit seed from a string ("s01/gist").
uint64_t SeedOf(std::string_view key);

// A method's figures over the routes it was evaluated on: the five criteria,
// the overall mean with its bootstrap 95 % interval, and the follower's SR
// (with its two-level bootstrap interval), SR@3 m, OSR, SPL, nDTW, SDTW, CLS
// and navigation error; means over the routes added.
struct InstructionSummary {
  static constexpr int kBootstrapDraws = 1000;
  static constexpr const char* kCriteria[] = {
      "ego", "landmark", "cognitive", "safety", "universal"};
  static constexpr const char* kFollowerKeys[] = {"follower_success",
                                                  "follower_success_ci95",
                                                  "follower_success_3m",
                                                  "oracle_success",
                                                  "spl",
                                                  "ndtw",
                                                  "sdtw",
                                                  "cls",
                                                  "navigation_error_m"};
  double c[5] = {0, 0, 0, 0, 0};
  double avg = 0, success = 0, success_3m = 0, oracle = 0, spl = 0, ndtw = 0,
         sdtw = 0, cls = 0, ne = 0;
  int n = 0;
  std::vector<FollowOutcome> outcomes;  // per route
  std::vector<double> avgs;

  void Add(const InstructionEvaluation& e);
  // Means over the routes; null (not 0) when there were none. `seed` names
  // the bootstrap streams ("gist", "blind_cane/gist").
  nlohmann::json ToJson(const std::string& seed) const;
};

}  // namespace gist::metrics
