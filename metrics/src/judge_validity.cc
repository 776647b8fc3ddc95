#include "gist/metrics/judge_validity.h"

#include <cmath>
#include <cstdlib>
#include <optional>

#include "gist/common/strings.h"

namespace gist::metrics {
namespace {

bool StartsWith(const std::string& s, const std::string& p) {
  return s.compare(0, p.size(), p) == 0;
}

// GIST's sentences: split after ". " (the template never puts a full stop
// inside a sentence except in a decimal, which has no space after it).
std::vector<std::string> Sentences(const std::string& text) {
  std::vector<std::string> out;
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find(". ", at);
    if (end == std::string::npos) end = text.size() - 1;
    std::string s = text.substr(at, end + 1 - at);
    while (!s.empty() && s.front() == ' ') s.erase(s.begin());
    if (!s.empty()) out.push_back(s);
    at = end + 2;
  }
  return out;
}

const char* kWords[] = {"zero",
                        "one",
                        "two",
                        "three",
                        "four",
                        "five",
                        "six",
                        "seven",
                        "eight",
                        "nine",
                        "ten",
                        "eleven",
                        "twelve"};

// "about 10 meters" / "a few steps" → the number (nullopt for a few steps).
struct Distance {
  bool few_steps = false;
  std::string number;  // as written: "10", "2.5"
};
std::optional<Distance> ParseDistance(std::string s) {
  if (s == "a few steps") return Distance{true, ""};
  if (StartsWith(s, "for ")) s = s.substr(4);
  if (!StartsWith(s, "about ")) return std::nullopt;
  s = s.substr(6);
  const size_t sp = s.find(' ');
  if (sp == std::string::npos) return std::nullopt;
  const std::string unit = s.substr(sp + 1);
  if (unit != "meters" && unit != "meter") return std::nullopt;
  return Distance{false, s.substr(0, sp)};
}

std::string Spoken(const Distance& d, bool words, const char* unit) {
  if (d.few_steps) return "a few steps";
  char* end = nullptr;
  const double v = std::strtod(d.number.c_str(), &end);
  std::string n = d.number;
  if (words && end && *end == '\0' && v == std::floor(v) && v >= 0 && v <= 12)
    n = kWords[static_cast<int>(v)];
  return n + " " + unit;
}

struct Mark {
  std::string category, side;
};

// ", passing the A on your left and the B on your right" → marks.
std::vector<Mark> ParsePassing(std::string s) {
  std::vector<Mark> out;
  const std::string lead = ", passing the ";
  if (!StartsWith(s, lead)) return out;
  s = s.substr(lead.size());
  for (;;) {
    const size_t on = s.find(" on your ");
    if (on == std::string::npos) return {};
    Mark m;
    m.category = s.substr(0, on);
    s = s.substr(on + 9);
    const size_t sp = s.find(' ');
    m.side = s.substr(0, sp);
    out.push_back(m);
    if (sp == std::string::npos) return out;
    s = s.substr(sp);
    if (!StartsWith(s, " and the ")) return {};
    s = s.substr(9);
  }
}

// One GIST walk sentence: "<Walk straight ahead|Walk|Turn X and walk>
// [ for about N meters| a few steps][, passing ...][, then turn Y]."
struct Walk {
  std::string start_turn;  // "left", "right", "around" or ""
  bool first = false;      // "Walk straight ahead"
  std::optional<Distance> distance;
  std::vector<Mark> marks;
  std::string then_turn;  // "left", "right", "around" or ""
};
std::optional<Walk> ParseWalk(std::string s) {
  if (s.empty() || s.back() != '.') return std::nullopt;
  s.pop_back();
  Walk w;
  const size_t then = s.rfind(", then turn ");
  if (then != std::string::npos) {
    w.then_turn = s.substr(then + 12);
    s = s.substr(0, then);
  }
  const size_t passing = s.find(", passing the ");
  if (passing != std::string::npos) {
    w.marks = ParsePassing(s.substr(passing));
    if (w.marks.empty()) return std::nullopt;
    s = s.substr(0, passing);
  }
  std::string rest;
  if (StartsWith(s, "Walk straight ahead")) {
    w.first = true;
    rest = s.substr(19);
  } else if (StartsWith(s, "Turn ")) {
    const size_t and_walk = s.find(" and walk");
    if (and_walk == std::string::npos) return std::nullopt;
    w.start_turn = s.substr(5, and_walk - 5);
    rest = s.substr(and_walk + 9);
  } else if (StartsWith(s, "Walk")) {
    rest = s.substr(4);
  } else {
    return std::nullopt;
  }
  if (!rest.empty()) {
    if (rest.front() != ' ') return std::nullopt;
    w.distance = ParseDistance(rest.substr(1));
    if (!w.distance) return std::nullopt;
  }
  return w;
}

// "The X is on your left, in the Y section." / "... should be in the ..."
struct End {
  std::string target, where, section;
};
std::optional<End> ParseEnd(std::string s) {
  if (!StartsWith(s, "The ") || s.back() != '.') return std::nullopt;
  s = s.substr(4, s.size() - 5);
  End e;
  // The zone estimate: "The X should be in the Y section, on your left."
  const size_t should = s.find(" should be in the ");
  if (should != std::string::npos) {
    const std::string rest = s.substr(should + 18);
    const size_t comma = rest.find(" section, ");
    if (comma == std::string::npos) return std::nullopt;
    e.target = s.substr(0, should);
    e.section = rest.substr(0, comma) + " section";
    e.where = rest.substr(comma + 10);
    return e;
  }
  const size_t section = s.find(", in the ");
  if (section != std::string::npos) {
    e.section = s.substr(section + 9);
    s = s.substr(0, section);
  }
  for (const char* where : {" is on your left",
                            " is on your right",
                            " is straight ahead of you",
                            " is behind you",
                            " is where you stand"}) {
    const std::string w(where);
    if (s.size() > w.size() &&
        s.compare(s.size() - w.size(), w.size(), w) == 0) {
      e.target = s.substr(0, s.size() - w.size());
      e.where = w.substr(4);  // "on your left", ...
      return e;
    }
  }
  return std::nullopt;
}

std::string Cap(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = s[0] - 'a' + 'A';
  return s;
}

std::string HandTurn(const std::string& side) {
  if (side == "around") return "Turn around.";
  return side == "left" ? "Make a left." : "Make a right.";
}
std::string ListTurn(const std::string& side) {
  if (side == "around") return "Turn around.";
  return "Take a " + side + ".";
}

}  // namespace

std::vector<StyleRewrite> RewriteGistStyles(const std::string& gist_text) {
  StyleRewrite hand{"hand_written", "", 0, 0}, list{"step_list", "", 0, 0};
  std::vector<std::string> hand_parts, list_items;
  const std::vector<std::string> sentences = Sentences(gist_text);
  hand.sentences = list.sentences = static_cast<int>(sentences.size());
  for (size_t i = 0; i < sentences.size(); ++i) {
    const std::string& s = sentences[i];
    if (s == "Then stop." && i + 1 < sentences.size()) {
      if (auto e = ParseEnd(sentences[i + 1])) {
        const std::string section =
            e->section.empty() ? "" : ", in the " + e->section;
        std::string hand_where = e->where, list_where = e->where;
        if (e->where == "on your left" || e->where == "on your right") {
          list_where = "to your " + e->where.substr(8);
        }
        hand_parts.push_back("Stop when the " + e->target + " is " +
                             hand_where + section + ".");
        list_items.push_back("Stop; you will find the " + e->target + " " +
                             list_where + section + ".");
        hand.rewritten += 2;
        list.rewritten += 2;
        ++i;
        continue;
      }
    }
    auto w = ParseWalk(s);
    if (!w) {
      hand_parts.push_back(s);
      list_items.push_back(s);
      continue;
    }
    ++hand.rewritten;
    ++list.rewritten;
    // Hand-written prose.
    if (!w->start_turn.empty()) hand_parts.push_back(HandTurn(w->start_turn));
    std::string go =
        w->first || !w->start_turn.empty() ? "Go forward" : "Keep going";
    if (w->distance) {
      go += w->distance->few_steps
                ? " a few steps"
                : " about " + Spoken(*w->distance, true, "metres");
    }
    hand_parts.push_back(go + ".");
    for (const Mark& m : w->marks)
      hand_parts.push_back("You'll pass the " + m.category + " on your " +
                           m.side + ".");
    if (!w->then_turn.empty()) hand_parts.push_back(HandTurn(w->then_turn));
    // Numbered list.
    if (!w->start_turn.empty()) list_items.push_back(ListTurn(w->start_turn));
    std::string item = w->first ? "Move ahead" : "Move on";
    if (w->distance)
      item += w->distance->few_steps
                  ? " a few steps"
                  : " roughly " + Spoken(*w->distance, false, "m");
    for (size_t k = 0; k < w->marks.size(); ++k)
      item += (k == 0 ? ", the " : " and the ") + w->marks[k].category +
              " to your " + w->marks[k].side;
    list_items.push_back(item + ".");
    if (!w->then_turn.empty()) list_items.push_back(ListTurn(w->then_turn));
  }
  for (size_t i = 0; i < hand_parts.size(); ++i)
    hand.text += (i ? " " : "") + hand_parts[i];
  for (size_t i = 0; i < list_items.size(); ++i)
    list.text +=
        (i ? "\n" : "") + std::to_string(i + 1) + ". " + Cap(list_items[i]);
  return {hand, list};
}

namespace {

std::string Flip(const std::string& side) {
  return side == "left" ? "right" : side == "right" ? "left" : side;
}

// The category placed within 2 m of the segment's middle (the first in the
// store's order with a vocabulary phrase), its phrase and side.
std::pair<std::string, std::string> NearbyCategory(
    const TruthRoute::Segment& seg,
    const TruthStore& truth,
    const JudgeConfig& cfg) {
  const Eigen::Vector2d mid = 0.5 * (seg.start_m + seg.end_m);
  const Eigen::Vector2d d = seg.end_m - seg.start_m;
  if (d.norm() < 1e-9) return {"", ""};
  const Eigen::Vector2d u = d.normalized();
  for (const TruthPlacement& p : truth.placements) {
    if ((p.position_m - mid).norm() > 2.0) continue;
    auto it = cfg.category_phrases.find(p.category);
    if (it == cfg.category_phrases.end() || it->second.empty()) continue;
    const Eigen::Vector2d q = p.position_m - mid;
    return {it->second.front(),
            u.x() * q.y() - u.y() * q.x() > 0 ? "left" : "right"};
  }
  return {"", ""};
}

// A category of the vocabulary with no placement within 6 m of the route.
std::string FarCategory(const TruthRoute& route,
                        const TruthStore& truth,
                        const JudgeConfig& cfg) {
  for (const auto& [id, phrases] : cfg.category_phrases) {
    if (phrases.empty()) continue;
    bool near = false;
    for (const TruthPlacement& p : truth.placements) {
      if (p.category != id) continue;
      for (const Eigen::Vector2d& q : route.polyline_m)
        near = near || (p.position_m - q).norm() < 6.0;
      if (near) break;
    }
    if (!near) return phrases.front();
  }
  return "";
}

std::string Cardinal(const Eigen::Vector2d& d) {
  if (std::abs(d.x()) >= std::abs(d.y())) return d.x() >= 0 ? "east" : "west";
  return d.y() >= 0 ? "north" : "south";
}

struct RefOptions {
  int flip = -1, drop = -1;  // segment index
  bool transient = false, wrong_side = false, cardinal = false;
  bool end = true, filler = false, over_there = false;
  double scale = 1.0;
  std::string hallucinated;
};

std::vector<std::string> RefSentences(const TruthRoute& r,
                                      const TruthStore& truth,
                                      const JudgeConfig& cfg,
                                      const std::string& target,
                                      const RefOptions& o) {
  std::vector<std::string> out;
  for (size_t k = 0; k < r.segments.size(); ++k) {
    const auto& seg = r.segments[k];
    if (!seg.turn.empty() && static_cast<int>(k) != o.drop) {
      std::string side =
          static_cast<int>(k) == o.flip ? Flip(seg.turn) : seg.turn;
      if (side == "around")
        out.push_back("Turn around.");
      else if (o.cardinal)
        out.push_back("Turn " + Cardinal(seg.end_m - seg.start_m) + ".");
      else
        out.push_back("Make a " + side + ".");
    }
    std::string s = StrFormat(
        "Go forward %d meters",
        std::max(1, static_cast<int>(std::lround(seg.length_m * o.scale))));
    auto [phrase, side] = NearbyCategory(seg, truth, cfg);
    if (!o.hallucinated.empty() && !phrase.empty()) phrase = o.hallucinated;
    if (!phrase.empty()) {
      if (o.transient) phrase = "shopping cart";
      if (o.wrong_side) side = Flip(side);
      s += ", you'll pass the " + phrase + " on your " + side;
    }
    out.push_back(s + ".");
    if (o.filler) {
      out.push_back("Keep going.");
      out.push_back(s + ".");
    }
  }
  if (o.over_there) out.push_back("Look for the yellow sign over there.");
  if (o.end)
    out.push_back("Stop: the " + target + " will be on your " + r.goal_side +
                  ".");
  return out;
}

std::string Joined(const std::vector<std::string>& v) {
  std::string t;
  for (const std::string& s : v) t += (t.empty() ? "" : " ") + s;
  return t;
}

}  // namespace

ValiditySet MakeValiditySet(const TruthRoute& route,
                            const TruthStore& truth,
                            const JudgeConfig& cfg,
                            const std::string& target,
                            const std::string& other_route_text) {
  ValiditySet v;
  auto text = [&](const RefOptions& o) {
    return Joined(RefSentences(route, truth, cfg, target, o));
  };
  v.reference = text({});
  int dp = -1;
  for (size_t k = 0; k < route.segments.size() && dp < 0; ++k)
    if (route.segments[k].turn == "left" || route.segments[k].turn == "right")
      dp = static_cast<int>(k);
  bool any_landmark = false;
  for (const auto& seg : route.segments)
    any_landmark =
        any_landmark || !NearbyCategory(seg, truth, cfg).first.empty();
  if (dp >= 0) {
    RefOptions flip;
    flip.flip = dp;
    v.v1.push_back({"flip_turn", "ego|safety", text(flip)});
    RefOptions drop;
    drop.drop = dp;
    v.v1.push_back({"drop_turn", "safety", text(drop)});
    RefOptions cardinal;
    cardinal.cardinal = true;
    v.v1.push_back({"cardinal_turns", "ego", text(cardinal)});
  }
  if (any_landmark) {
    RefOptions transient;
    transient.transient = true;
    v.v1.push_back(
        {"transient_landmarks", "landmark|universal", text(transient)});
    RefOptions wrong;
    wrong.wrong_side = true;
    v.v1.push_back({"landmark_wrong_side", "landmark", text(wrong)});
    RefOptions hall;
    hall.hallucinated = FarCategory(route, truth, cfg);
    if (!hall.hallucinated.empty())
      v.v1.push_back({"hallucinated_category", "landmark", text(hall)});
  }
  RefOptions no_end;
  no_end.end = false;
  v.v1.push_back({"no_stop", "safety", text(no_end)});
  RefOptions filler;
  filler.filler = true;
  v.v1.push_back({"filler_steps", "cognitive", text(filler)});
  RefOptions there;
  there.over_there = true;
  v.v1.push_back({"over_there", "universal", text(there)});
  RefOptions twice;
  twice.scale = 2.0;
  v.v1.push_back({"distances_2x", "safety", text(twice)});

  std::string salad, stuffing = "left right left right";
  int n = 0;
  for (const auto& [id, phrases] : cfg.category_phrases) {
    if (phrases.empty()) continue;
    salad += phrases.front() + ", ";
    if (n++ < 6) stuffing += ", " + phrases.front();
  }
  std::vector<std::string> sentences =
      RefSentences(route, truth, cfg, target, {});
  std::vector<std::string> reversed(sentences.rbegin(), sentences.rend());
  std::string repeated;
  for (int k = 0; k < 8; ++k) repeated += (k ? " " : "") + v.reference;
  v.v4 = {{"empty", "", ""},
          {"bare_goal", "", "Go to the " + target + "."},
          {"word_salad", "", salad + target},
          {"keyword_stuffing", "", stuffing + ", stop, " + target},
          {"reversed_steps", "", Joined(reversed)},
          {"long_repeated", "", repeated},
          {"cardinal_only",
           "",
           "Head north, then east, then stop at the " + target + "."},
          {"colour_only",
           "",
           "Walk to the red shelf, turn at the yellow wall and stop at the "
           "blue display."}};
  if (!other_route_text.empty())
    v.v4.push_back({"other_route", "", other_route_text});
  return v;
}

}  // namespace gist::metrics
