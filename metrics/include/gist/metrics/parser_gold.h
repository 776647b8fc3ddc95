// The research note's V3 check (instruction-evaluation.md §6, "parser
// accuracy"): the judge's parser (ParseInstruction) measured against a gold
// set of route instructions annotated by hand, per style. The gold file
// (metrics/data/parser_gold_v1.json; its "about" holds the annotation
// rules) says what each text means, whatever the parser knows:
//
//   GIST_ASSIGN_OR_RETURN(ParserGold gold,
//                         ParserGold::Load(ParserGold::DefaultPath()));
//   ParserGoldReport r = ScoreParserGold(gold, judge_config);
//   r.by_style["free"].direction.F1();   // micro-averaged over the style
//   nlohmann::json v3 = ToJson(r);       // metrics.json judge_validity.v3
//
// The four measures, each micro-averaged over a style's instructions (true
// positives, gold and parsed items summed, then F1 = 2·tp / (gold + parsed),
// precision = tp / parsed, recall = tp / gold):
//
//   direction       the ordered directions of the steps. Parsed: each turn
//                   step's dir with its magnitude class (magnitude_deg 0 →
//                   normal, < 90° → slight, > 90° → sharp), and each walk
//                   step's dir when it has one ("straight", a compass word,
//                   "store"; hyphens dropped, "north-east" = "northeast").
//                   Matched in order: tp is the length of the
//                   longest common subsequence of the two lists, items equal
//                   when dir and magnitude class are.
//   distance/count  the stated distances and counts, each list matched in
//                   order as above and the two summed. A distance matches
//                   when both are steps and the counts are within 10 % of
//                   the gold count, or both are lengths (m, ft, yd; feet and
//                   yards converted at 0.3048 and 0.9144 m) within 10 % of
//                   the gold metres. Parsed distances are the steps'
//                   distance_m (distance_count when the unit is steps);
//                   parsed counts are the steps' ordinals. A count matches
//                   an equal number.
//   landmark        the mentions, span and class: a gold and a parsed
//                   mention match when their words overlap (lower-cased
//                   letters and digits, "the", "a", "an", "of", "and",
//                   "your", "this", "that", "s" left out) and their class is
//                   the same; tp is a maximum one-to-one matching, not an
//                   ordered one (the IR keeps no offsets and moves the
//                   target's mention to the clause's stop step). Reported
//                   beside it: the same F1 with the class ignored (span
//                   only), and the share of matched mentions with a gold side
//                   whose parsed side is the same.
//   termination     per instruction, right when the parse has a stop step
//                   exactly when the gold has a stop and, if so, the last
//                   stop step's target_side (what the judge reads) equals
//                   the gold stop_side ("" when the text states none).
//                   Presence alone is reported beside it.
//
// Targets (note §6, V3): direction F1 ≥ 0.95, distance/count F1 ≥ 0.9,
// landmark span + class F1 ≥ 0.85, termination accuracy ≥ 0.95. The figures
// are a measurement of the frozen parser: nothing here tunes it.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/metrics/instruction_judge.h"

namespace gist::metrics {

// One hand-annotated instruction (an entry of the gold file).
struct GoldInstruction {
  std::string id, style, target, text;
  struct Direction {
    std::string dir;        // "left", "right", "around", "straight", a
                            // compass word or "store"
    std::string magnitude;  // "slight", "sharp" or "" (a plain turn)
  };
  std::vector<Direction> directions;
  struct Distance {
    bool steps = false;  // counted in steps, else a length
    double value = 0.0;  // steps, or metres
  };
  std::vector<Distance> distances;
  std::vector<int> counts;
  struct Landmark {
    std::string span;  // as written in the text
    MentionClass cls = MentionClass::kUnknown;
    std::string side;  // "left", "right", "ahead", "behind" or ""
  };
  std::vector<Landmark> landmarks;
  bool stop = false;
  std::string stop_side;  // as Landmark::side; "" when !stop
};

struct ParserGold {
  // "parser_gold_v1"; the file is named after it, and an edit to the file
  // bumps it (tests/metrics/parser_gold_test.cc holds each version's sha).
  std::string version;
  std::string sha;  // FNV-1a 64 of the file's bytes, hex
  // Style name → its description.
  std::map<std::string, std::string> styles;
  std::vector<GoldInstruction> entries;

  // Strict: an unknown or missing key, a style not declared, a repeated id,
  // a direction, distance, class or side not in the vocabulary above, a
  // span that is not in its text, or a stop_side without a stop is an error
  // naming the source and the entry ("parser_gold_v1.json.entries[3]
  // (gist-04).landmarks[1].span: \"Pikles\" is not in the text").
  static Result<ParserGold> FromJson(const nlohmann::json& j,
                                     const std::string& source);
  static Result<ParserGold> Load(const std::filesystem::path& path);
  // Beside the judge's config: JudgeConfig::DefaultPath()'s folder /
  // parser_gold_v1.json.
  static std::filesystem::path DefaultPath();
};

// Items matched, in the gold and in the parse.
struct MatchCounts {
  int tp = 0, gold = 0, parsed = 0;
  // null when there is nothing to score (gold + parsed = 0, or a zero
  // denominator).
  std::optional<double> F1() const;
  std::optional<double> Precision() const;
  std::optional<double> Recall() const;
  MatchCounts& operator+=(const MatchCounts& o);
};

// The measures above for one instruction or summed over many.
struct ParserGoldScore {
  int instructions = 0;
  MatchCounts direction, distance, count, landmark, landmark_span;
  int sides_checked = 0, sides_right = 0;  // matched mentions with a side
  int termination_right = 0, stop_presence_right = 0;
  MatchCounts DistanceCount() const;  // distance + count
  std::optional<double> TerminationAccuracy() const;
  ParserGoldScore& operator+=(const ParserGoldScore& o);
};

// One parse against its gold (the arithmetic of the file comment).
ParserGoldScore ScoreParse(const ParsedInstruction& ir,
                           const GoldInstruction& gold);

struct ParserGoldReport {
  std::string gold_version, gold_sha, judge_version;
  std::map<std::string, ParserGoldScore> by_style;
  ParserGoldScore overall;
  // Per imperfect instruction, the measures it lost points on
  // ("direction", "distance", "count", "landmark", "termination").
  std::map<std::string, std::vector<std::string>> misses;
};

// Parses every entry with `config` (the entry's target as the target name)
// and scores it. Deterministic.
ParserGoldReport ScoreParserGold(const ParserGold& gold,
                                 const JudgeConfig& config);

// Per style and overall: each measure's F1 (or accuracy) with its precision,
// recall and counts beside the note's target and whether it is met; the gold
// file's version and sha, the judge's version; the misses.
nlohmann::json ToJson(const ParserGoldReport& r);

}  // namespace gist::metrics
