// The paper's VLM labeller (§3.3) on an OpenAI-compatible endpoint: one
// request per 5×5 mosaic (the PNG image and the prompt
// scenes/data/prompts/labeler_v1.json), answered as
//   {"cells": [{"cell": 0, "is_product": true, "name": "Laxmi Chana Dal",
//               "brand": "Laxmi", "packaging": "bag",
//               "category": "Lentils & Pulses", "blurry": false}, ...]}
// with exactly one entry per filled cell, in cell order.
//
// Parsing is strict: the reply must be a JSON object whose "cells" array has
// one object per cell, each with "cell" equal to its index, the boolean
// "is_product" and "blurry" and the four string fields (other keys are
// ignored). A reply that does not parse is a *recorded failure*: the
// mosaic's cells come back as non-products (nothing is guessed) and
// failures() lists "mosaic 3: cells[2].brand: must be a string". A failed
// request (endpoint down after the retries, a cache miss in cache-only mode)
// is an error: the map cannot be built as asked.
//
//   LlmLabeler labeler(client.get());           // client outlives it
//   GIST_ASSIGN_OR_RETURN(auto labels, labeler.Label(request));
#pragma once

#include <string>
#include <vector>

#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"
#include "gist/semantic/labeler.h"

namespace gist::models {

class LlmLabeler : public semantic::Labeler {
 public:
  // GIST_CHECKs that the embedded prompt loads (it is compiled in).
  // `grid`: the mosaics' cells per side (MosaicOptions::grid).
  explicit LlmLabeler(ChatClient* client, int grid = 5);

  std::string name() const override;  // "llm:<model>/labeler_v1"
  Result<std::vector<semantic::ProductLabel>> Label(
      const semantic::LabelRequest& request) override;
  int calls() const override { return calls_; }

  // "mosaic <index>: <what did not parse>", one per failed reply.
  const std::vector<std::string>& failures() const { return failures_; }

 private:
  ChatClient* client_;
  Prompt prompt_;
  int grid_ = 5;
  int calls_ = 0;
  std::vector<std::string> failures_;
};

// Parses a labeller reply for `cells` cells (exposed for tests). Errors name
// the field: "cells[2].brand: must be a string".
Result<std::vector<semantic::ProductLabel>> ParseLabelReply(
    const std::string& content, int cells);

}  // namespace gist::models
