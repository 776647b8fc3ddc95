// The evaluators `gist map` runs after occupancy, topology, scenarios,
// products and zones. Each returns its block of metrics.json (written under
// the key in the comment), or null when it does not apply to this map (a
// geometry-only map has nothing to search or localize against).
#pragma once

#include <nlohmann/json.hpp>

#include "gist/common/status.h"
#include "scoring/scoring_context.h"

namespace gist::harness {

// "search": the scene's query set run through gist_core's search (issue 6).
Result<nlohmann::json> ScoreSearchQueries(const ScoringContext& ctx);

// "localization": the one-shot localizer and the particle filter (issue 7).
Result<nlohmann::json> ScoreLocalization(const ScoringContext& ctx);

// "instructions": generated route instructions, judged and followed (issue 8).
Result<nlohmann::json> ScoreInstructions(const ScoringContext& ctx);

}  // namespace gist::harness
