// The paper's instruction writer (§4.4) on an OpenAI-compatible endpoint: a
// VLM given the annotated map image, the route's segments and its landmarks
// (prompt scenes/data/prompts/instructions_v1.json), answering
// {"instructions": "..."}. It implements instructions::LanguageModel, so
// `gist route --method llm` and the instruction scoring use it in place of
// the template.
//
// The paper's visual ablation (§6.4) is the `visual` option:
//   kFull          occupancy map + graph + route + landmarks, and the text
//   kTopologyOnly  graph + route + landmarks on white (no occupancy), text
//   kMapOnly       occupancy + route (no graph lines), text
//   kTextOnly      no image: segments, landmarks and target as text only
//   kNaiveMap      bare occupancy with start and goal markers and only the
//                  Naive baseline's facts (target, straight-line distance,
//                  store size): no segments, no product names
//
// The text given: "Segment 1: walk about 11.2 m straight ahead." "Segment
// 2: turn right (90 degrees), then walk 3.1 m." "Landmark 1: Pickles, on
// your left during segment 1, 4.0 m into it." "Target: ..., in the ...
// section, on your left at the end." Distances and angles are rounded to
// 0.1 m / 1 degree, so equal prompts give byte-identical requests.
//
// Cardinal directions are forbidden by the prompt; a reply that uses one
// (north, south, east, west, their compounds and -ward(s) forms, as whole
// words; not "eastern": a spice brand) is kept —
// the judges penalise it — and counted in cardinal_replies(). A reply that
// does not parse is a ParseError: the caller records the failure (the
// scoring judges it as an empty text), never a stand-in text.
#pragma once

#include <atomic>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "gist/instructions/instructions.h"
#include "gist/map/occupancy_grid.h"
#include "gist/models/chat_client.h"
#include "gist/models/prompt.h"
#include "gist/topology/graph.h"

namespace gist::models {

enum class VisualInput { kFull, kTopologyOnly, kMapOnly, kTextOnly, kNaiveMap };
// "full", "topology_only", "map_only", "text_only", "naive_map".
std::string_view VisualInputName(VisualInput v);
Result<VisualInput> ParseVisualInput(std::string_view name);

class LlmLanguageModel : public instructions::LanguageModel {
 public:
  // `client`, `grid` and `graph` must outlive the model; GIST_CHECKs that
  // the embedded prompt loads.
  LlmLanguageModel(ChatClient* client,
                   const map::OccupancyGrid* grid,
                   const topology::Graph* graph,
                   VisualInput visual = VisualInput::kFull);

  // "llm:<model>/instructions_v1/full"
  std::string name() const override;
  Result<std::string> Write(
      const instructions::RoutePrompt& prompt) const override;

  // The image and the text Write sends for `prompt` (empty image for
  // kTextOnly).
  cv::Mat Image(const instructions::RoutePrompt& prompt) const;
  Result<std::string> Inputs(const instructions::RoutePrompt& prompt) const;

  int cardinal_replies() const { return cardinal_replies_; }

 private:
  ChatClient* client_;
  const map::OccupancyGrid* grid_;
  const topology::Graph* graph_;
  VisualInput visual_;
  Prompt prompt_;
  mutable std::atomic<int> cardinal_replies_{0};
};

// True when `text` uses a cardinal direction as a whole word.
bool HasCardinalWord(std::string_view text);
// Parses {"instructions": "<non-empty text>"}.
Result<std::string> ParseInstructionReply(const std::string& content);

}  // namespace gist::models
