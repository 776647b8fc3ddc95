#include "gist/metrics/parser_gold.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

using nlohmann::json;

const std::set<std::string>& CompassWords() {
  static const std::set<std::string> k = {"north",
                                          "south",
                                          "east",
                                          "west",
                                          "northeast",
                                          "northwest",
                                          "southeast",
                                          "southwest"};
  return k;
}

bool IsSide(const std::string& s) {
  return s.empty() || s == "left" || s == "right" || s == "ahead" ||
         s == "behind";
}

std::optional<MentionClass> ClassNamed(const std::string& name) {
  for (MentionClass c : {MentionClass::kMapCategory,
                         MentionClass::kStructDistinctive,
                         MentionClass::kStructGeneric,
                         MentionClass::kTransient,
                         MentionClass::kVisual,
                         MentionClass::kTarget,
                         MentionClass::kUnknown})
    if (MentionClassName(c) == name) return c;
  return std::nullopt;
}

std::string LowerAscii(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// "slight left" → {left, slight}; "north" → {north, ""}.
std::optional<GoldInstruction::Direction> ReadDirection(const std::string& s) {
  GoldInstruction::Direction d;
  std::string rest = s;
  for (const char* m : {"slight", "sharp"}) {
    const std::string prefix = std::string(m) + " ";
    if (rest.rfind(prefix, 0) == 0) {
      d.magnitude = m;
      rest = rest.substr(prefix.size());
    }
  }
  const bool turn = rest == "left" || rest == "right";
  if (!d.magnitude.empty() && !turn) return std::nullopt;
  if (!turn && rest != "around" && rest != "straight" && rest != "store" &&
      !CompassWords().count(rest))
    return std::nullopt;
  d.dir = rest;
  return d;
}

// "12 m", "2.5 m", "20 ft", "15 yd", "3 steps".
std::optional<GoldInstruction::Distance> ReadDistance(const std::string& s) {
  const size_t sp = s.find(' ');
  if (sp == std::string::npos) return std::nullopt;
  const std::string num = s.substr(0, sp), unit = s.substr(sp + 1);
  char* end = nullptr;
  const double v = std::strtod(num.c_str(), &end);
  if (num.empty() || *end != '\0' || !(v > 0.0)) return std::nullopt;
  GoldInstruction::Distance d;
  if (unit == "steps") {
    d.steps = true;
    d.value = v;
  } else if (unit == "m") {
    d.value = v;
  } else if (unit == "ft") {
    d.value = v * 0.3048;
  } else if (unit == "yd") {
    d.value = v * 0.9144;
  } else {
    return std::nullopt;
  }
  return d;
}

Result<GoldInstruction> ReadEntry(
    const json& e,
    const std::string& where,
    const std::map<std::string, std::string>& styles) {
  if (!e.is_object()) return ParseError(where + ": must be an object");
  GoldInstruction g;
  std::vector<std::string> directions, distances;
  json counts, landmarks;
  JsonReader r(e, where);
  r.Required("id", g.id);
  r.Required("style", g.style);
  r.Required("target", g.target);
  r.Required("text", g.text);
  r.Required("directions", directions);
  r.Required("distances", distances);
  r.Required("counts", counts);
  r.Required("landmarks", landmarks);
  r.Required("stop", g.stop);
  r.Required("stop_side", g.stop_side);
  GIST_RETURN_IF_ERROR(r.Finish());
  for (const auto& [key, value] : {std::pair{"id", &g.id},
                                   std::pair{"target", &g.target},
                                   std::pair{"text", &g.text}})
    if (value->empty())
      return ParseError(where + "." + key + ": must not be empty");
  if (!styles.count(g.style))
    return ParseError(where + ".style = \"" + g.style +
                      "\": not one of the file's styles");
  for (size_t i = 0; i < directions.size(); ++i) {
    auto d = ReadDirection(directions[i]);
    if (!d)
      return ParseError(
          StrFormat("%s.directions[%zu] = \"%s\": not "
                    "'[slight |sharp ]<dir>' with dir left, "
                    "right, around, straight, a compass word "
                    "or store (magnitudes on left/right only)",
                    where.c_str(),
                    i,
                    directions[i].c_str()));
    g.directions.push_back(*d);
  }
  for (size_t i = 0; i < distances.size(); ++i) {
    auto d = ReadDistance(distances[i]);
    if (!d)
      return ParseError(
          StrFormat("%s.distances[%zu] = \"%s\": not '<number "
                    "> 0> <m|ft|yd|steps>'",
                    where.c_str(),
                    i,
                    distances[i].c_str()));
    g.distances.push_back(*d);
  }
  if (!counts.is_array())
    return ParseError(where + ".counts: must be an array");
  for (size_t i = 0; i < counts.size(); ++i) {
    if (!counts[i].is_number_integer() || counts[i].get<int64_t>() < 1)
      return ParseError(
          StrFormat("%s.counts[%zu] = %s: must be an integer "
                    ">= 1",
                    where.c_str(),
                    i,
                    counts[i].dump().c_str()));
    g.counts.push_back(counts[i].get<int>());
  }
  if (!landmarks.is_array())
    return ParseError(where + ".landmarks: must be an array");
  const std::string text = LowerAscii(g.text);
  for (size_t i = 0; i < landmarks.size(); ++i) {
    const std::string lw = StrFormat("%s.landmarks[%zu]", where.c_str(), i);
    if (!landmarks[i].is_object())
      return ParseError(lw + ": must be an object");
    GoldInstruction::Landmark m;
    std::string cls;
    JsonReader lr(landmarks[i], lw);
    lr.Required("span", m.span);
    lr.Required("class", cls);
    lr.Optional("side", m.side);
    GIST_RETURN_IF_ERROR(lr.Finish());
    if (m.span.empty() || text.find(LowerAscii(m.span)) == std::string::npos)
      return ParseError(lw + ".span: \"" + m.span + "\" is not in the text");
    auto c = ClassNamed(cls);
    if (!c)
      return ParseError(lw + ".class = \"" + cls +
                        "\": not a mention class (map_category, "
                        "struct_distinctive, struct_generic, transient, "
                        "visual, target, unknown)");
    m.cls = *c;
    if (landmarks[i].contains("side") && (m.side.empty() || !IsSide(m.side)))
      return ParseError(lw + ".side = \"" + m.side +
                        "\": must be left, right, ahead or behind");
    g.landmarks.push_back(std::move(m));
  }
  if (!IsSide(g.stop_side))
    return ParseError(where + ".stop_side = \"" + g.stop_side +
                      "\": must be left, right, ahead, behind or \"\"");
  if (!g.stop && !g.stop_side.empty())
    return ParseError(where + ".stop_side = \"" + g.stop_side +
                      "\": a side without a stop");
  return g;
}

// Words of a span or phrase for the overlap test.
std::set<std::string> ContentWords(const std::string& s) {
  static const std::set<std::string> kStop = {
      "the", "a", "an", "of", "and", "your", "this", "that", "s"};
  std::set<std::string> out;
  std::string w;
  auto flush = [&] {
    if (!w.empty() && !kStop.count(w)) out.insert(w);
    w.clear();
  };
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      w.push_back(
          static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    else
      flush();
  }
  flush();
  return out;
}

bool Overlap(const std::set<std::string>& a, const std::set<std::string>& b) {
  for (const std::string& w : a)
    if (b.count(w)) return true;
  return false;
}

// Length of the longest common subsequence of gold and parsed under `eq`.
template <typename G, typename P, typename Eq>
MatchCounts InOrder(const std::vector<G>& gold,
                    const std::vector<P>& parsed,
                    Eq eq) {
  std::vector<std::vector<int>> l(gold.size() + 1,
                                  std::vector<int>(parsed.size() + 1, 0));
  for (size_t i = 1; i <= gold.size(); ++i)
    for (size_t j = 1; j <= parsed.size(); ++j)
      l[i][j] = eq(gold[i - 1], parsed[j - 1])
                    ? l[i - 1][j - 1] + 1
                    : std::max(l[i - 1][j], l[i][j - 1]);
  return {l[gold.size()][parsed.size()],
          static_cast<int>(gold.size()),
          static_cast<int>(parsed.size())};
}

// A maximum one-to-one matching (Kuhn's augmenting paths, gold in order);
// pairs[k] = the parsed index matched to gold k, or -1.
std::vector<int> MaxMatching(size_t n_gold,
                             size_t n_parsed,
                             const std::vector<std::vector<bool>>& ok) {
  std::vector<int> owner(n_parsed, -1);
  std::vector<bool> seen;
  auto augment = [&](auto&& self, size_t g) -> bool {
    for (size_t p = 0; p < n_parsed; ++p) {
      if (!ok[g][p] || seen[p]) continue;
      seen[p] = true;
      if (owner[p] < 0 || self(self, static_cast<size_t>(owner[p]))) {
        owner[p] = static_cast<int>(g);
        return true;
      }
    }
    return false;
  };
  for (size_t g = 0; g < n_gold; ++g) {
    seen.assign(n_parsed, false);
    augment(augment, g);
  }
  std::vector<int> pairs(n_gold, -1);
  for (size_t p = 0; p < n_parsed; ++p)
    if (owner[p] >= 0)
      pairs[static_cast<size_t>(owner[p])] = static_cast<int>(p);
  return pairs;
}

std::string MagnitudeClass(double magnitude_deg) {
  if (magnitude_deg <= 0.0) return "";
  return magnitude_deg < 90.0 ? "slight" : "sharp";
}

json Figure(const MatchCounts& m, double target) {
  const auto f1 = m.F1();
  return {{"f1", f1 ? json(*f1) : json(nullptr)},
          {"precision", m.Precision() ? json(*m.Precision()) : json(nullptr)},
          {"recall", m.Recall() ? json(*m.Recall()) : json(nullptr)},
          {"tp", m.tp},
          {"gold", m.gold},
          {"parsed", m.parsed},
          {"target", target},
          {"meets_target", f1 ? json(*f1 >= target) : json(nullptr)}};
}

// The note's targets (§6, V3).
constexpr double kDirectionTarget = 0.95;
constexpr double kDistanceCountTarget = 0.9;
constexpr double kLandmarkTarget = 0.85;
constexpr double kTerminationTarget = 0.95;

json ScoreJson(const ParserGoldScore& s) {
  json lm = Figure(s.landmark, kLandmarkTarget);
  const auto span = s.landmark_span.F1();
  lm["span_only_f1"] = span ? json(*span) : json(nullptr);
  lm["side_accuracy"] =
      s.sides_checked
          ? json(static_cast<double>(s.sides_right) / s.sides_checked)
          : json(nullptr);
  lm["sides_checked"] = s.sides_checked;
  json dc = Figure(s.DistanceCount(), kDistanceCountTarget);
  dc["distance"] = Figure(s.distance, kDistanceCountTarget);
  dc["count"] = Figure(s.count, kDistanceCountTarget);
  for (const char* k : {"target", "meets_target"}) {
    dc["distance"].erase(k);
    dc["count"].erase(k);
  }
  const auto term = s.TerminationAccuracy();
  return {{"instructions", s.instructions},
          {"direction", Figure(s.direction, kDirectionTarget)},
          {"distance_count", dc},
          {"landmark", lm},
          {"termination",
           {{"accuracy", term ? json(*term) : json(nullptr)},
            {"right", s.termination_right},
            {"stop_presence_accuracy",
             s.instructions ? json(static_cast<double>(s.stop_presence_right) /
                                   s.instructions)
                            : json(nullptr)},
            {"target", kTerminationTarget},
            {"meets_target",
             term ? json(*term >= kTerminationTarget) : json(nullptr)}}}};
}

}  // namespace

// ---------------------------------------------------------------------------
// The gold file

Result<ParserGold> ParserGold::FromJson(const json& j,
                                        const std::string& source) {
  ParserGold g;
  if (!j.is_object()) return ParseError(source + ": must be an object");
  int format = 0;
  std::string about;
  json entries;
  JsonReader r(j, source);
  r.Required("format_version", format);
  r.Required("version", g.version);
  r.Required("about", about);
  r.Required("styles", g.styles);
  r.Required("entries", entries);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (format != 1)
    return ParseError(source + ".format_version = " + std::to_string(format) +
                      ": only 1 is known");
  if (g.version.empty())
    return ParseError(source + ".version: must not be empty");
  if (g.styles.empty())
    return ParseError(source + ".styles: must name at least one style");
  if (!entries.is_array())
    return ParseError(source + ".entries: must be an array");
  std::set<std::string> ids;
  for (size_t i = 0; i < entries.size(); ++i) {
    std::string where = StrFormat("%s.entries[%zu]", source.c_str(), i);
    if (entries[i].is_object() && entries[i].contains("id") &&
        entries[i]["id"].is_string())
      where += " (" + entries[i]["id"].get<std::string>() + ")";
    GIST_ASSIGN_OR_RETURN(GoldInstruction e,
                          ReadEntry(entries[i], where, g.styles));
    if (!ids.insert(e.id).second)
      return ParseError(where + ".id: \"" + e.id + "\" is repeated");
    g.entries.push_back(std::move(e));
  }
  return g;
}

Result<ParserGold> ParserGold::Load(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, 4 << 20, "a parser gold set"));
  GIST_ASSIGN_OR_RETURN(json j, ParseJson(text, path.string()));
  GIST_ASSIGN_OR_RETURN(ParserGold g, FromJson(j, path.string()));
  g.sha = StrFormat("%016llx", static_cast<unsigned long long>(SeedOf(text)));
  return g;
}

std::filesystem::path ParserGold::DefaultPath() {
  return JudgeConfig::DefaultPath().parent_path() / "parser_gold_v1.json";
}

// ---------------------------------------------------------------------------
// Scoring

std::optional<double> MatchCounts::F1() const {
  if (gold + parsed == 0) return std::nullopt;
  return 2.0 * tp / (gold + parsed);
}

std::optional<double> MatchCounts::Precision() const {
  if (parsed == 0) return std::nullopt;
  return static_cast<double>(tp) / parsed;
}

std::optional<double> MatchCounts::Recall() const {
  if (gold == 0) return std::nullopt;
  return static_cast<double>(tp) / gold;
}

MatchCounts& MatchCounts::operator+=(const MatchCounts& o) {
  tp += o.tp;
  gold += o.gold;
  parsed += o.parsed;
  return *this;
}

MatchCounts ParserGoldScore::DistanceCount() const {
  MatchCounts m = distance;
  m += count;
  return m;
}

std::optional<double> ParserGoldScore::TerminationAccuracy() const {
  if (instructions == 0) return std::nullopt;
  return static_cast<double>(termination_right) / instructions;
}

ParserGoldScore& ParserGoldScore::operator+=(const ParserGoldScore& o) {
  instructions += o.instructions;
  direction += o.direction;
  distance += o.distance;
  count += o.count;
  landmark += o.landmark;
  landmark_span += o.landmark_span;
  sides_checked += o.sides_checked;
  sides_right += o.sides_right;
  termination_right += o.termination_right;
  stop_presence_right += o.stop_presence_right;
  return *this;
}

ParserGoldScore ScoreParse(const ParsedInstruction& ir,
                           const GoldInstruction& gold) {
  ParserGoldScore s;
  s.instructions = 1;
  // Directions.
  std::vector<GoldInstruction::Direction> dirs;
  for (const Step& st : ir.steps) {
    if (st.dir.empty()) continue;
    if (st.kind != StepKind::kTurn && st.kind != StepKind::kMove) continue;
    std::string d = st.dir;
    d.erase(std::remove(d.begin(), d.end(), '-'), d.end());  // north-east
    dirs.push_back(
        {d,
         st.kind == StepKind::kTurn ? MagnitudeClass(st.magnitude_deg) : ""});
  }
  s.direction = InOrder(gold.directions,
                        dirs,
                        [](const GoldInstruction::Direction& a,
                           const GoldInstruction::Direction& b) {
                          return a.dir == b.dir && a.magnitude == b.magnitude;
                        });
  // Distances and counts.
  std::vector<GoldInstruction::Distance> dists;
  std::vector<int> counts;
  for (const Step& st : ir.steps) {
    if (st.distance_m) {
      const bool steps = st.distance_unit == DistanceUnit::kSteps;
      dists.push_back({steps, steps ? st.distance_count : *st.distance_m});
    }
    if (st.ordinal > 0) counts.push_back(st.ordinal);
  }
  s.distance =
      InOrder(gold.distances,
              dists,
              [](const GoldInstruction::Distance& g,
                 const GoldInstruction::Distance& p) {
                return g.steps == p.steps &&
                       std::abs(p.value - g.value) <= 0.1 * g.value + 1e-9;
              });
  s.count = InOrder(gold.counts, counts, std::equal_to<int>());
  // Landmarks.
  std::vector<const Mention*> mentions;
  for (const Step& st : ir.steps)
    for (const Mention& m : st.landmarks) mentions.push_back(&m);
  const size_t ng = gold.landmarks.size(), np = mentions.size();
  std::vector<std::vector<bool>> span_ok(ng, std::vector<bool>(np)),
      both_ok(ng, std::vector<bool>(np));
  for (size_t g = 0; g < ng; ++g) {
    const auto gw = ContentWords(gold.landmarks[g].span);
    for (size_t p = 0; p < np; ++p) {
      span_ok[g][p] = Overlap(gw, ContentWords(mentions[p]->phrase));
      both_ok[g][p] =
          span_ok[g][p] && mentions[p]->cls == gold.landmarks[g].cls;
    }
  }
  const std::vector<int> pairs = MaxMatching(ng, np, both_ok);
  int tp = 0;
  for (size_t g = 0; g < ng; ++g) {
    if (pairs[g] < 0) continue;
    ++tp;
    if (gold.landmarks[g].side.empty()) continue;
    ++s.sides_checked;
    s.sides_right +=
        mentions[static_cast<size_t>(pairs[g])]->side == gold.landmarks[g].side;
  }
  s.landmark = {tp, static_cast<int>(ng), static_cast<int>(np)};
  int span_tp = 0;
  for (int p : MaxMatching(ng, np, span_ok)) span_tp += p >= 0;
  s.landmark_span = {span_tp, static_cast<int>(ng), static_cast<int>(np)};
  // Termination: the last stop step, as the judge reads it.
  const Step* stop = nullptr;
  for (const Step& st : ir.steps)
    if (st.kind == StepKind::kStop) stop = &st;
  s.stop_presence_right = (stop != nullptr) == gold.stop;
  s.termination_right =
      s.stop_presence_right && (!stop || stop->target_side == gold.stop_side);
  return s;
}

ParserGoldReport ScoreParserGold(const ParserGold& gold,
                                 const JudgeConfig& config) {
  ParserGoldReport r;
  r.gold_version = gold.version;
  r.gold_sha = gold.sha;
  r.judge_version = config.version;
  for (const auto& [style, about] : gold.styles) r.by_style[style];
  for (const GoldInstruction& e : gold.entries) {
    const ParserGoldScore s =
        ScoreParse(ParseInstruction(e.text, config, e.target), e);
    r.by_style[e.style] += s;
    r.overall += s;
    std::vector<std::string> lost;
    auto check = [&](const char* name, const MatchCounts& m) {
      if (m.tp != m.gold || m.tp != m.parsed) lost.push_back(name);
    };
    check("direction", s.direction);
    check("distance", s.distance);
    check("count", s.count);
    check("landmark", s.landmark);
    if (!s.termination_right) lost.push_back("termination");
    if (!lost.empty()) r.misses[e.id] = std::move(lost);
  }
  return r;
}

json ToJson(const ParserGoldReport& r) {
  json styles = json::object();
  for (const auto& [style, s] : r.by_style) styles[style] = ScoreJson(s);
  json misses = json::object();
  for (const auto& [id, lost] : r.misses) misses[id] = lost;
  return {{"gold", {{"version", r.gold_version}, {"sha", r.gold_sha}}},
          {"judge_version", r.judge_version},
          {"styles", styles},
          {"overall", ScoreJson(r.overall)},
          {"misses", misses},
          {"rule",
           "the judge's parser against hand-annotated instructions "
           "(metrics/parser_gold.h): directions and distances/counts "
           "matched in order, landmarks by word overlap and class, "
           "termination by stop presence and the target's side; F1 "
           "micro-averaged per style"},
          {"target",
           "direction F1 >= 0.95; distance/count F1 >= 0.9; landmark span + "
           "class F1 >= 0.85; termination accuracy >= 0.95"}};
}

}  // namespace gist::metrics
