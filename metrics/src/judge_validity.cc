#include "gist/metrics/judge_validity.h"

#include <cmath>
#include <cstdlib>
#include <optional>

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

}  // namespace gist::metrics
