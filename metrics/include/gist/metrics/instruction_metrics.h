// Route-instruction evaluation of one text (judge + follower) and the
// paper's reference numbers (paper §6.2–6.4) to print beside ours.
//
//   InstructionEvaluation e = EvaluateInstruction(text, "Swad Blackeye Peas",
//                                                 route, truth, ontology,
//                                                 judge_cfg, follower, seed);
//   e.judge.avg; e.follow.success;
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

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
                                          const semantic::Ontology& ontology,
                                          const JudgeConfig& judge,
                                          const FollowerParams& params,
                                          uint64_t task_seed);

// The paper's numbers: the multi-criteria figure's values quoted in its text
// (GIST Visual 4.43 overall, 5/5 ego; NavComposer 1.80 safety), the visual
// ablation table (GIST Visual, Topology/Map only, Text-only, Naive + Map),
// the difficulty table and the probe (8/10). Values the paper does not print
// are null.
nlohmann::json PaperInstructionReference();

// A stable 64-bit seed from a string ("s01/gist").
uint64_t SeedOf(std::string_view key);

}  // namespace gist::metrics
