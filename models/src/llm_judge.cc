#include "gist/models/llm_judge.h"

#include "gist/common/strings.h"

namespace gist::models {

using nlohmann::json;

json ToJson(const LlmJudgeScores& s) {
  json j;
  json reasons = json::object(), failures = json::object();
  for (size_t k = 0; k < kJudgeCriteria.size(); ++k) {
    const LlmCriterion& c = s.criteria[k];
    j[kJudgeCriteria[k]] = c.score ? json(*c.score) : json(nullptr);
    if (c.score) reasons[kJudgeCriteria[k]] = c.reason;
    if (!c.failure.empty()) failures[kJudgeCriteria[k]] = c.failure;
  }
  j["avg"] = s.avg ? json(*s.avg) : json(nullptr);
  j["failures"] = s.failures;
  j["reasons"] = reasons;
  if (!failures.empty()) j["failed"] = failures;
  return j;
}

Result<LlmCriterion> ParseJudgeReply(const std::string& content) {
  const json j = json::parse(content, nullptr, false);
  if (j.is_discarded()) return ParseError("the reply is not JSON");
  if (!j.is_object() || !j.contains("score"))
    return ParseError("the reply has no \"score\"");
  const json& s = j["score"];
  if (!s.is_number_integer())
    return ParseError("\"score\" = " + s.dump() + ": must be an integer 1..5");
  const int64_t v = s.get<int64_t>();
  if (v < 1 || v > 5)
    return ParseError("\"score\" = " + s.dump() + ": must be in [1, 5]");
  LlmCriterion c;
  c.score = static_cast<int>(v);
  if (j.contains("reason") && j["reason"].is_string())
    c.reason = j["reason"].get<std::string>();
  return c;
}

std::string DescribeTruthRoute(const metrics::TruthRoute& route) {
  std::string out;
  for (size_t i = 0; i < route.segments.size(); ++i) {
    const auto& s = route.segments[i];
    out += StrFormat("Segment %zu: %s, then walk %.1f m.\n",
                     i + 1,
                     s.turn.empty() ? "continue straight from the entrance"
                                    : ("turn " + s.turn).c_str(),
                     s.length_m);
  }
  out += StrFormat("Total %.1f m, %d decision points.",
                   route.length_m,
                   route.decision_points);
  if (!route.goal_side.empty())
    out += " The target is on the " + route.goal_side + " at the end.";
  if (!route.goal_zone.empty()) out += " Its zone: " + route.goal_zone + ".";
  return out;
}

LlmJudge::LlmJudge(ChatClient* client) : client_(client) {
  auto p = LoadPrompt("judge_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
  for (const char* c : kJudgeCriteria)
    GIST_CHECK(prompt_.texts.contains(c), "judge_v1 lacks a rubric");
}

std::string LlmJudge::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file;
}

Result<LlmJudgeScores> LlmJudge::Judge(const std::string& text,
                                       const std::string& target,
                                       const metrics::TruthRoute& route) const {
  LlmJudgeScores out;
  const std::string route_text = DescribeTruthRoute(route);
  double sum = 0.0;
  for (size_t k = 0; k < kJudgeCriteria.size(); ++k) {
    GIST_ASSIGN_OR_RETURN(
        std::string user,
        prompt_.Fill(prompt_.user,
                     {{"criterion", kJudgeCriteria[k]},
                      {"rubric", prompt_.texts.at(kJudgeCriteria[k])},
                      {"target", target},
                      {"route", route_text},
                      {"text", text}}));
    ChatRequest r;
    r.messages = {{"system", {Text(prompt_.system)}},
                  {"user", {Text(std::move(user))}}};
    auto reply = client_->Complete(r);
    if (!reply)
      return std::unexpected(reply.error().WithContext(std::string("judge, ") +
                                                       kJudgeCriteria[k]));
    auto c = ParseJudgeReply(reply->content);
    if (c) {
      out.criteria[k] = *std::move(c);
      sum += *out.criteria[k].score;
    } else {
      out.criteria[k].failure = c.error().message;
      ++out.failures;
    }
  }
  if (out.failures == 0) out.avg = sum / kJudgeCriteria.size();
  return out;
}

}  // namespace gist::models
