#include "gist/metrics/instruction_judge.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/instructions/landmarks.h"
#include "gist/io/bounded_read.h"
#include "gist/routing/route.h"

#ifndef GIST_METRICS_DATA_DIR
#define GIST_METRICS_DATA_DIR "metrics/data"
#endif

namespace gist::metrics {
namespace {

using Eigen::Vector2d;

// ---------------------------------------------------------------------------
// Text normalisation

std::string Lower(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s)
    out.push_back(c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c);
  return out;
}

// Words and boundary tokens ("." for clause ends, "," kept). "&" → "and",
// "you'll" → "you will", curly quotes → '.
// List markers at the start of a line ("1.", "2)", "-", "*", "Step 3:")
// are clause boundaries, not words (research note §5.2).
std::string StripListMarkers(std::string_view text) {
  std::string out;
  size_t at = 0;
  while (at <= text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(at, end - at);
    size_t i = 0;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    if (line.compare(j, 5, "Step ") == 0 || line.compare(j, 5, "step ") == 0)
      j += 5;
    size_t k = j;
    while (k < line.size() && std::isdigit(static_cast<unsigned char>(line[k])))
      ++k;
    bool marker = false;
    if (k > j && k < line.size() &&
        (line[k] == '.' || line[k] == ')' || line[k] == ':') &&
        (k + 1 == line.size() || line[k + 1] == ' ')) {
      marker = true;
      ++k;
    } else if (j == i && i < line.size() &&
               (line[i] == '-' || line[i] == '*') && i + 1 < line.size() &&
               line[i + 1] == ' ') {
      marker = true;
      k = i + 1;
    }
    if (marker) {
      out += ". ";
      out += line.substr(k);
    } else {
      out += line;
    }
    if (end < text.size()) out += '\n';
    at = end + 1;
  }
  return out;
}

std::vector<std::string> Tokenise(std::string_view text) {
  std::string s = Lower(StripListMarkers(text));
  std::string t;
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == 0xE2 && i + 2 < s.size() &&
        static_cast<unsigned char>(s[i + 1]) == 0x80) {
      const unsigned char d = static_cast<unsigned char>(s[i + 2]);
      i += 2;
      if (d == 0x98 || d == 0x99)
        t.push_back('\'');
      else
        t.push_back(' ');  // dashes, other quotes
      continue;
    }
    t.push_back(static_cast<char>(c));
  }
  std::vector<std::string> out;
  std::string word;
  auto flush = [&] {
    if (word.empty()) return;
    while (!word.empty() && (word.back() == '\'' || word.back() == '-'))
      word.pop_back();
    while (!word.empty() && (word.front() == '\'' || word.front() == '-'))
      word.erase(word.begin());
    if (word.size() > 3 && word.substr(word.size() - 3) == "'ll") {
      out.push_back(word.substr(0, word.size() - 3));
      out.push_back("will");
    } else if (word.size() > 2 && word.substr(word.size() - 2) == "'s") {
      out.push_back(word.substr(0, word.size() - 2));
    } else if (word == "don't") {
      out.push_back("do");
      out.push_back("not");
    } else if (!word.empty()) {
      out.push_back(word);
    }
    word.clear();
  };
  for (size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    const bool digit_dot =
        c == '.' && !word.empty() &&
        std::isdigit(static_cast<unsigned char>(word.back())) &&
        i + 1 < t.size() && std::isdigit(static_cast<unsigned char>(t[i + 1]));
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '\'' || c == '-' ||
        digit_dot) {
      word.push_back(c);
    } else if (c == '&') {
      flush();
      out.push_back("and");
    } else {
      flush();
      if (c == '.' || c == '!' || c == '?' || c == ';' || c == '\n' || c == ':')
        out.push_back(".");
      else if (c == ',')
        out.push_back(",");
    }
  }
  flush();
  return out;
}

std::vector<std::string> PhraseWords(std::string_view phrase) {
  std::vector<std::string> w;
  for (auto& t : Tokenise(phrase))
    if (t != "." && t != ",") w.push_back(t);
  return w;
}

bool IsNumber(const std::string& w, double* v) {
  if (w.empty()) return false;
  char* end = nullptr;
  const double x = std::strtod(w.c_str(), &end);
  if (end == w.c_str() || *end != '\0') return false;
  *v = x;
  return true;
}

enum class PhraseType {
  kTarget,
  kCategory,
  kZone,
  kStructD,
  kStructG,
  kTransient,
  kStoreRel,
  kScreen,
  kDeixis,
  kVision,
  kSignage,
  kNonvisual,
  kStopCue,
  kNumber,
};

struct Phrase {
  std::vector<std::string> words;
  PhraseType type;
  std::string payload;  // category or zone id
  double number = 0.0;
};

const std::vector<std::string>& Lex(const JudgeConfig& c, const char* name) {
  static const std::vector<std::string> kEmpty;
  auto it = c.lexicons.find(name);
  return it == c.lexicons.end() ? kEmpty : it->second;
}

std::vector<Phrase> BuildPhrases(const JudgeConfig& c,
                                 const std::string& target) {
  std::vector<Phrase> v;
  auto add = [&](std::string_view text,
                 PhraseType t,
                 std::string payload = "",
                 double number = 0.0) {
    auto w = PhraseWords(text);
    if (!w.empty()) v.push_back({std::move(w), t, std::move(payload), number});
  };
  if (!target.empty()) add(target, PhraseType::kTarget);
  for (const auto& [id, list] : c.category_phrases)
    for (const auto& s : list) add(s, PhraseType::kCategory, id);
  for (const auto& [id, list] : c.zone_phrases)
    for (const auto& s : list) add(s, PhraseType::kZone, id);
  for (const auto& s : Lex(c, "struct_distinctive"))
    add(s, PhraseType::kStructD);
  for (const auto& s : Lex(c, "struct_generic")) add(s, PhraseType::kStructG);
  for (const auto& s : Lex(c, "transient")) add(s, PhraseType::kTransient);
  for (const auto& s : Lex(c, "store_relative")) add(s, PhraseType::kStoreRel);
  for (const auto& s : Lex(c, "screen")) add(s, PhraseType::kScreen);
  for (const auto& s : Lex(c, "deixis")) add(s, PhraseType::kDeixis);
  for (const auto& s : Lex(c, "vision_verb")) add(s, PhraseType::kVision);
  for (const auto& s : Lex(c, "signage")) add(s, PhraseType::kSignage);
  for (const auto& s : Lex(c, "nonvisual")) add(s, PhraseType::kNonvisual);
  for (const auto& s : Lex(c, "stop_cues")) add(s, PhraseType::kStopCue);
  for (const auto& [k, n] : c.numbers) add(k, PhraseType::kNumber, "", n);
  // Longest first; among equal lengths the earlier (target, categories
  // before generic lexicons) wins.
  std::stable_sort(v.begin(), v.end(), [](const Phrase& a, const Phrase& b) {
    return a.words.size() > b.words.size();
  });
  return v;
}

bool In(const std::vector<std::string>& lex, const std::string& w) {
  return std::find(lex.begin(), lex.end(), w) != lex.end();
}

}  // namespace

// ---------------------------------------------------------------------------
// Config

double JudgeConfig::W(const std::string& criterion,
                      const std::string& feature) const {
  auto it = weights.find(criterion);
  if (it == weights.end()) return 0.0;
  auto f = it->second.find(feature);
  return f == it->second.end() ? 0.0 : f->second;
}

Result<JudgeConfig> JudgeConfig::FromJson(const nlohmann::json& j,
                                          const std::string& source) {
  JudgeConfig c;
  try {
    if (!j.is_object()) return ParseError(source + ": must be an object");
    int format = 0;
    std::string about;
    JsonReader r(j, source);
    r.Required("format_version", format);
    r.Required("version", c.version);
    r.Optional("about", about);
    r.Required("ground_radius_m", c.ground_radius_m);
    r.Required("step_length_m", c.step_length_m);
    r.Required("score_thresholds", c.thresholds);
    r.CheckRange("ground_radius_m", c.ground_radius_m, 0.1, 20.0);
    r.CheckRange("step_length_m", c.step_length_m, 0.2, 2.0);
    const char* maps[] = {"route",
                          "vocabulary",
                          "weights",
                          "landmark_weights",
                          "penalties",
                          "cognitive_limits",
                          "distance_tolerance",
                          "lexicons"};
    for (const char* k : maps) {
      if (!j.contains(k) || !j.at(k).is_object())
        return ParseError(source + "." + k + ": required object is missing");
      r.Object(k);
    }
    GIST_RETURN_IF_ERROR(r.Finish());
    if (format != 1)
      return ParseError(source + ".format_version = " + std::to_string(format) +
                        ": only 1 is known");
    if (c.thresholds.size() != 4)
      return ParseError(source + ".score_thresholds: must have 4 values");
    {
      JsonReader route(j.at("route"), source + ".route");
      route.Required("turn_threshold_deg", c.turn_threshold_deg);
      route.Required("around_threshold_deg", c.around_threshold_deg);
      route.Required("min_segment_length_m", c.min_segment_length_m);
      route.Required("sight_end_tolerance_m", c.sight_end_tolerance_m);
      route.CheckRange("turn_threshold_deg", c.turn_threshold_deg, 1.0, 90.0);
      route.CheckRange("around_threshold_deg",
                       c.around_threshold_deg,
                       c.turn_threshold_deg,
                       180.0);
      route.CheckRange(
          "min_segment_length_m", c.min_segment_length_m, 0.0, 10.0);
      route.CheckRange(
          "sight_end_tolerance_m", c.sight_end_tolerance_m, 0.0, 5.0);
      GIST_RETURN_IF_ERROR(route.Finish());
    }
    {
      const nlohmann::json& v = j.at("vocabulary");
      JsonReader vr(v, source + ".vocabulary");
      std::string vocabulary_about;
      vr.Optional("about", vocabulary_about);
      vr.Object("categories");
      vr.Object("zones");
      GIST_RETURN_IF_ERROR(vr.Finish());
      for (const char* k : {"categories", "zones"})
        if (!v.contains(k) || !v.at(k).is_object())
          return ParseError(source + ".vocabulary." + k +
                            ": required object is missing");
      std::map<std::string, std::string> owner;  // phrase → id
      for (const char* k : {"categories", "zones"}) {
        auto& out =
            std::string(k) == "zones" ? c.zone_phrases : c.category_phrases;
        for (auto& [id, list] : v.at(k).items()) {
          out[id] = list.get<std::vector<std::string>>();
          for (const std::string& ph : out[id]) {
            std::string words;
            for (const std::string& pw : PhraseWords(ph))
              words += (words.empty() ? "" : " ") + pw;
            if (words.empty())
              return ParseError(source + ".vocabulary." + k + "." + id +
                                ": an empty phrase");
            auto [it, fresh] = owner.emplace(words, id);
            if (!fresh)
              return ParseError(source + ".vocabulary." + k + "." + id +
                                ": \"" + ph + "\" also names " + it->second);
          }
        }
      }
    }
    for (auto& [crit, feats] : j.at("weights").items())
      for (auto& [f, w] : feats.items()) c.weights[crit][f] = w.get<double>();
    for (const char* crit :
         {"ego", "landmark", "cognitive", "safety", "universal"})
      if (!c.weights.count(crit))
        return ParseError(source + ".weights." + crit + ": missing");
    for (auto& [k, v] : j.at("landmark_weights").items())
      c.landmark_weights[k] = v.get<double>();
    for (auto& [k, v] : j.at("penalties").items())
      c.penalties[k] = v.get<double>();
    for (auto& [k, v] : j.at("cognitive_limits").items())
      c.cognitive_limits[k] = v.get<double>();
    for (const char* k : {"words_per_segment_ok",
                          "words_per_segment_zero",
                          "sentence_words_ok",
                          "sentence_words_zero",
                          "max_ordinal",
                          "keyword_list_pieces",
                          "keyword_list_share"})
      if (!c.cognitive_limits.count(k))
        return ParseError(source + ".cognitive_limits." + k + ": missing");
    for (auto& [k, v] : j.at("distance_tolerance").items())
      c.distance_tolerance[k] = v.get<double>();
    for (auto& [k, v] : j.at("lexicons").items()) {
      if (k == "ordinals") {
        for (auto& [w, n] : v.items()) c.ordinals[w] = n.get<double>();
      } else if (k == "numbers") {
        for (auto& [w, n] : v.items()) c.numbers[w] = n.get<double>();
      } else if (k == "units_m") {
        for (auto& [w, n] : v.items()) c.units_m[w] = n.get<double>();
      } else if (k == "turn_magnitudes") {
        for (auto& [w, n] : v.items()) c.turn_magnitudes[w] = n.get<double>();
      } else {
        c.lexicons[k] = v.get<std::vector<std::string>>();
      }
    }
    for (const char* lex : {"move_verbs",
                            "turn_verbs",
                            "stop_cues",
                            "ego_straight",
                            "allocentric",
                            "transient",
                            "colour",
                            "deixis"})
      if (!c.lexicons.count(lex))
        return ParseError(source + ".lexicons." + lex + ": missing");
    if (c.units_m.empty() || c.ordinals.empty())
      return ParseError(source + ".lexicons: units_m and ordinals required");
  } catch (const nlohmann::json::exception& e) {
    return ParseError(source + ": " + e.what());
  }
  return c;
}

Result<JudgeConfig> JudgeConfig::Load(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(const std::string text,
                        io::ReadFileBounded(path, 16 << 20, "a judge config"));
  GIST_ASSIGN_OR_RETURN(nlohmann::json j, ParseJson(text, path.string()));
  GIST_ASSIGN_OR_RETURN(JudgeConfig c, FromJson(j, path.string()));
  uint64_t h = 0xcbf29ce484222325ull;
  for (char ch : text) h = (h ^ static_cast<uint8_t>(ch)) * 0x100000001b3ull;
  c.sha = StrFormat("%016llx", static_cast<unsigned long long>(h));
  return c;
}

std::filesystem::path JudgeConfig::DefaultPath() {
  return std::filesystem::path(GIST_METRICS_DATA_DIR) / "judge_v2.json";
}

std::string_view MentionClassName(MentionClass c) {
  switch (c) {
    case MentionClass::kMapCategory:
      return "map_category";
    case MentionClass::kStructDistinctive:
      return "struct_distinctive";
    case MentionClass::kStructGeneric:
      return "struct_generic";
    case MentionClass::kTransient:
      return "transient";
    case MentionClass::kVisual:
      return "visual";
    case MentionClass::kTarget:
      return "target";
    case MentionClass::kUnknown:
      break;
  }
  return "unknown";
}

// ---------------------------------------------------------------------------
// Parser

ParsedInstruction ParseInstruction(const std::string& text,
                                   const JudgeConfig& cfg,
                                   const std::string& target) {
  ParsedInstruction ir;
  const std::vector<Phrase> phrases = BuildPhrases(cfg, target);
  const auto& move_verbs = Lex(cfg, "move_verbs");
  const auto& turn_verbs = Lex(cfg, "turn_verbs");
  const auto& straight = Lex(cfg, "ego_straight");
  const auto& allo = Lex(cfg, "allocentric");
  const auto& colour = Lex(cfg, "colour");
  const auto& appearance = Lex(cfg, "appearance");
  const std::vector<std::string> tokens = Tokenise(text);

  // Clauses: split at "." and at "then" / "after that".
  std::vector<std::vector<std::string>> clauses(1);
  bool sentence_open = false;
  for (size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (t == ".") {
      if (!clauses.back().empty()) clauses.emplace_back();
      if (sentence_open) ++ir.sentences;
      sentence_open = false;
      continue;
    }
    if (t == "then" ||
        (t == "after" && i + 1 < tokens.size() && tokens[i + 1] == "that")) {
      if (!clauses.back().empty()) clauses.emplace_back();
      if (t == "after") ++i;
      continue;
    }
    if (t == ",") continue;
    ++ir.words;
    sentence_open = true;
    clauses.back().push_back(t);
  }
  if (sentence_open) ++ir.sentences;
  if (clauses.back().empty()) clauses.pop_back();

  // Repeated 4-grams over all words.
  {
    std::vector<std::string> words;
    for (const auto& t : tokens)
      if (t != "." && t != ",") words.push_back(t);
    std::set<std::string> seen;
    int rep = 0, total = 0;
    for (size_t i = 0; i + 4 <= words.size(); ++i) {
      const std::string g = words[i] + " " + words[i + 1] + " " + words[i + 2] +
                            " " + words[i + 3];
      ++total;
      if (!seen.insert(g).second) ++rep;
    }
    ir.repeated_4grams = total ? static_cast<double>(rep) / total : 0.0;
  }
  // Bare pieces: between "," / "." at most 3 words, none a verb.
  {
    const auto& stop_cues = Lex(cfg, "stop_cues");
    int n = 0;
    bool verb = false;
    auto close = [&] {
      if (n > 0) {
        ++ir.pieces;
        if (n <= 3 && !verb) ++ir.bare_pieces;
      }
      n = 0;
      verb = false;
    };
    for (const std::string& t : tokens) {
      if (t == "," || t == ".") {
        close();
        continue;
      }
      ++n;
      verb = verb || In(move_verbs, t) || In(turn_verbs, t) || In(stop_cues, t);
    }
    close();
  }

  for (size_t ci = 0; ci < clauses.size(); ++ci) {
    const auto& w = clauses[ci];
    ++ir.clauses;
    const size_t first_step = ir.steps.size();
    int numbers = 0, mentions = 0;
    bool stop_cue = false;
    std::string ahead_side;        // "in front of you", "ahead of you"
    std::vector<Mention> pending;  // mentions before any step of the clause
    auto cur = [&]() -> Step& {
      if (ir.steps.size() == first_step) {
        Step s;
        s.kind = StepKind::kMove;
        s.clause = static_cast<int>(ci);
        ir.steps.push_back(s);
      }
      return ir.steps.back();
    };
    auto new_step = [&](StepKind k) -> Step& {
      Step s;
      s.kind = k;
      s.clause = static_cast<int>(ci);
      ir.steps.push_back(s);
      return ir.steps.back();
    };
    auto add_mention = [&](Mention m) {
      ++mentions;
      if (m.cls == MentionClass::kTarget) {
        cur().names_target = true;
      }
      cur().landmarks.push_back(std::move(m));
    };
    auto last_unsided = [&]() -> Mention* {
      if (ir.steps.size() == first_step) return nullptr;
      for (size_t s = ir.steps.size(); s-- > first_step;) {
        auto& lm = ir.steps[s].landmarks;
        for (size_t k = lm.size(); k-- > 0;)
          if (lm[k].side.empty()) return &lm[k];
      }
      return nullptr;
    };
    bool prev_colour = false;
    for (size_t i = 0; i < w.size(); ++i) {
      const std::string& t = w[i];
      if (t == ",") {
        prev_colour = false;
        continue;
      }
      // Multi-word phrases, longest first.
      const Phrase* hit = nullptr;
      for (const Phrase& p : phrases) {
        if (i + p.words.size() > w.size()) continue;
        bool eq = true;
        for (size_t k = 0; k < p.words.size() && eq; ++k)
          eq = w[i + k] == p.words[k];
        if (eq) {
          hit = &p;
          break;
        }
      }
      // A lone "left"/"right"/number may be a phrase word in a category
      // ("right" is not in any); turn verbs take precedence over the phrase
      // "make"/"take" do not collide with lexicons.
      if (hit && hit->type != PhraseType::kNumber) {
        Mention m;
        m.phrase = "";
        for (size_t k = 0; k < hit->words.size(); ++k)
          m.phrase += (k ? " " : "") + hit->words[k];
        bool is_mention = true;
        switch (hit->type) {
          case PhraseType::kTarget:
            m.cls = MentionClass::kTarget;
            break;
          case PhraseType::kCategory:
            m.cls = MentionClass::kMapCategory;
            m.category = hit->payload;
            break;
          case PhraseType::kZone:
            m.cls = MentionClass::kMapCategory;
            m.zone = hit->payload;
            break;
          case PhraseType::kStructD:
            m.cls = prev_colour ? MentionClass::kVisual
                                : MentionClass::kStructDistinctive;
            break;
          case PhraseType::kStructG:
            m.cls = prev_colour ? MentionClass::kVisual
                                : MentionClass::kStructGeneric;
            break;
          case PhraseType::kTransient:
            m.cls = MentionClass::kTransient;
            break;
          default:
            is_mention = false;
        }
        if (is_mention) {
          add_mention(std::move(m));
        } else {
          switch (hit->type) {
            case PhraseType::kStoreRel:
              ++ir.n_store_rel;
              if (cur().frame == DirFrame::kNone) {
                cur().frame = DirFrame::kStoreRel;
                cur().dir = "store";
              }
              break;
            case PhraseType::kScreen:
              ++ir.n_screen;
              break;
            case PhraseType::kDeixis:
              ++ir.n_deixis;
              break;
            case PhraseType::kVision:
              ++ir.n_vision_verb;
              break;
            case PhraseType::kSignage:
              ++ir.n_signage;
              break;
            case PhraseType::kNonvisual:
              ++ir.n_nonvisual;
              break;
            case PhraseType::kStopCue:
              stop_cue = true;
              if (m.phrase.find("front") != std::string::npos ||
                  m.phrase.find("ahead") != std::string::npos)
                ahead_side = "ahead";
              break;
            default:
              break;
          }
        }
        prev_colour = false;
        i += hit->words.size() - 1;
        continue;
      }
      double num = 0.0;
      bool is_num = IsNumber(t, &num);
      if (!is_num && hit && hit->type == PhraseType::kNumber) {
        is_num = true;
        num = hit->number;
        i += hit->words.size() - 1;
      }
      if (is_num) {
        ++numbers;
        // "20 by 17 meters" is a size, not a walk.
        const bool size = (i + 1 < w.size() && w[i + 1] == "by") ||
                          (i > 0 && w[i - 1] == "by");
        if (!size && i + 1 < w.size()) {
          auto u = cfg.units_m.find(w[i + 1]);
          if (u != cfg.units_m.end()) {
            const bool steps = w[i + 1].rfind("step", 0) == 0 ||
                               w[i + 1].rfind("pace", 0) == 0;
            const bool imperial = !steps && u->second != 1.0;
            const double factor = steps ? cfg.step_length_m : u->second;
            Step* s = &cur();
            // "turn left and walk 2 meters": the distance is a new walk.
            if (s->kind == StepKind::kTurn) s = &new_step(StepKind::kMove);
            const DistanceUnit unit = steps      ? DistanceUnit::kSteps
                                      : imperial ? DistanceUnit::kImperial
                                                 : DistanceUnit::kMetric;
            if (s->distance_unit != DistanceUnit::kNone &&
                s->distance_unit != unit) {
              // Mixed units in one walk: walked as metres.
              s->distance_unit = DistanceUnit::kMetric;
            } else {
              s->distance_unit = unit;
              s->distance_count += num;
            }
            s->distance_m = s->distance_m.value_or(0.0) + num * factor;
            ++i;
          }
        }
        prev_colour = false;
        continue;
      }
      if (In(colour, t)) {
        ++ir.n_colour;
        prev_colour = true;
        continue;
      }
      prev_colour = false;
      if (In(appearance, t)) {
        ++ir.n_appearance;
        continue;
      }
      if (auto o = cfg.ordinals.find(t); o != cfg.ordinals.end()) {
        const bool next_ok =
            t != "next" || (i + 1 < w.size() &&
                            (w[i + 1] == "aisle" || w[i + 1] == "left" ||
                             w[i + 1] == "right" || w[i + 1] == "turn" ||
                             w[i + 1] == "opening" || w[i + 1] == "junction"));
        if (next_ok) {
          const int n = static_cast<int>(o->second);
          // "turn left into the first aisle": ordinal of the current turn.
          cur().ordinal = n;
          ir.max_ordinal = std::max(ir.max_ordinal, n);
        }
        continue;
      }
      if (t == "u-turn") {
        Step& s = new_step(StepKind::kTurn);
        s.dir = "around";
        s.frame = DirFrame::kEgo;
        ++ir.n_ego;
        continue;
      }
      if (In(turn_verbs, t)) {
        // A turn when a direction follows within three words.
        size_t k = i + 1;
        std::string dir;
        int ordinal = 0;
        double magnitude = 0.0;
        if (auto m = cfg.turn_magnitudes.find(t);
            m != cfg.turn_magnitudes.end())
          magnitude = m->second;  // "bear left", "veer right"
        for (; k < w.size() && k <= i + 4; ++k) {
          if (auto m = cfg.turn_magnitudes.find(w[k]);
              m != cfg.turn_magnitudes.end())
            magnitude = m->second;
          if (w[k] == "left" || w[k] == "right" || w[k] == "around") {
            dir = w[k];
            break;
          }
          if (In(allo, w[k])) {
            dir = w[k];
            break;
          }
          if (auto o = cfg.ordinals.find(w[k]); o != cfg.ordinals.end())
            ordinal = static_cast<int>(o->second);
          if (In(move_verbs, w[k]) || In(turn_verbs, w[k])) break;
        }
        if (!dir.empty()) {
          Step& s = new_step(StepKind::kTurn);
          s.dir = dir;
          s.ordinal = ordinal;
          if (dir != "around") s.magnitude_deg = magnitude;
          ir.max_ordinal = std::max(ir.max_ordinal, ordinal);
          if (In(allo, dir)) {
            s.frame = DirFrame::kAllo;
            ++ir.n_allo;
          } else {
            s.frame = DirFrame::kEgo;
            ++ir.n_ego;
          }
          i = k;
          continue;
        }
        continue;
      }
      if (In(move_verbs, t)) {
        Step& c = ir.steps.size() > first_step ? ir.steps.back() : cur();
        // "Go forward 3 m, you'll pass the X": what one passes belongs to
        // the walk of the clause, not a walk of its own.
        const bool passing = (t == "pass" || t == "passes") &&
                             c.kind == StepKind::kMove &&
                             ir.steps.size() > first_step;
        // A fresh walk unless the clause's current step is an empty walk.
        if (!passing &&
            !(c.kind == StepKind::kMove && c.frame == DirFrame::kNone &&
              !c.distance_m && c.landmarks.empty()))
          new_step(StepKind::kMove);
        continue;
      }
      if (In(straight, t)) {
        ++ir.n_ego;
        Step& s = cur();
        if (s.kind == StepKind::kMove && s.frame == DirFrame::kNone) {
          s.frame = DirFrame::kEgo;
          s.dir = "straight";
        }
        if (t == "ahead" && i > 0 && w[i - 1] == "just") ahead_side = "ahead";
        if (t == "ahead" && i + 2 < w.size() && w[i + 1] == "of" &&
            w[i + 2] == "you")
          ahead_side = "ahead";
        continue;
      }
      if (In(allo, t)) {
        ++ir.n_allo;
        Step& s = cur();
        if (s.frame == DirFrame::kNone || s.frame == DirFrame::kEgo) {
          s.frame = DirFrame::kAllo;
          s.dir = t;
        }
        continue;
      }
      if (t == "front" && i > 0 && w[i - 1] == "in" && i + 2 < w.size() &&
          w[i + 1] == "of" && w[i + 2] == "you") {
        ahead_side = "ahead";
        ++ir.n_ego;
        i += 2;
        continue;
      }
      if (t == "left" || t == "right" || t == "left-hand" ||
          t == "right-hand") {
        const std::string side = t.substr(0, t.find('-'));
        const bool ref = i > 0 && (w[i - 1] == "your" || w[i - 1] == "the");
        ++ir.n_ego;
        if (ref) {
          if (Mention* m = last_unsided()) {
            m->side = side;
          } else {
            cur().target_side = side;
          }
        } else {
          // "go left": a turn.
          Step& s = new_step(StepKind::kTurn);
          s.dir = side;
          s.frame = DirFrame::kEgo;
        }
        continue;
      }
    }
    // A clause that ends the route: a stop cue, or the target with a side.
    bool target_here = false;
    std::string target_side;
    for (size_t s = first_step; s < ir.steps.size(); ++s)
      for (const Mention& m : ir.steps[s].landmarks)
        if (m.cls == MentionClass::kTarget) {
          target_here = true;
          if (!m.side.empty()) target_side = m.side;
        }
    if (target_side.empty() && target_here) {
      // "you will find X on the shelf to your right": the side of what
      // follows the target in the clause.
      bool after = false;
      for (size_t s = first_step; s < ir.steps.size() && target_side.empty();
           ++s)
        for (const Mention& m : ir.steps[s].landmarks) {
          if (m.cls == MentionClass::kTarget)
            after = true;
          else if (after && !m.side.empty()) {
            target_side = m.side;
            break;
          }
        }
    }
    if (target_side.empty() && !ahead_side.empty() && target_here)
      target_side = ahead_side;
    if (target_side.empty() && ir.steps.size() > first_step &&
        !ir.steps.back().target_side.empty())
      target_side = ir.steps.back().target_side;
    if (stop_cue || (target_here && !target_side.empty())) {
      Step& s = new_step(StepKind::kStop);
      s.names_target = target_here;
      s.target_side = target_side.empty() ? ahead_side : target_side;
      // Move the target and its neighbours' mentions into the stop.
      for (size_t k = first_step; k + 1 < ir.steps.size(); ++k) {
        auto& lm = ir.steps[k].landmarks;
        for (auto it = lm.begin(); it != lm.end();) {
          if (it->cls == MentionClass::kTarget) {
            ir.steps.back().landmarks.push_back(*it);
            it = lm.erase(it);
          } else {
            ++it;
          }
        }
      }
      // An empty walk the stop clause opened with is not a step.
      for (size_t k = first_step; k + 1 < ir.steps.size();) {
        Step& e = ir.steps[k];
        if (e.kind == StepKind::kMove && !e.distance_m && e.landmarks.empty() &&
            e.frame == DirFrame::kNone) {
          ir.steps.erase(ir.steps.begin() + static_cast<long>(k));
        } else {
          ++k;
        }
      }
    }
    if (numbers > 2 || mentions > 2) ++ir.busy_clauses;
    (void)pending;
  }
  return ir;
}

// ---------------------------------------------------------------------------
// Ground truth

TruthStore MakeTruthStore(const scenes::Scene& scene,
                          const scenes::Catalogue& catalogue,
                          const map::OccupancyGrid& truth_grid) {
  TruthStore t;
  t.scene = &scene;
  t.grid = &truth_grid;
  for (const scenes::Placement& p : scene.placements) {
    const scenes::Sku* sku = catalogue.Find(p.sku_id);
    TruthPlacement tp;
    tp.position_m = p.position_m.head<2>();
    tp.category = sku ? sku->category : "";
    tp.zone = p.zone;
    tp.sku_id = p.sku_id;
    tp.level = p.level;
    t.placements.push_back(std::move(tp));
  }
  return t;
}

namespace {

double Cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

std::string SideName(double cross) { return cross > 0 ? "left" : "right"; }

}  // namespace

TruthRoute MakeTruthRoute(const TruthStore& truth,
                          const scenes::Pose2& start,
                          const std::vector<Vector2d>& polyline_m,
                          const Vector2d& goal_m,
                          const std::string& target_sku,
                          const scenes::Catalogue& catalogue,
                          const JudgeConfig& config) {
  TruthRoute r;
  r.polyline_m = polyline_m;
  r.goal_m = goal_m;
  for (size_t i = 1; i < polyline_m.size(); ++i)
    r.length_m += (polyline_m[i] - polyline_m[i - 1]).norm();
  // The shared chunking primitive with the judge's own parameters (never
  // the method's route options).
  routing::RouteOptions ro;
  ro.turn_threshold_deg = config.turn_threshold_deg;
  ro.around_threshold_deg = config.around_threshold_deg;
  ro.min_segment_length_m = config.min_segment_length_m;
  const std::vector<routing::RouteSegment> segs =
      routing::ChunkSegments(polyline_m, ro);
  const Vector2d entrance_dir(std::cos(start.yaw_rad), std::sin(start.yaw_rad));
  double along = 0.0;
  for (size_t k = 0; k < segs.size(); ++k) {
    TruthRoute::Segment s;
    s.start_m = segs[k].start_m;
    s.end_m = segs[k].end_m;
    s.length_m = segs[k].length_m;
    s.along_start_m = along;
    const Vector2d dir = (s.end_m - s.start_m).normalized();
    if (k == 0) {
      const double ang =
          std::atan2(Cross(entrance_dir, dir), entrance_dir.dot(dir)) * 180.0 /
          M_PI;
      if (std::abs(ang) >= config.around_threshold_deg)
        s.turn = "around";
      else if (ang > config.turn_threshold_deg)
        s.turn = "left";
      else if (ang < -config.turn_threshold_deg)
        s.turn = "right";
    } else {
      s.turn = std::string(routing::TurnName(segs[k].turn));
    }
    if (!s.turn.empty()) ++r.decision_points;
    r.segments.push_back(s);
    along += s.length_m;
  }
  // Openings: aisle-graph junctions near the segment's chord with a branch
  // to one side.
  if (truth.scene) {
    const scenes::AisleGraph& g = truth.scene->aisle_graph;
    std::vector<std::vector<Vector2d>> branches(g.nodes.size());
    for (const auto& e : g.edges) {
      if (e.a < 0 || e.b < 0 || e.a >= static_cast<int>(g.nodes.size()) ||
          e.b >= static_cast<int>(g.nodes.size()))
        continue;
      branches[e.a].push_back(g.nodes[e.b].p_m - g.nodes[e.a].p_m);
      branches[e.b].push_back(g.nodes[e.a].p_m - g.nodes[e.b].p_m);
    }
    for (auto& s : r.segments) {
      const Vector2d d = s.end_m - s.start_m;
      const double len = d.norm();
      if (len < 1e-9) continue;
      const Vector2d u = d / len;
      for (size_t n = 0; n < g.nodes.size(); ++n) {
        const Vector2d q = g.nodes[n].p_m - s.start_m;
        const double t = q.dot(u);
        if (t < 0.3 || t > len + 0.3 || std::abs(Cross(u, q)) > 0.5) continue;
        bool left = false, right = false;
        for (const Vector2d& b : branches[n]) {
          const Vector2d bu = b.normalized();
          const double c = Cross(u, bu);
          if (std::abs(bu.dot(u)) < 0.7) (c > 0 ? left : right) = true;
        }
        if (left) s.openings_left_m.push_back(s.along_start_m + t);
        if (right) s.openings_right_m.push_back(s.along_start_m + t);
      }
      std::sort(s.openings_left_m.begin(), s.openings_left_m.end());
      std::sort(s.openings_right_m.begin(), s.openings_right_m.end());
    }
  }
  // The goal: the target's placement, its side of the last heading.
  r.target_m = goal_m;
  if (!target_sku.empty()) {
    if (const scenes::Sku* sku = catalogue.Find(target_sku)) {
      r.goal_category = sku->category;
      r.goal_zone = sku->zone;
    }
    double best = 1e18;
    for (const TruthPlacement& p : truth.placements) {
      if (p.sku_id != target_sku) continue;
      const double d = (p.position_m - goal_m).squaredNorm();
      if (d < best) {
        best = d;
        r.target_m = p.position_m;
      }
    }
  }
  r.goal_side = "ahead";
  if (!r.segments.empty()) {
    const auto& last = r.segments.back();
    const Vector2d dir = (last.end_m - last.start_m).normalized();
    const Vector2d to = r.target_m - last.end_m;
    if (to.norm() > 0.2) {
      const double ang = std::atan2(Cross(dir, to), dir.dot(to)) * 180.0 / M_PI;
      if (std::abs(ang) > 45.0 && std::abs(ang) < 135.0)
        r.goal_side = SideName(ang);
      else if (std::abs(ang) >= 135.0)
        r.goal_side = "behind";
    }
  }
  return r;
}

// ---------------------------------------------------------------------------
// Judge

namespace {

// Grounding of a mapped-category mention along one truth segment.
struct Grounding {
  bool found = false;    // a placement of it within r_g, in sight
  bool side_ok = false;  // ... on the stated side (or no side stated)
};

Grounding Ground(const Mention& m,
                 const TruthRoute::Segment& seg,
                 const TruthStore& truth,
                 double radius_m,
                 double sight_end_tolerance_m) {
  Grounding g;
  const Vector2d d = seg.end_m - seg.start_m;
  const double len = d.norm();
  const Vector2d u = len > 1e-9 ? Vector2d(d / len) : Vector2d(1, 0);
  const int samples = std::max(1, static_cast<int>(std::ceil(len / 0.5)));
  const double r2 = radius_m * radius_m;
  for (const TruthPlacement& p : truth.placements) {
    const bool match = (!m.category.empty() && p.category == m.category) ||
                       (!m.zone.empty() && p.zone == m.zone);
    if (!match) continue;
    for (int s = 0; s <= samples; ++s) {
      const Vector2d q = seg.start_m + u * (len * s / samples);
      if ((p.position_m - q).squaredNorm() > r2) continue;
      if (truth.grid &&
          !instructions::LineOfSight(
              *truth.grid, q, p.position_m, sight_end_tolerance_m))
        continue;
      g.found = true;
      const std::string side = SideName(Cross(u, p.position_m - q));
      if (m.side.empty() || m.side == "ahead" || m.side == side) {
        g.side_ok = true;
        return g;
      }
    }
  }
  return g;
}

int ToScore(double raw, const std::vector<double>& t) {
  if (raw >= t[0]) return 5;
  if (raw >= t[1]) return 4;
  if (raw >= t[2]) return 3;
  if (raw >= t[3]) return 2;
  return 1;
}

void Cap(CriterionScore& c, int cap, const std::string& why) {
  if (c.score > cap) {
    c.score = cap;
    c.rules.push_back(StrFormat("cap %d: %s", cap, why.c_str()));
  }
}

double Ramp(double x, double ok, double zero) {
  if (x <= ok) return 1.0;
  if (x >= zero) return 0.0;
  return 1.0 - (x - ok) / (zero - ok);
}

}  // namespace

JudgeScores Judge(const ParsedInstruction& ir,
                  const TruthRoute& route,
                  const TruthStore& truth,
                  const JudgeConfig& cfg) {
  JudgeScores out;
  const int K = std::max<int>(1, static_cast<int>(route.segments.size()));
  // Decision points: segments that begin with a turn.
  std::vector<int> dps;
  for (size_t k = 0; k < route.segments.size(); ++k)
    if (!route.segments[k].turn.empty()) dps.push_back(static_cast<int>(k));
  const int D = static_cast<int>(dps.size());

  // IR turns, with the walked distance stated since the previous turn.
  struct IrTurn {
    int step;
    std::optional<double> since_m;
    bool has_landmark = false;
  };
  std::vector<IrTurn> turns;
  {
    std::optional<double> since = 0.0;
    for (size_t i = 0; i < ir.steps.size(); ++i) {
      const Step& s = ir.steps[i];
      if (s.kind == StepKind::kMove) {
        if (s.distance_m && since)
          *since += *s.distance_m;
        else if (!s.distance_m && s.frame != DirFrame::kNone)
          since.reset();
      } else if (s.kind == StepKind::kTurn) {
        IrTurn t{static_cast<int>(i), since, false};
        for (const auto& m : s.landmarks)
          if (m.cls == MentionClass::kMapCategory) t.has_landmark = true;
        if (i > 0)
          for (const auto& m : ir.steps[i - 1].landmarks)
            if (m.cls == MentionClass::kMapCategory) t.has_landmark = true;
        turns.push_back(t);
        since = s.distance_m ? std::optional<double>(*s.distance_m)
                             : std::optional<double>(0.0);
      }
    }
  }
  const int T = static_cast<int>(turns.size());
  auto dir_cost = [&](const Step& s, const std::string& gt) {
    if (s.frame == DirFrame::kEgo) return s.dir == gt ? 0.0 : 1.0;
    return 0.6;  // allocentric: not resolvable by the walker on the spot
  };
  auto match_cost = [&](int ti, int di) {
    const Step& s = ir.steps[turns[ti].step];
    const auto& seg = route.segments[dps[di]];
    const double prev_len =
        dps[di] > 0 ? route.segments[dps[di] - 1].length_m : 0.0;
    double dist = 0.5;
    if (turns[ti].since_m && dps[di] > 0 && prev_len > 0.1)
      dist = std::min(
          1.0,
          std::abs(std::log(std::max(0.1, *turns[ti].since_m) / prev_len)) /
              std::log(1.5));
    double count = 0.5;
    if (s.ordinal > 0 && dps[di] > 0) {
      const auto& prev = route.segments[dps[di] - 1];
      const auto& open =
          seg.turn == "left" ? prev.openings_left_m : prev.openings_right_m;
      count = (s.ordinal <= static_cast<int>(open.size()) &&
               std::abs(open[s.ordinal - 1] - seg.along_start_m) < 1.0)
                  ? 0.0
                  : 1.0;
    }
    const double lm = turns[ti].has_landmark ? 0.0 : 0.5;
    return 0.45 * dir_cost(s, seg.turn) + 0.2 * dist + 0.15 * count + 0.2 * lm;
  };
  // Monotone alignment (Needleman–Wunsch): skip a decision point 1.0, an
  // extra turn 0.8.
  std::vector<int> aligned_dp_of_turn(T, -1), turn_of_dp(D, -1);
  {
    std::vector<std::vector<double>> c(T + 1, std::vector<double>(D + 1, 0));
    std::vector<std::vector<int>> how(T + 1, std::vector<int>(D + 1, 0));
    for (int i = 1; i <= T; ++i) c[i][0] = 0.8 * i, how[i][0] = 1;
    for (int j = 1; j <= D; ++j) c[0][j] = 1.0 * j, how[0][j] = 2;
    for (int i = 1; i <= T; ++i)
      for (int j = 1; j <= D; ++j) {
        const double m = c[i - 1][j - 1] + match_cost(i - 1, j - 1);
        const double a = c[i - 1][j] + 0.8;
        const double b = c[i][j - 1] + 1.0;
        c[i][j] = m;
        how[i][j] = 0;
        if (a < c[i][j]) c[i][j] = a, how[i][j] = 1;
        if (b < c[i][j]) c[i][j] = b, how[i][j] = 2;
      }
    for (int i = T, j = D; i > 0 || j > 0;) {
      if (i > 0 && j > 0 && how[i][j] == 0) {
        // A match whose direction is unrelated (opposite side and nothing
        // else right) still counts as aligned: it is the wrong turn there.
        aligned_dp_of_turn[i - 1] = j - 1;
        turn_of_dp[j - 1] = i - 1;
        --i, --j;
      } else if (i > 0 && (j == 0 || how[i][j] == 1)) {
        --i;
      } else {
        --j;
      }
    }
  }
  // Segment of each step: after an aligned turn, that decision point's
  // segment.
  std::vector<int> seg_of_step(ir.steps.size(), 0);
  {
    int cur = 0;
    int ti = 0;
    for (size_t i = 0; i < ir.steps.size(); ++i) {
      if (ti < T && turns[ti].step == static_cast<int>(i)) {
        if (aligned_dp_of_turn[ti] >= 0) cur = dps[aligned_dp_of_turn[ti]];
        ++ti;
      }
      seg_of_step[i] = std::min(cur, K - 1);
    }
  }

  // ---- Egocentric Clarity
  CriterionScore& ec = out.ego;
  int opposite = 0, dp_right = 0, dp_unambiguous = 0;
  double ego_correct = 0.0;
  for (int j = 0; j < D; ++j) {
    const int ti = turn_of_dp[j];
    if (ti < 0) continue;
    const Step& s = ir.steps[turns[ti].step];
    const std::string& gt = route.segments[dps[j]].turn;
    if (s.frame == DirFrame::kEgo) {
      if (s.dir == gt) {
        ego_correct += 1.0;
        ++dp_right;
      } else {
        ++opposite;
      }
    } else {
      ego_correct += 0.0;  // allocentric turns cannot be checked on the spot
    }
  }
  bool any_ego_move = false, first_allo = false;
  for (size_t i = 0; i < ir.steps.size(); ++i) {
    const Step& s = ir.steps[i];
    if (s.frame == DirFrame::kEgo) any_ego_move = true;
    // "Walk 3 m, passing …" with no direction word: on from where one
    // stands, which is egocentric (a paraphrase of "go forward 3 m").
    if (s.kind == StepKind::kMove && s.frame == DirFrame::kNone &&
        (s.distance_m || !s.landmarks.empty()))
      any_ego_move = true;
    if (i == 0 &&
        (s.frame == DirFrame::kAllo || s.frame == DirFrame::kStoreRel))
      first_allo = true;
  }
  const double turn_ego =
      D > 0 ? ego_correct / D : (any_ego_move && !first_allo ? 1.0 : 0.0);
  const double dir_total = ir.n_ego + ir.n_allo + 0.5 * ir.n_store_rel;
  const double ego_ratio = dir_total > 0 ? ir.n_ego / dir_total : 0.0;
  const Step* stop = nullptr;
  for (const Step& s : ir.steps)
    if (s.kind == StepKind::kStop) stop = &s;
  double goal_side = 0.0;
  if (stop && !stop->target_side.empty()) {
    if (stop->target_side == route.goal_side)
      goal_side = 1.0;
    else if (stop->target_side == "ahead")
      goal_side = 0.5;
  }
  ec.raw = cfg.W("ego", "turn_ego_correct") * turn_ego +
           cfg.W("ego", "ego_ratio") * ego_ratio +
           cfg.W("ego", "goal_side_ego") * goal_side;
  ec.score = ToScore(ec.raw, cfg.thresholds);
  ec.rules.push_back(StrFormat(
      "turn_ego_correct=%.2f (%d/%d decision points)", turn_ego, dp_right, D));
  ec.rules.push_back(StrFormat("ego_ratio=%.2f (ego %d, allo %d, store %d)",
                               ego_ratio,
                               ir.n_ego,
                               ir.n_allo,
                               ir.n_store_rel));
  ec.rules.push_back(StrFormat("goal_side_ego=%.2f (said %s, truth %s)",
                               goal_side,
                               stop ? stop->target_side.c_str() : "-",
                               route.goal_side.c_str()));
  if (opposite > 0) Cap(ec, 2, "a turn to the wrong side");
  // Turns that match no decision point (keyword stuffing, another route's
  // turns) confuse more than they direct.
  int spurious_turns = 0;
  for (int ti = 0; ti < T; ++ti)
    if (aligned_dp_of_turn[ti] < 0) ++spurious_turns;
  const bool mostly_spurious = T >= 2 && 2 * spurious_turns > T;
  if (mostly_spurious) Cap(ec, 3, "most turns match no decision point");
  if (ir.n_ego == 0) Cap(ec, 1, "no egocentric direction");
  if (first_allo) Cap(ec, 3, "the first move needs a heading the user lacks");

  // ---- Landmark Utility
  CriterionScore& lu = out.landmark;
  double wsum = 0.0;
  int n_mentions = 0, n_bad_kind = 0, wrong_side = 0;
  std::vector<bool> seg_anchored(K, false);
  for (size_t i = 0; i < ir.steps.size(); ++i) {
    for (const Mention& m : ir.steps[i].landmarks) {
      if (m.cls == MentionClass::kTarget) continue;
      ++n_mentions;
      double w = 0.0;
      switch (m.cls) {
        case MentionClass::kMapCategory: {
          const int k = seg_of_step[i];
          Grounding g = Ground(m,
                               route.segments.empty() ? TruthRoute::Segment{}
                                                      : route.segments[k],
                               truth,
                               cfg.ground_radius_m,
                               cfg.sight_end_tolerance_m);
          if (!g.side_ok && k + 1 < K) {
            // A landmark said before a turn may lie at the next segment's
            // start: one segment of slack.
            Grounding g2 = Ground(m,
                                  route.segments[k + 1],
                                  truth,
                                  cfg.ground_radius_m,
                                  cfg.sight_end_tolerance_m);
            if (g2.side_ok) g = g2;
          }
          if (g.found && g.side_ok) {
            w = cfg.landmark_weights.at("map_category");
            seg_anchored[k] = true;
          } else if (g.found) {
            ++wrong_side;
          }
          break;
        }
        case MentionClass::kStructDistinctive:
          w = cfg.landmark_weights.at("struct_distinctive");
          break;
        case MentionClass::kStructGeneric:
          w = cfg.landmark_weights.at("struct_generic");
          break;
        case MentionClass::kVisual:
          w = cfg.landmark_weights.at("visual");
          ++n_bad_kind;
          break;
        case MentionClass::kTransient:
          w = cfg.landmark_weights.at("transient");
          ++n_bad_kind;
          break;
        default:
          w = cfg.landmark_weights.at("unknown");
      }
      wsum += w;
    }
  }
  const double precision_l = n_mentions ? wsum / n_mentions : 0.0;
  int anchored = 0;
  for (int j = 0; j < D; ++j) {
    const int k = dps[j];
    if (seg_anchored[k] || (k > 0 && seg_anchored[k - 1])) ++anchored;
  }
  bool goal_anchored = false;
  if (stop && stop->names_target && !stop->target_side.empty())
    goal_anchored = true;
  const double coverage_l =
      static_cast<double>(anchored + (goal_anchored ? 1 : 0)) / (D + 1);
  lu.raw = cfg.W("landmark", "precision") * precision_l +
           cfg.W("landmark", "coverage") * coverage_l;
  lu.score = ToScore(lu.raw, cfg.thresholds);
  lu.rules.push_back(
      StrFormat("precision=%.2f over %d mentions", precision_l, n_mentions));
  lu.rules.push_back(StrFormat("coverage=%.2f (%d/%d decision points%s)",
                               coverage_l,
                               anchored,
                               D,
                               goal_anchored ? ", goal" : ""));
  if (n_mentions == 0) Cap(lu, 1, "no landmark mentions");
  if (n_mentions > 0 && 2 * n_bad_kind >= n_mentions)
    Cap(lu, 2, "half the landmarks are transient or visual");
  if (wrong_side > 0) Cap(lu, 3, "a landmark on the wrong side");

  // ---- Cognitive Load
  CriterionScore& cl = out.cognitive;
  int actionable = 0;
  for (const Step& s : ir.steps)
    if (s.kind != StepKind::kMove || s.distance_m || !s.landmarks.empty())
      ++actionable;
  const double rho = static_cast<double>(actionable) / K;
  double f_chunk;
  if (route.segments.size() <= 1) {
    f_chunk = actionable >= 1 && actionable <= 3
                  ? 1.0
                  : (actionable == 0 ? 0.0 : Ramp(actionable, 3, 8));
  } else if (rho < 0.8) {
    f_chunk = std::clamp((rho - 0.25) / (0.8 - 0.25), 0.0, 1.0);
  } else {
    f_chunk = Ramp(rho, 2.0, 4.0);
  }
  const double wpd = static_cast<double>(ir.words) / K;
  const double f_len = Ramp(wpd,
                            cfg.cognitive_limits.at("words_per_segment_ok"),
                            cfg.cognitive_limits.at("words_per_segment_zero"));
  const double msl =
      ir.sentences ? static_cast<double>(ir.words) / ir.sentences : ir.words;
  const double f_sent = Ramp(msl,
                             cfg.cognitive_limits.at("sentence_words_ok"),
                             cfg.cognitive_limits.at("sentence_words_zero"));
  int repeats = 0;
  for (size_t i = 1; i < ir.steps.size(); ++i) {
    const Step& a = ir.steps[i - 1];
    const Step& b = ir.steps[i];
    if (a.kind == b.kind && a.dir == b.dir && !b.distance_m &&
        b.landmarks.empty() && b.ordinal == 0)
      ++repeats;
  }
  const double red =
      (ir.steps.empty() ? 0.0
                        : static_cast<double>(repeats) / ir.steps.size()) /
          2.0 +
      ir.repeated_4grams / 2.0;
  const double f_red = 1.0 - std::min(1.0, 2.0 * red);
  const double f_mem = std::clamp(
      1.0 - 0.15 * (ir.max_ordinal > cfg.cognitive_limits.at("max_ordinal")) -
          0.1 * ir.busy_clauses,
      0.0,
      1.0);
  cl.raw = cfg.W("cognitive", "chunk") * f_chunk +
           cfg.W("cognitive", "length") * f_len +
           cfg.W("cognitive", "sentence") * f_sent +
           cfg.W("cognitive", "redundancy") * f_red +
           cfg.W("cognitive", "memory") * f_mem;
  cl.score = ToScore(cl.raw, cfg.thresholds);
  cl.rules.push_back(
      StrFormat("chunk=%.2f (%d steps / %d segments), words/segment=%.1f, "
                "sentence=%.1f words, redundancy=%.2f, memory=%.2f",
                f_chunk,
                actionable,
                K,
                wpd,
                msl,
                red,
                f_mem));

  if (mostly_spurious) Cap(cl, 2, "most turns match no decision point");

  // ---- Safety & Completeness
  CriterionScore& sc = out.safety;
  const auto& tol = cfg.distance_tolerance;
  for (int j = 0; j < D; ++j) {
    const int ti = turn_of_dp[j];
    if (ti < 0) continue;
    const Step& s = ir.steps[turns[ti].step];
    const auto& seg = route.segments[dps[j]];
    if (!(s.frame == DirFrame::kEgo && s.dir == seg.turn)) continue;
    // Unambiguous: the locators pick exactly this opening among those on
    // the previous segment with a branch to that side.
    if (dps[j] == 0) {
      ++dp_unambiguous;  // a turn at the start: there is nothing before it
      continue;
    }
    const auto& prev = route.segments[dps[j] - 1];
    const auto& open =
        seg.turn == "left" ? prev.openings_left_m : prev.openings_right_m;
    std::vector<double> cands = open;
    auto near_dp = [&](double a) {
      return std::abs(a - seg.along_start_m) < 1.0;
    };
    bool has_dp = false;
    for (double a : cands) has_dp = has_dp || near_dp(a);
    if (!has_dp) cands.push_back(seg.along_start_m);
    std::sort(cands.begin(), cands.end());
    std::vector<double> keep;
    const bool has_dist = turns[ti].since_m && *turns[ti].since_m > 0.0;
    for (double a : cands) {
      bool ok = true;
      if (has_dist) {
        const double want = prev.along_start_m + *turns[ti].since_m;
        const double d = std::abs(a - want);
        const double lim =
            want - prev.along_start_m < tol.at("absolute_below_m")
                ? tol.at("absolute_m")
                : tol.at("relative") * (want - prev.along_start_m);
        ok = d <= lim;
      }
      if (ok && s.ordinal > 0) {
        const int idx = static_cast<int>(
            std::lower_bound(cands.begin(), cands.end(), a) - cands.begin());
        ok = idx + 1 == s.ordinal;
      }
      if (ok) keep.push_back(a);
    }
    bool unique = false;
    if (!has_dist && s.ordinal == 0) {
      // No locator: the walker turns at the first such opening (or at a
      // grounded landmark).
      unique =
          (!cands.empty() && near_dp(cands.front())) || turns[ti].has_landmark;
    } else {
      unique = keep.size() == 1 && near_dp(keep[0]);
    }
    if (unique) ++dp_unambiguous;
  }
  const double turn_recall = D ? static_cast<double>(dp_right) / D : 1.0;
  const double turn_recall_u =
      D ? static_cast<double>(dp_unambiguous) / D : 1.0;
  int aligned_turns = 0;
  for (int ti = 0; ti < T; ++ti)
    if (aligned_dp_of_turn[ti] >= 0) ++aligned_turns;
  const double precision_t =
      T ? static_cast<double>(aligned_turns) / T : (D == 0 ? 1.0 : 0.0);
  double term = 0.0;
  if (stop) {
    const bool side_ok = stop->target_side == route.goal_side;
    if (stop->names_target && side_ok)
      term = 1.0;
    else if (stop->names_target && stop->target_side.empty())
      term = 0.75;
    else if (stop->names_target && stop->target_side == "ahead")
      term = 0.5;
    else if (stop->names_target)
      term = 0.25;
    else
      term = 0.5;
  }
  // The end must come at the end (research note R2, R8): a turn or a stated
  // walk after the first stop means the text goes on past its own
  // destination (steps given in reverse, a text repeated).
  bool steps_after_stop = false;
  {
    bool stopped = false;
    for (const Step& s : ir.steps) {
      if (s.kind == StepKind::kStop) stopped = true;
      // A direction word alone after the stop describes where the target
      // is ("straight ahead of you"), not a walk.
      if (stopped && (s.kind == StepKind::kTurn ||
                      (s.kind == StepKind::kMove && s.distance_m)))
        steps_after_stop = true;
    }
  }
  if (steps_after_stop) term = std::min(term, 0.25);
  int seg_with_extent = 0;
  {
    std::vector<bool> has(K, false);
    for (size_t i = 0; i < ir.steps.size(); ++i)
      if (ir.steps[i].distance_m || ir.steps[i].ordinal > 0)
        has[seg_of_step[i]] = true;
    for (int k = 0; k < K; ++k)
      if (has[k] || seg_anchored[k]) ++seg_with_extent;
  }
  const double extent = static_cast<double>(seg_with_extent) / K;
  double tru = turn_recall_u, tr = turn_recall, pt = precision_t;
  if (D == 0) {
    // No decision point: the turn terms are whether the walk is straight
    // (no spurious turns) and egocentric.
    const double ok = (T == 0 && any_ego_move && !first_allo) ? 1.0 : 0.0;
    tru = tr = pt = ok;
  }
  sc.raw = cfg.W("safety", "turn_recall_unambiguous") * tru +
           cfg.W("safety", "turn_recall") * tr +
           cfg.W("safety", "turn_precision") * pt +
           cfg.W("safety", "termination") * term +
           cfg.W("safety", "extent") * extent;
  sc.score = ToScore(sc.raw, cfg.thresholds);
  sc.rules.push_back(StrFormat(
      "turn_recall_u=%.2f, turn_recall=%.2f, precision_T=%.2f, term=%.2f, "
      "extent=%.2f",
      tru,
      tr,
      pt,
      term,
      extent));
  int unmatched = 0;
  for (int j = 0; j < D; ++j)
    if (turn_of_dp[j] < 0) ++unmatched;
  if (unmatched > 0)
    Cap(sc, 3, StrFormat("%d decision point(s) without a turn", unmatched));
  if (opposite > 0) Cap(sc, 2, "a turn to the wrong side");
  if (term == 0.0) Cap(sc, 2, "no termination");
  if (steps_after_stop) Cap(sc, 2, "the route goes on after the stop");

  // ---- Universal Design
  CriterionScore& ud = out.universal;
  const double pen = cfg.penalties.at("screen") * ir.n_screen +
                     cfg.penalties.at("colour") * ir.n_colour +
                     cfg.penalties.at("appearance") * ir.n_appearance +
                     cfg.penalties.at("deixis") * ir.n_deixis +
                     cfg.penalties.at("vision_verb") * ir.n_vision_verb +
                     cfg.penalties.at("signage") * ir.n_signage;
  const double u = pen / std::max(1, actionable);
  int nonvisual_segs = 0;
  {
    std::vector<bool> has(K, false);
    for (size_t i = 0; i < ir.steps.size(); ++i)
      if (ir.steps[i].distance_m || ir.steps[i].ordinal > 0)
        has[seg_of_step[i]] = true;
    for (int k = 0; k < K; ++k)
      if (has[k]) ++nonvisual_segs;
  }
  double nonvisual = static_cast<double>(nonvisual_segs) / K;
  if (ir.n_nonvisual > 0) nonvisual = std::min(1.0, nonvisual + 0.25);
  ud.raw = cfg.W("universal", "penalty") * (1.0 - std::min(1.0, u)) +
           cfg.W("universal", "nonvisual") * nonvisual;
  ud.score = ToScore(ud.raw, cfg.thresholds);
  ud.rules.push_back(StrFormat(
      "visual penalty=%.2f per step (colour %d, appearance %d, deixis %d, "
      "vision verbs %d, screen %d, signs %d), nonvisual=%.2f",
      u,
      ir.n_colour,
      ir.n_appearance,
      ir.n_deixis,
      ir.n_vision_verb,
      ir.n_screen,
      ir.n_signage,
      nonvisual));
  if (ir.n_screen > 0) Cap(ud, 2, "refers to a screen");
  if (ir.n_deixis > 0) Cap(ud, 2, "pointing words (here / there)");

  // A keyword list ("left right, pickles, tea, rice, …"): most pieces are
  // bare words without a verb. Words strung together are not directions,
  // whatever lexicon entries they hit (research note §6, V4).
  if (ir.bare_pieces >= cfg.cognitive_limits.at("keyword_list_pieces") &&
      ir.bare_pieces >=
          cfg.cognitive_limits.at("keyword_list_share") * ir.pieces) {
    const std::string why =
        StrFormat("a keyword list: %d of %d pieces are bare words",
                  ir.bare_pieces,
                  ir.pieces);
    for (CriterionScore* c : {&ec, &lu, &cl, &sc, &ud}) Cap(*c, 2, why);
  }
  out.avg = (ec.score + lu.score + cl.score + sc.score + ud.score) / 5.0;
  auto part = [](const char* n, const CriterionScore& c) {
    std::string s = StrFormat("%s=%d (", n, c.score);
    for (size_t i = 0; i < c.rules.size(); ++i)
      s += (i ? "; " : "") + c.rules[i];
    return s + ")";
  };
  out.rationale = part("EC", ec) + " " + part("LU", lu) + " " + part("CL", cl) +
                  " " + part("SC", sc) + " " + part("UD", ud);
  return out;
}

nlohmann::json ToJson(const JudgeScores& s) {
  auto c = [](const CriterionScore& x) {
    return nlohmann::json{
        {"score", x.score}, {"raw", x.raw}, {"rules", x.rules}};
  };
  return {{"ego", c(s.ego)},
          {"landmark", c(s.landmark)},
          {"cognitive", c(s.cognitive)},
          {"safety", c(s.safety)},
          {"universal", c(s.universal)},
          {"avg", s.avg},
          {"rationale", s.rationale}};
}

nlohmann::json ToJson(const ParsedInstruction& ir) {
  auto kind = [](StepKind k) {
    return k == StepKind::kTurn   ? "turn"
           : k == StepKind::kStop ? "stop"
                                  : "move";
  };
  auto frame = [](DirFrame f) {
    switch (f) {
      case DirFrame::kEgo:
        return "ego";
      case DirFrame::kAllo:
        return "allo";
      case DirFrame::kStoreRel:
        return "store";
      case DirFrame::kNone:
        break;
    }
    return "";
  };
  auto unit = [](DistanceUnit u) {
    switch (u) {
      case DistanceUnit::kMetric:
        return "m";
      case DistanceUnit::kSteps:
        return "steps";
      case DistanceUnit::kImperial:
        return "imperial";
      case DistanceUnit::kNone:
        break;
    }
    return "";
  };
  nlohmann::json steps = nlohmann::json::array();
  for (const Step& s : ir.steps) {
    nlohmann::json j = {{"kind", kind(s.kind)}};
    if (!s.dir.empty()) {
      j["dir"] = s.dir;
      j["frame"] = frame(s.frame);
    }
    if (s.distance_m) {
      j["distance_m"] = *s.distance_m;
      j["unit"] = unit(s.distance_unit);
      j["count"] = s.distance_count;
    }
    if (s.magnitude_deg > 0) j["magnitude_deg"] = s.magnitude_deg;
    if (s.ordinal > 0) j["ordinal"] = s.ordinal;
    nlohmann::json marks = nlohmann::json::array();
    for (const Mention& m : s.landmarks) {
      nlohmann::json mj = {{"phrase", m.phrase},
                           {"class", std::string(MentionClassName(m.cls))}};
      if (!m.category.empty()) mj["category"] = m.category;
      if (!m.zone.empty()) mj["zone"] = m.zone;
      if (!m.side.empty()) mj["side"] = m.side;
      marks.push_back(std::move(mj));
    }
    if (!marks.empty()) j["landmarks"] = std::move(marks);
    if (s.names_target) j["names_target"] = true;
    if (!s.target_side.empty()) j["target_side"] = s.target_side;
    steps.push_back(std::move(j));
  }
  return {{"steps", std::move(steps)},
          {"words", ir.words},
          {"sentences", ir.sentences},
          {"directions",
           {{"ego", ir.n_ego}, {"allo", ir.n_allo}, {"store", ir.n_store_rel}}},
          {"visual",
           {{"colour", ir.n_colour},
            {"appearance", ir.n_appearance},
            {"deixis", ir.n_deixis},
            {"vision_verb", ir.n_vision_verb},
            {"screen", ir.n_screen},
            {"signage", ir.n_signage}}},
          {"nonvisual", ir.n_nonvisual}};
}

}  // namespace gist::metrics
