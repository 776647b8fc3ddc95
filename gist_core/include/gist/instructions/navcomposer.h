// The NavComposer-style baseline (paper §5.1; He et al. 2025): it gets only
// first-person frames along the path and a discrete action trace ("Step 1:
// walk forward, Step 2: turn left"), no map, no zones, no distances. As in
// NavComposer's code, runs of identical actions are compressed into one key
// frame per run; a vision model says what each key frame shows (the
// `FrameDescriber`), and the composer turns actions and objects into text. It
// names whatever is visually salient — carts, crates, coloured walls — and
// never a distance.
//
//   std::vector<ActionFrame> frames = ActionFrames(route, {});
//   GIST_ASSIGN_OR_RETURN(auto seen, describer.Describe(frames, target));
//   std::string text = ComposeNavComposer(frames, seen, target, {});
//
// The describer is an interface: on a real scan a VLM over the capture's
// frames; the simulator's (generators/simulated_navcomposer.h) renders the
// store and names the largest instances it sees.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/routing/route.h"

namespace gist::instructions {

enum class NavAction { kForward, kTurnLeft, kTurnRight, kTurnAround, kStop };
std::string_view NavActionName(NavAction a);  // "walk forward", "turn left"

// One key frame: where the camera is and which way it looks (map frame,
// heading counter-clockwise from +x), and the action run it stands for.
struct ActionFrame {
  NavAction action = NavAction::kForward;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
};

struct NavComposerOptions {
  // A forward run longer than this gets a second key frame at its middle
  // (NavComposer samples frames along the path; one per run alone would miss
  // most of a long aisle). Metres, range (0, 100].
  double long_run_m = 6.0;
  // Objects named per key frame, most salient first. Range [1, 5].
  int objects_per_frame = 2;
  // NavComposer relabels "move forward" at random as "enter", "pass" or
  // "leave"; the draws come from this seed.
  uint64_t seed = 1;
  // The rotation from the start heading onto the first segment is an action
  // of the trace when it exceeds this (NavComposer's actions come from
  // odometry or ground-truth action labels, which record every rotation,
  // the first one included; 30° is the route's turn threshold, paper §4.4,
  // so both generators state the same turns). ≥ 150° is "turn around", as
  // in GIST's template. Degrees, range (0, 150).
  double start_turn_threshold_deg = 30.0;

  Status Validate() const;  // names "navcomposer.<field>"
};
nlohmann::json ToJson(const NavComposerOptions& o);
Result<NavComposerOptions> NavComposerOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source);

// The key frames of an ok route: a forward frame at the start of each
// segment (and the middle of long ones), a turn frame at each turn facing
// the new heading, and a stop frame at the end. With the start heading
// (degrees counter-clockwise from +x), a rotation from it onto the first
// segment is a turn frame first.
std::vector<ActionFrame> ActionFrames(
    const routing::RouteResult& route,
    const NavComposerOptions& options,
    std::optional<double> start_heading_deg = std::nullopt);

// What the vision model reports about one object in a key frame.
struct SeenObject {
  std::string phrase;  // "shopping cart", "red crates", "bags of Swad beans"
  // Horizontal image position of its centre, −1 left edge … +1 right edge.
  double image_x = 0.0;
  double salience = 0.0;   // larger = more salient (area-weighted)
  bool is_target = false;  // the target product itself
};

class FrameDescriber {
 public:
  virtual ~FrameDescriber() = default;
  virtual std::string name() const = 0;
  // One list per frame, most salient first. Deterministic.
  virtual Result<std::vector<std::vector<SeenObject>>> Describe(
      const std::vector<ActionFrame>& frames,
      const std::string& target) const = 0;
};

// The instruction text: per key frame its action and the objects it shows,
// ending at the target ("you will find the X on the shelving unit to your
// right"). No distances. Deterministic for equal inputs and seed.
std::string ComposeNavComposer(const std::vector<ActionFrame>& frames,
                               const std::vector<std::vector<SeenObject>>& seen,
                               const std::string& target,
                               const NavComposerOptions& options);

// NavComposer's own last step is an LLM that summarises the per-key-frame
// list of "action. scene. object." into the instruction
// (speaker/navcomposer.py). The list, one line per key frame, the objects
// most salient first with where they are in the image (the same objects
// ComposeNavComposer names: options.objects_per_frame, the target apart):
//
//   Step 1: walk forward. Objects: shopping cart (on your left), shelving
//   unit (ahead).
//   Step 2: turn right. Objects: red crates (ahead).
//   Step 3: stop. Objects: shelving unit (ahead). Target: Swad Blackeye Peas
//   (on your right).
std::string NavComposerTrace(const std::vector<ActionFrame>& frames,
                             const std::vector<std::vector<SeenObject>>& seen,
                             const std::string& target,
                             const NavComposerOptions& options);

// The summariser: a language model that turns the trace into one
// instruction. Optional: without one the composer's text above is the
// baseline's (the offline default); `gist bench --llm` adds an LLM
// summariser's text as the method "navcomposer_llm"
// (models/llm_navcomposer.h).
class NavComposerSummarizer {
 public:
  virtual ~NavComposerSummarizer() = default;
  virtual std::string name() const = 0;  // "llm:<model>/navcomposer_v1"
  // Deterministic for equal inputs. A reply that does not parse is a
  // ParseError (the caller records it; never a stand-in text).
  virtual Result<std::string> Summarize(const std::string& trace,
                                        const std::string& target) const = 0;
};

}  // namespace gist::instructions
