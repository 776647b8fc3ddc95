// Route instructions (paper §4.4, §5.1): the GIST generator, its information
// ablations and the Naive baseline.
//
// GIST: the route's segments, turns, distances and landmarks (landmarks.h),
// and the target, become a short spoken text: egocentric (left / right /
// straight ahead, never a cardinal direction), chunked (one sentence per
// walk-then-turn), distances rounded as people say them ("about 5 meters"),
// permanent landmarks (mapped product categories and the target's zone), and
// a definite end ("The Swad Blackeye Peas are on your left."). The paper has
// a VLM write the text; here the writer is a `LanguageModel` whose offline
// default is the deterministic template below, so an LLM client can replace
// it without touching the callers.
//
//   RoutePrompt prompt = MakeRoutePrompt(route, landmarks, "Swad Blackeye
//   Peas",
//                                        "Lentils, beans & pulses");
//   TemplateLanguageModel gist({});
//   GIST_ASSIGN_OR_RETURN(std::string text, gist.Write(prompt));
//   // "Walk straight ahead for about 11 meters, passing the Condiments on
//   //  your right, then turn right. Walk about 2 meters ... on your left."
//
// Naive baseline (paper §5.1): only the target name, the total distance, the
// store's dimensions and the allocentric cardinal direction from the start —
// what "Naive Gemini" was given.
//
// Every text is a pure function of its inputs and options: byte-identical
// for equal inputs.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/instructions/landmarks.h"
#include "gist/routing/route.h"

namespace gist::instructions {

struct InstructionOptions {
  // Name mapped product categories passed along the way ("passing the
  // Pickles on your left"). false = the text-only ablation: no landmarks.
  bool landmarks = true;
  // At most this many landmarks per segment, nearest its midpoint first
  // (one keeps a clause to one landmark: working memory, research note
  // R12). Range [1, 5].
  int max_landmarks_per_segment = 1;
  // Say how far to walk ("about 5 meters"). false = the no-distance
  // ablation.
  bool distances = true;
  // One sentence per walk-then-turn chunk (paper §4.4: collinear legs merged
  // into one forward distance, a turn command at each > 30° change). false =
  // the no-chunking ablation: every leg of the path between graph nodes is
  // its own "walk" sentence and every turn its own sentence.
  bool chunking = true;
  // Name the target's zone at the end ("in the Pickles section") when it is
  // known: a permanent landmark for the last step.
  bool zone = true;
  // Distances at or above this are rounded to coarse_round_m, below it to
  // fine_round_m (people say "about 3 meters", "about 15 meters"). Below
  // 1 m a walk is "a few steps". Metres, ranges (0, 100], (0, 10], (0, 20].
  double coarse_above_m = 20.0;
  double fine_round_m = 1.0;
  double coarse_round_m = 5.0;

  // InvalidArgument naming the field, e.g.
  // "instructions.fine_round_m = 0: must be in (0, 10]".
  Status Validate() const;
};
nlohmann::json ToJson(const InstructionOptions& o);
// Strict: unknown keys are errors naming "<source>.<key>"; validated.
Result<InstructionOptions> InstructionOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source);

// A distance as people say it: "a few steps" (< 1 m), "about 1 meter",
// "about 5 meters", "about 15 meters" (rounded as the options say).
std::string SpokenDistance(double metres, const InstructionOptions& options);

// What the writer is given (the paper's GIST Text/Visual inputs without the
// image): the route, its landmarks and the target.
struct RoutePrompt {
  routing::RouteResult route;       // an ok route
  std::vector<Landmark> landmarks;  // FindLandmarks of the route
  std::string target;               // "Swad Blackeye Peas"
  // The zone the target is in (display name), "" when unknown.
  std::string target_zone;
  // The target is a zone estimate (search's fallback): the end names the
  // zone, not a shelf position of the product.
  bool zone_estimate = false;
  // The user's heading at the start (the entrance, or the capture's first
  // pose), degrees counter-clockwise from +x. When set and the first segment
  // leaves it by more than the route's turn threshold (30°), the text begins
  // with that turn ("Turn left and walk ..."); unset, the user is assumed to
  // face along the first segment.
  std::optional<double> start_heading_deg;
  double turn_threshold_deg = 30.0;
};

// Writes instructions from a prompt. Implementations must be deterministic
// for equal prompts (an LLM at temperature 0 with a fixed seed).
class LanguageModel {
 public:
  virtual ~LanguageModel() = default;
  virtual std::string name() const = 0;  // "template", "openai:<model>"
  virtual Result<std::string> Write(const RoutePrompt& prompt) const = 0;
};

// The offline default: a template over segments, turns, distances and
// landmarks (the file comment). Error: an empty target or a route that is
// not ok.
class TemplateLanguageModel : public LanguageModel {
 public:
  explicit TemplateLanguageModel(InstructionOptions options)
      : options_(options) {}
  std::string name() const override { return "template"; }
  Result<std::string> Write(const RoutePrompt& prompt) const override;
  const InstructionOptions& options() const { return options_; }

 private:
  InstructionOptions options_;
};

// The Naive baseline's inputs (paper §5.1).
struct NaivePrompt {
  std::string target;
  double total_distance_m = 0.0;
  Eigen::Vector2d store_size_m = Eigen::Vector2d::Zero();  // width, depth
  // Map-frame direction start → target (+y is "north", +x "east", as a map
  // figure is drawn).
  Eigen::Vector2d direction_m = Eigen::Vector2d::UnitY();
};

// "north", "northeast", ... for a map-frame direction (8 sectors of 45°).
std::string_view CardinalName(const Eigen::Vector2d& direction);

// "Head northeast from the entrance for about 9 meters. The store is about
// 20 by 15 meters. You will find the X directly in front of you."
std::string NaiveInstruction(const NaivePrompt& prompt,
                             const InstructionOptions& options);

}  // namespace gist::instructions
