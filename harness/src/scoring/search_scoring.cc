#include "scoring/evaluators.h"

namespace gist::harness {

// Not yet evaluated: metrics.json gets no block.
Result<nlohmann::json> ScoreSearchQueries(const ScoringContext& /*ctx*/) {
  return nlohmann::json();
}

}  // namespace gist::harness
