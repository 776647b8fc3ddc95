// NavComposer's summariser (He et al. 2025, speaker/navcomposer.py) on an
// OpenAI-compatible endpoint: the per-key-frame trace of actions and the
// objects the vision model saw (instructions::NavComposerTrace) is given to
// an LLM with the prompt scenes/data/prompts/navcomposer_v1.json, which
// answers {"instructions": "..."}. It implements
// instructions::NavComposerSummarizer; `gist bench --llm` scores its text as
// the method "navcomposer_llm" beside the composer's own.
//
//   LlmNavComposerSummarizer s(client);
//   GIST_ASSIGN_OR_RETURN(std::string text, s.Summarize(trace, "Ghee"));
//
// Like NavComposer's, the prompt gives no map, no distances and no zones:
// only the trace and the target. A reply that does not parse is a
// ParseError naming the prompt.
#pragma once

#include <string>

#include "gist/instructions/navcomposer.h"
#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"

namespace gist::models {

class LlmNavComposerSummarizer : public instructions::NavComposerSummarizer {
 public:
  // `client` must outlive the summariser; GIST_CHECKs that the embedded
  // prompt loads.
  explicit LlmNavComposerSummarizer(ChatClient* client);

  // "llm:<model>/navcomposer_v1"
  std::string name() const override;
  Result<std::string> Summarize(const std::string& trace,
                                const std::string& target) const override;

 private:
  ChatClient* client_;
  Prompt prompt_;
};

}  // namespace gist::models
