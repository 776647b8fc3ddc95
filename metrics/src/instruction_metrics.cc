#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {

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
                                          const semantic::Ontology& ontology,
                                          const JudgeConfig& judge,
                                          const FollowerParams& params,
                                          uint64_t task_seed) {
  InstructionEvaluation e;
  e.parsed = ParseInstruction(text, judge, ontology, target);
  e.judge = Judge(e.parsed, route, truth, judge);
  FollowTask task;
  task.instruction = e.parsed;
  task.start = start;
  task.route = route;
  task.task_seed = task_seed;
  e.follow = Follow(task, truth, params);
  return e;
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

}  // namespace gist::metrics
