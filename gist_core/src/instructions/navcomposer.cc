#include "gist/instructions/navcomposer.h"

#include <cmath>
#include <set>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"

namespace gist::instructions {

std::string_view NavActionName(NavAction a) {
  switch (a) {
    case NavAction::kForward:
      return "walk forward";
    case NavAction::kTurnLeft:
      return "turn left";
    case NavAction::kTurnRight:
      return "turn right";
    case NavAction::kTurnAround:
      return "turn around";
    case NavAction::kStop:
      return "stop";
  }
  return "stop";
}

Status NavComposerOptions::Validate() const {
  if (!(long_run_m > 0.0 && long_run_m <= 100.0))
    return InvalidArgument(StrFormat(
        "navcomposer.long_run_m = %g: must be in (0, 100]", long_run_m));
  if (objects_per_frame < 1 || objects_per_frame > 5)
    return InvalidArgument(
        StrFormat("navcomposer.objects_per_frame = %d: must be in [1, 5]",
                  objects_per_frame));
  if (!(start_turn_threshold_deg > 0.0 && start_turn_threshold_deg < 150.0))
    return InvalidArgument(
        StrFormat("navcomposer.start_turn_threshold_deg = %g: must be in (0, "
                  "150)",
                  start_turn_threshold_deg));
  return Ok();
}

nlohmann::json ToJson(const NavComposerOptions& o) {
  return {{"long_run_m", o.long_run_m},
          {"objects_per_frame", o.objects_per_frame},
          {"seed", o.seed},
          {"start_turn_threshold_deg", o.start_turn_threshold_deg}};
}

Result<NavComposerOptions> NavComposerOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source) {
  NavComposerOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("long_run_m", o.long_run_m);
  r.Optional("objects_per_frame", o.objects_per_frame);
  r.Optional("seed", o.seed);
  r.Optional("start_turn_threshold_deg", o.start_turn_threshold_deg);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return o;
}

std::vector<ActionFrame> ActionFrames(const routing::RouteResult& route,
                                      const NavComposerOptions& options,
                                      std::optional<double> start_heading_deg) {
  std::vector<ActionFrame> frames;
  if (!route.ok() || route.segments.empty()) return frames;
  constexpr double kDeg = M_PI / 180.0;
  for (size_t k = 0; k < route.segments.size(); ++k) {
    const routing::RouteSegment& s = route.segments[k];
    const double h = s.heading_deg * kDeg;
    if (k > 0) {
      NavAction a = s.turn == routing::Turn::kLeft    ? NavAction::kTurnLeft
                    : s.turn == routing::Turn::kRight ? NavAction::kTurnRight
                                                      : NavAction::kTurnAround;
      frames.push_back({a, s.start_m, h});
    } else if (start_heading_deg) {
      double a = s.heading_deg - *start_heading_deg;
      while (a > 180.0) a -= 360.0;
      while (a <= -180.0) a += 360.0;
      if (std::abs(a) >= 150.0)
        frames.push_back({NavAction::kTurnAround, s.start_m, h});
      else if (a > options.start_turn_threshold_deg)
        frames.push_back({NavAction::kTurnLeft, s.start_m, h});
      else if (a < -options.start_turn_threshold_deg)
        frames.push_back({NavAction::kTurnRight, s.start_m, h});
    }
    frames.push_back({NavAction::kForward, s.start_m, h});
    if (s.length_m > options.long_run_m)
      frames.push_back({NavAction::kForward, 0.5 * (s.start_m + s.end_m), h});
  }
  const routing::RouteSegment& last = route.segments.back();
  frames.push_back({NavAction::kStop, last.end_m, last.heading_deg * kDeg});
  return frames;
}

namespace {

std::string SideOf(double image_x) {
  if (image_x < -0.25) return "on your left";
  if (image_x > 0.25) return "on your right";
  return "ahead";
}

}  // namespace

std::string ComposeNavComposer(const std::vector<ActionFrame>& frames,
                               const std::vector<std::vector<SeenObject>>& seen,
                               const std::string& target,
                               const NavComposerOptions& options) {
  Rng rng(options.seed);
  static constexpr const char* kForwardVerbs[] = {
      "Walk forward past", "Pass", "Continue past", "Enter past"};
  std::vector<std::string> sentences;
  std::string previous;  // last object named, not to repeat it
  std::string ending = "you will find the " + target + " ahead.";
  for (size_t i = 0; i < frames.size(); ++i) {
    std::vector<const SeenObject*> objs;
    const SeenObject* tgt = nullptr;
    if (i < seen.size()) {
      for (const SeenObject& o : seen[i]) {
        if (o.is_target) {
          if (!tgt) tgt = &o;
          continue;
        }
        if (o.phrase == previous) continue;
        if (static_cast<int>(objs.size()) < options.objects_per_frame)
          objs.push_back(&o);
      }
    }
    switch (frames[i].action) {
      case NavAction::kForward: {
        const char* verb = kForwardVerbs[rng.UniformInt(0, 3)];
        if (objs.empty()) {
          sentences.push_back("Walk forward.");
          break;
        }
        std::string s = std::string(verb) + " the " + objs[0]->phrase;
        const std::string side = SideOf(objs[0]->image_x);
        if (side != "ahead") s += " " + side;
        if (objs.size() > 1) s += " until you reach the " + objs[1]->phrase;
        sentences.push_back(s + ".");
        previous = objs.back()->phrase;
        break;
      }
      case NavAction::kTurnLeft:
      case NavAction::kTurnRight:
      case NavAction::kTurnAround: {
        std::string s = std::string(NavActionName(frames[i].action));
        s[0] = static_cast<char>(s[0] - 'a' + 'A');
        if (!objs.empty()) {
          s += " toward the " + objs[0]->phrase;
          previous = objs[0]->phrase;
        }
        sentences.push_back(s + ".");
        break;
      }
      case NavAction::kStop: {
        std::string where = objs.empty() ? "" : " on the " + objs[0]->phrase;
        if (tgt) {
          const std::string side = SideOf(tgt->image_x);
          ending =
              "you will find the " + target + where +
              (side == "ahead" ? " in front of you"
                               : (side == "on your left" ? " to your left"
                                                         : " to your right")) +
              ".";
        } else {
          ending = "you will find the " + target + where + " nearby.";
        }
        break;
      }
    }
  }
  // The ending joins the last sentence, as NavComposer's summaries do.
  if (!sentences.empty()) {
    std::string& last = sentences.back();
    last.pop_back();  // the period
    last += ", and " + ending;
  } else {
    ending[0] = static_cast<char>(ending[0] - 'a' + 'A');
    sentences.push_back(ending);
  }
  std::string text;
  for (size_t i = 0; i < sentences.size(); ++i) {
    if (i) text += " ";
    text += sentences[i];
  }
  return text;
}

std::string NavComposerTrace(const std::vector<ActionFrame>& frames,
                             const std::vector<std::vector<SeenObject>>& seen,
                             const std::string& target,
                             const NavComposerOptions& options) {
  std::string trace;
  for (size_t i = 0; i < frames.size(); ++i) {
    std::vector<std::string> objects;
    std::string target_seen;
    if (i < seen.size()) {
      for (const SeenObject& o : seen[i]) {
        if (o.is_target) {
          if (target_seen.empty())
            target_seen = target + " (" + SideOf(o.image_x) + ")";
          continue;
        }
        if (static_cast<int>(objects.size()) < options.objects_per_frame)
          objects.push_back(o.phrase + " (" + SideOf(o.image_x) + ")");
      }
    }
    trace += StrFormat("Step %zu: %s.",
                       i + 1,
                       std::string(NavActionName(frames[i].action)).c_str());
    for (size_t k = 0; k < objects.size(); ++k)
      trace += (k == 0 ? " Objects: " : ", ") + objects[k];
    if (!objects.empty()) trace += ".";
    if (!target_seen.empty()) trace += " Target: " + target_seen + ".";
    trace += "\n";
  }
  return trace;
}

}  // namespace gist::instructions
