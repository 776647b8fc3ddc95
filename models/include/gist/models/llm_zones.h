// Zone assignment of a labelled product (paper §4.1, where the VLM maps
// categories to the 18 zones) on an OpenAI-compatible endpoint, in place of
// the ontology's keyword resolution: one request per distinct label (prompt
// scenes/data/prompts/zones_v1.json, the ontology's zone ids and names),
// answered {"zone": "<zone id>"} or {"zone": ""}. The answer is remembered
// for the label, so repeated labels cost nothing (and the response cache
// makes a rerun free).
//
// A reply that does not parse, or names a zone id the ontology does not
// have, is a recorded failure (failures()) and the label gets no zone ("").
// A failed request cannot be returned through ZoneOf: it is recorded in
// errors() and the caller must check it after the build (the harness fails
// the command).
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"
#include "gist/semantic/ontology.h"

namespace gist::models {

class LlmZoneAssigner : public semantic::ZoneAssigner {
 public:
  // `client` and `ontology` must outlive the assigner.
  LlmZoneAssigner(ChatClient* client, const semantic::Ontology& ontology);
  // Thread-safe.
  std::string ZoneOf(const semantic::ProductLabel& label) const override;

  std::string name() const;  // "llm:<model>/zones_v1"
  std::vector<std::string> failures() const;
  std::vector<std::string> errors() const;

 private:
  ChatClient* client_;
  const semantic::Ontology& ontology_;
  Prompt prompt_;
  std::string zone_list_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::string> memo_;
  mutable std::vector<std::string> failures_, errors_;
};

// Parses {"zone": "<id>"}; the id must be one of the ontology's or "".
Result<std::string> ParseZoneReply(const std::string& content,
                                   const semantic::Ontology& ontology);

}  // namespace gist::models
