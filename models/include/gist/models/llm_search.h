// Intent-aware search (paper §4.2) on an OpenAI-compatible endpoint, in place
// of the ontology matcher: the model is given the query and the names of the
// products on the map (prompt scenes/data/prompts/search_v1.json) and answers
//   {"intent": "product" | "category" | "attribute" | "dish",
//    "dish": "", "ingredients": ["basmati rice", ...],
//    "exact": [{"name": "<a name from the list>", "reason": "...",
//               "ingredient": "<for dishes>"}],
//    "alternative": [...], "related": [...]}
// which becomes a semantic::SearchAnswer as the offline search returns it
// (hits with their product, zone and reason; one target per query, or per
// ingredient of a dish: its first exact hit, else its first alternative).
//
// Parsing is strict: every field above must be present with its type; a
// name that is not on the map is not a hit (the model invented it) and is
// listed in the answer's notes. A reply that does not parse is a recorded
// failure: SearchStatus::kNotFound with the reason in the message and notes,
// never a guess. A failed request is an error.
#pragma once

#include <string>
#include <string_view>

#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"
#include "gist/semantic/search.h"

namespace gist::models {

class LlmSearch {
 public:
  // `client` and `search` (for its products and their zones) must outlive
  // it.
  LlmSearch(ChatClient* client, const semantic::ProductSearch& search);
  std::string name() const;  // "llm:<model>/search_v1"
  Result<semantic::SearchAnswer> Search(std::string_view query,
                                        int max_results = 10) const;
  // Turns a reply into an answer (exposed for tests).
  Result<semantic::SearchAnswer> ParseReply(const std::string& content,
                                            std::string_view query,
                                            int max_results) const;

 private:
  ChatClient* client_;
  const semantic::ProductSearch& search_;
  Prompt prompt_;
  std::string product_list_;
};

}  // namespace gist::models
