// The paper's LLM judge (§6.2) on an OpenAI-compatible endpoint: one request
// per criterion (ego, landmark, cognitive, safety, universal; rubrics in
// scenes/data/prompts/judge_v1.json), given the instruction text, the target
// and the ground-truth route (segments with their turns and lengths, the
// goal's side), answering {"score": <integer 1..5>, "reason": "..."}.
//
// Scores are parsed strictly: "score" must be a JSON integer in [1, 5]
// (3.5, "4" or 6 do not parse). A reply that does not parse is a recorded
// failure of that criterion — its score is absent, never a midpoint — and
// the average is absent unless all five parsed. A failed request (endpoint
// down after the retries, a cache miss in cache-only mode) is an error.
//
//   LlmJudge judge(client.get());
//   GIST_ASSIGN_OR_RETURN(LlmJudgeScores s, judge.Judge(text, target, route));
//   s.criteria[0].score;  // std::optional<int>
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gist/metrics/instruction_judge.h"
#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"

namespace gist::models {

inline constexpr std::array<const char*, 5> kJudgeCriteria = {
    "ego", "landmark", "cognitive", "safety", "universal"};

struct LlmCriterion {
  std::optional<int> score;  // 1..5; absent when the reply did not parse
  std::string reason;        // the model's reason
  std::string failure;       // what did not parse ("" when it did)
};

struct LlmJudgeScores {
  std::array<LlmCriterion, 5> criteria;  // in kJudgeCriteria order
  std::optional<double> avg;             // mean of five parsed scores
  int failures = 0;
};
// {"ego": 5, ..., "avg": 4.6, "failures": 0, "reasons": {...}}, null
// for a criterion that failed.
nlohmann::json ToJson(const LlmJudgeScores& s);

// Parses one criterion's reply.
Result<LlmCriterion> ParseJudgeReply(const std::string& content);

// The route as the judge reads it: "Segment 1: walk 11.2 m (start) ...".
std::string DescribeTruthRoute(const metrics::TruthRoute& route);

class LlmJudge {
 public:
  // GIST_CHECKs that the embedded prompt loads.
  explicit LlmJudge(ChatClient* client);
  std::string name() const;  // "llm:<model>/judge_v1"
  // An empty text is judged like any other (the rubric says 1).
  Result<LlmJudgeScores> Judge(const std::string& text,
                               const std::string& target,
                               const metrics::TruthRoute& route) const;

 private:
  ChatClient* client_;
  Prompt prompt_;
};

}  // namespace gist::models
