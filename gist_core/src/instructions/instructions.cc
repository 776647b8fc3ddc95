#include "gist/instructions/instructions.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::instructions {
namespace {

Status Range(std::string_view name, double v, double lo, double hi) {
  if (v > lo && v <= hi) return Ok();
  std::ostringstream msg;
  msg << "instructions." << name << " = " << v << ": must be in (" << lo << ", "
      << hi << "]";
  return InvalidArgument(msg.str());
}

std::string SideWord(routing::Side s) {
  return s == routing::Side::kLeft ? "left" : "right";
}

std::string TurnPhrase(routing::Turn t) {
  switch (t) {
    case routing::Turn::kLeft:
      return "turn left";
    case routing::Turn::kRight:
      return "turn right";
    case routing::Turn::kAround:
      return "turn around";
    case routing::Turn::kStart:
      break;
  }
  return "";
}

std::string Capitalised(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = s[0] - 'a' + 'A';
  return s;
}

// The landmarks of one segment to mention: nearest the midpoint first, at
// most `n`, then in walking order.
std::vector<const Landmark*> SegmentLandmarks(const RoutePrompt& p,
                                              int segment,
                                              int n) {
  std::vector<const Landmark*> v;
  for (const Landmark& m : p.landmarks)
    if (m.segment == segment && m.side != routing::Side::kOn) v.push_back(&m);
  std::stable_sort(
      v.begin(), v.end(), [](const Landmark* a, const Landmark* b) {
        return a->distance_m < b->distance_m;
      });
  if (static_cast<int>(v.size()) > n) v.resize(n);
  std::stable_sort(
      v.begin(), v.end(), [](const Landmark* a, const Landmark* b) {
        return a->along_m < b->along_m;
      });
  return v;
}

std::string Passing(const std::vector<const Landmark*>& marks) {
  std::string s;
  for (size_t i = 0; i < marks.size(); ++i) {
    s += i == 0 ? ", passing the " : " and the ";
    s += marks[i]->category + " on your " + SideWord(marks[i]->side);
  }
  return s;
}

std::string Ending(const RoutePrompt& p, const InstructionOptions& o) {
  std::string where;
  switch (p.route.goal_side) {
    case routing::GoalSide::kLeft:
      where = "on your left";
      break;
    case routing::GoalSide::kRight:
      where = "on your right";
      break;
    case routing::GoalSide::kAhead:
      where = "straight ahead of you";
      break;
    case routing::GoalSide::kBehind:
      where = "behind you";
      break;
    case routing::GoalSide::kUndefined:
      where = "where you stand";
      break;
  }
  const bool zone = o.zone && !p.target_zone.empty();
  if (p.zone_estimate) {
    return "Then stop. The " + p.target + " should be in the " +
           (zone ? p.target_zone + " section, " : "") + where + ".";
  }
  return "Then stop. The " + p.target + " is " + where +
         (zone ? ", in the " + p.target_zone + " section" : "") + ".";
}

}  // namespace

Status InstructionOptions::Validate() const {
  if (max_landmarks_per_segment < 1 || max_landmarks_per_segment > 5)
    return InvalidArgument(
        StrFormat("instructions.max_landmarks_per_segment = %d: must be in "
                  "[1, 5]",
                  max_landmarks_per_segment));
  GIST_RETURN_IF_ERROR(Range("coarse_above_m", coarse_above_m, 0.0, 100.0));
  GIST_RETURN_IF_ERROR(Range("fine_round_m", fine_round_m, 0.0, 10.0));
  return Range("coarse_round_m", coarse_round_m, 0.0, 20.0);
}

nlohmann::json ToJson(const InstructionOptions& o) {
  return {{"landmarks", o.landmarks},
          {"max_landmarks_per_segment", o.max_landmarks_per_segment},
          {"distances", o.distances},
          {"chunking", o.chunking},
          {"zone", o.zone},
          {"coarse_above_m", o.coarse_above_m},
          {"fine_round_m", o.fine_round_m},
          {"coarse_round_m", o.coarse_round_m}};
}

Result<InstructionOptions> InstructionOptionsFromJson(const nlohmann::json& j,
                                                      std::string_view source) {
  InstructionOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("landmarks", o.landmarks);
  r.Optional("max_landmarks_per_segment", o.max_landmarks_per_segment);
  r.Optional("distances", o.distances);
  r.Optional("chunking", o.chunking);
  r.Optional("zone", o.zone);
  r.Optional("coarse_above_m", o.coarse_above_m);
  r.Optional("fine_round_m", o.fine_round_m);
  r.Optional("coarse_round_m", o.coarse_round_m);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return o;
}

std::string SpokenDistance(double metres, const InstructionOptions& o) {
  if (!(metres >= 1.0)) return "a few steps";
  const double step =
      metres >= o.coarse_above_m ? o.coarse_round_m : o.fine_round_m;
  double r = std::round(metres / step) * step;
  if (r < step) r = step;
  const bool whole = std::abs(r - std::round(r)) < 1e-9;
  std::string num = whole ? StrFormat("%.0f", r) : StrFormat("%.1f", r);
  return "about " + num + (num == "1" ? " meter" : " meters");
}

Result<std::string> TemplateLanguageModel::Write(const RoutePrompt& p) const {
  GIST_RETURN_IF_ERROR(options_.Validate());
  if (p.target.empty())
    return InvalidArgument("instructions: the target name is empty");
  if (!p.route.ok())
    return InvalidArgument("instructions: the route is not ok (" +
                           p.route.message + ")");
  const InstructionOptions& o = options_;
  const auto& segs = p.route.segments;
  std::vector<std::string> sentences;
  std::string start_turn;  // the turn from the start heading, if any
  if (p.start_heading_deg && !segs.empty()) {
    double a = segs[0].heading_deg - *p.start_heading_deg;
    while (a > 180.0) a -= 360.0;
    while (a <= -180.0) a += 360.0;
    if (std::abs(a) >= 150.0)
      start_turn = "turn around";
    else if (a > p.turn_threshold_deg)
      start_turn = "turn left";
    else if (a < -p.turn_threshold_deg)
      start_turn = "turn right";
  }
  const int per_seg = o.landmarks ? o.max_landmarks_per_segment : 0;
  if (o.chunking) {
    for (size_t k = 0; k < segs.size(); ++k) {
      std::string s = k == 0 ? "Walk straight ahead" : "Walk";
      if (k == 0 && !start_turn.empty())
        s = Capitalised(start_turn) + " and walk";
      if (o.distances) {
        const std::string d = SpokenDistance(segs[k].length_m, o);
        s += d == "a few steps" ? " " + d : " for " + d;
      }
      if (per_seg > 0)
        s += Passing(SegmentLandmarks(p, static_cast<int>(k), per_seg));
      if (k + 1 < segs.size()) s += ", then " + TurnPhrase(segs[k + 1].turn);
      sentences.push_back(s + ".");
    }
  } else {
    for (size_t k = 0; k < segs.size(); ++k) {
      if (k > 0)
        sentences.push_back(Capitalised(TurnPhrase(segs[k].turn)) + ".");
      else if (!start_turn.empty())
        sentences.push_back(Capitalised(start_turn) + ".");
      std::vector<const Landmark*> marks =
          per_seg > 0 ? SegmentLandmarks(p, static_cast<int>(k), per_seg)
                      : std::vector<const Landmark*>{};
      size_t next_mark = 0;
      double along = 0.0;
      for (int i = segs[k].first_point; i < segs[k].last_point; ++i) {
        const double leg = (p.route.path_m[i + 1] - p.route.path_m[i]).norm();
        std::string s =
            k == 0 && i == segs[k].first_point ? "Walk straight ahead" : "Walk";
        if (o.distances) {
          const std::string d = SpokenDistance(leg, o);
          s += " " + d;
        }
        sentences.push_back(s + ".");
        along += leg;
        while (next_mark < marks.size() && marks[next_mark]->along_m <= along) {
          sentences.push_back("You will pass the " +
                              marks[next_mark]->category + " on your " +
                              SideWord(marks[next_mark]->side) + ".");
          ++next_mark;
        }
      }
      for (; next_mark < marks.size(); ++next_mark)
        sentences.push_back("You will pass the " + marks[next_mark]->category +
                            " on your " + SideWord(marks[next_mark]->side) +
                            ".");
    }
  }
  if (segs.empty()) sentences.push_back("You are already at the target.");
  sentences.push_back(Ending(p, o));
  std::string text;
  for (size_t i = 0; i < sentences.size(); ++i) {
    if (i) text += " ";
    text += sentences[i];
  }
  return text;
}

std::string_view CardinalName(const Eigen::Vector2d& d) {
  static constexpr std::string_view kNames[8] = {"east",
                                                 "northeast",
                                                 "north",
                                                 "northwest",
                                                 "west",
                                                 "southwest",
                                                 "south",
                                                 "southeast"};
  if (d.squaredNorm() < 1e-18) return "north";
  double a = std::atan2(d.y(), d.x()) * 180.0 / M_PI;  // (−180, 180]
  if (a < 0) a += 360.0;
  const int sector = static_cast<int>(std::floor((a + 22.5) / 45.0)) % 8;
  return kNames[sector];
}

std::string NaiveInstruction(const NaivePrompt& p,
                             const InstructionOptions& o) {
  return "Head " + std::string(CardinalName(p.direction_m)) +
         " from the entrance for " + SpokenDistance(p.total_distance_m, o) +
         ". The store is about " +
         StrFormat("%.0f by %.0f meters",
                   std::round(p.store_size_m.x()),
                   std::round(p.store_size_m.y())) +
         ". You will find the " + p.target + " directly in front of you.";
}

}  // namespace gist::instructions
