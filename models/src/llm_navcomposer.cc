#include "gist/models/llm_navcomposer.h"

#include "gist/models/llm_instructions.h"

namespace gist::models {

LlmNavComposerSummarizer::LlmNavComposerSummarizer(ChatClient* client)
    : client_(client) {
  auto p = LoadPrompt("navcomposer_v1");
  GIST_CHECK(p.has_value(), p ? "" : p.error().message);
  prompt_ = *std::move(p);
}

std::string LlmNavComposerSummarizer::name() const {
  return "llm:" + client_->options().model + "/" + prompt_.file;
}

Result<std::string> LlmNavComposerSummarizer::Summarize(
    const std::string& trace, const std::string& target) const {
  if (trace.empty())
    return InvalidArgument("LlmNavComposerSummarizer: the trace is empty");
  if (target.empty())
    return InvalidArgument("LlmNavComposerSummarizer: the target is empty");
  GIST_ASSIGN_OR_RETURN(
      std::string user,
      prompt_.Fill(prompt_.user, {{"trace", trace}, {"target", target}}));
  ChatRequest request;
  request.messages = {{"system", {Text(prompt_.system)}},
                      {"user", {Text(std::move(user))}}};
  GIST_ASSIGN_OR_RETURN(ChatReply reply, client_->Complete(request));
  auto text = ParseInstructionReply(reply.content);
  if (!text) return std::unexpected(text.error().WithContext(prompt_.file));
  return text;
}

}  // namespace gist::models
