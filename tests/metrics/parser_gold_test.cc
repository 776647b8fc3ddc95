// The V3 gold set and its scorer (metrics/parser_gold.h): the shipped file's
// size and styles, the loader's strictness, the matching arithmetic on
// hand-made parses, and the whole set scored with the shipped judge config.
#include "gist/metrics/parser_gold.h"

#include <gtest/gtest.h>

#include <map>

#include "common/truth_world.h"

namespace gist::metrics {
namespace {

using nlohmann::json;

// A valid one-entry gold file to break one field at a time.
json MinimalGold() {
  return json::parse(R"({
    "format_version": 1, "version": "parser_gold_test", "about": "",
    "styles": {"free": "free prose"},
    "entries": [{
      "id": "f-1", "style": "free", "target": "Tata Salt",
      "text": "Hang a left at the pickles, walk 10 m, the Tata Salt is on your right.",
      "directions": ["left"], "distances": ["10 m"], "counts": [],
      "landmarks": [{"span": "pickles", "class": "map_category"},
                    {"span": "Tata Salt", "class": "target", "side": "right"}],
      "stop": true, "stop_side": "right"}]})");
}

std::string ErrorOf(const json& j) {
  auto r = ParserGold::FromJson(j, "gold.json");
  return r ? std::string() : r.error().message;
}

TEST(ParserGold, TheShippedSetHasFourStylesOfAtLeastThirty) {
  auto gold = ParserGold::Load(ParserGold::DefaultPath());
  ASSERT_TRUE(gold) << gold.error().message;
  EXPECT_EQ(gold->version, "parser_gold_v1");
  EXPECT_NE(ParserGold::DefaultPath().filename().string().find(gold->version),
            std::string::npos)
      << "the file is named after its version";
  EXPECT_EQ(gold->sha.size(), 16u);
  EXPECT_GE(gold->entries.size(), 120u);
  std::map<std::string, int> per_style;
  for (const GoldInstruction& e : gold->entries) ++per_style[e.style];
  for (const char* style : {"gist", "navcomposer", "naive", "free"}) {
    EXPECT_TRUE(gold->styles.count(style)) << style;
    EXPECT_GE(per_style[style], 30) << style;
  }
  // The gold names landmarks the judge's vocabulary cannot know too.
  int unknown = 0, visual = 0;
  for (const GoldInstruction& e : gold->entries)
    for (const auto& m : e.landmarks) {
      unknown += m.cls == MentionClass::kUnknown;
      visual += m.cls == MentionClass::kVisual;
    }
  EXPECT_GT(unknown, 0);
  EXPECT_GT(visual, 0);
}

// FNV-1a 64 of the gold file's bytes per released version: the gold is a
// measurement's reference, so an edit (after seeing what the parser does)
// comes with a new version, parser_gold_vN.json, and a new row here.
const std::map<std::string, std::string> kGoldHashes = {
    {"parser_gold_v1", "12e2c013bc28c1e1"},
};

TEST(ParserGold, TheShippedFilesHashBelongsToItsVersion) {
  auto gold = ParserGold::Load(ParserGold::DefaultPath());
  ASSERT_TRUE(gold) << gold.error().message;
  auto it = kGoldHashes.find(gold->version);
  ASSERT_NE(it, kGoldHashes.end()) << "a new gold version " << gold->version
                                   << ": add its row, sha = " << gold->sha;
  EXPECT_EQ(gold->sha, it->second)
      << ParserGold::DefaultPath() << " changed without a version bump; its "
      << "sha is now " << gold->sha;
}

TEST(ParserGold, TheMinimalFileLoads) {
  auto gold = ParserGold::FromJson(MinimalGold(), "gold.json");
  ASSERT_TRUE(gold) << gold.error().message;
  ASSERT_EQ(gold->entries.size(), 1u);
  const GoldInstruction& e = gold->entries[0];
  EXPECT_EQ(e.directions[0].dir, "left");
  EXPECT_EQ(e.distances[0].value, 10.0);
  EXPECT_EQ(e.landmarks[1].cls, MentionClass::kTarget);
  EXPECT_EQ(e.stop_side, "right");
}

TEST(ParserGold, BadEntriesAreErrorsNamingTheFileTheEntryAndTheField) {
  struct Case {
    const char* what;
    json (*edit)(json);
    const char* expect;  // a substring of the message
  };
  const Case cases[] = {
      {"unknown key",
       [](json j) {
         j["entries"][0]["note"] = "x";
         return j;
       },
       "gold.json.entries[0] (f-1).note: unknown key"},
      {"missing key",
       [](json j) {
         j["entries"][0].erase("counts");
         return j;
       },
       "gold.json.entries[0] (f-1).counts: required key is missing"},
      {"span not in the text",
       [](json j) {
         j["entries"][0]["landmarks"][0]["span"] = "pikles";
         return j;
       },
       "(f-1).landmarks[0].span: \"pikles\" is not in the text"},
      {"unknown class",
       [](json j) {
         j["entries"][0]["landmarks"][0]["class"] = "category";
         return j;
       },
       "(f-1).landmarks[0].class = \"category\": not a mention class"},
      {"bad side",
       [](json j) {
         j["entries"][0]["landmarks"][1]["side"] = "west";
         return j;
       },
       "(f-1).landmarks[1].side = \"west\""},
      {"bad direction",
       [](json j) {
         j["entries"][0]["directions"][0] = "slight north";
         return j;
       },
       "(f-1).directions[0] = \"slight north\""},
      {"bad distance unit",
       [](json j) {
         j["entries"][0]["distances"][0] = "10 metres";
         return j;
       },
       "(f-1).distances[0] = \"10 metres\""},
      {"zero count",
       [](json j) {
         j["entries"][0]["counts"] = {0};
         return j;
       },
       "(f-1).counts[0] = 0: must be an integer >= 1"},
      {"fractional count",
       [](json j) {
         j["entries"][0]["counts"] = {1.5};
         return j;
       },
       "(f-1).counts[0] = 1.5: must be an integer >= 1"},
      {"a side without a stop",
       [](json j) {
         j["entries"][0]["stop"] = false;
         return j;
       },
       "(f-1).stop_side = \"right\": a side without a stop"},
      {"undeclared style",
       [](json j) {
         j["entries"][0]["style"] = "poetry";
         return j;
       },
       "(f-1).style = \"poetry\": not one of the file's styles"},
      {"repeated id",
       [](json j) {
         j["entries"].push_back(j["entries"][0]);
         return j;
       },
       "gold.json.entries[1] (f-1).id: \"f-1\" is repeated"},
      {"empty text",
       [](json j) {
         j["entries"][0]["text"] = "";
         j["entries"][0]["landmarks"] = json::array();
         return j;
       },
       "(f-1).text: must not be empty"},
      {"unknown format",
       [](json j) {
         j["format_version"] = 2;
         return j;
       },
       "gold.json.format_version = 2"},
  };
  for (const Case& c : cases) {
    const std::string msg = ErrorOf(c.edit(MinimalGold()));
    EXPECT_NE(msg.find(c.expect), std::string::npos)
        << c.what << ": got \"" << msg << "\"";
  }
}

TEST(ParserGold, AMissingFileIsAnErrorNamingIt) {
  auto r = ParserGold::Load("/nonexistent/parser_gold_v9.json");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("parser_gold_v9.json"), std::string::npos);
}

Step MakeStep(StepKind k, std::string dir = "", double magnitude_deg = 0.0) {
  Step s;
  s.kind = k;
  s.dir = std::move(dir);
  s.magnitude_deg = magnitude_deg;
  return s;
}

Mention MakeMention(std::string phrase, MentionClass c, std::string side = "") {
  Mention m;
  m.phrase = std::move(phrase);
  m.cls = c;
  m.side = std::move(side);
  return m;
}

TEST(ScoreParse, DirectionsAreMatchedInOrderWithTheirMagnitude) {
  GoldInstruction g;
  g.directions = {{"straight", ""}, {"left", ""}, {"right", "slight"}};
  ParsedInstruction ir;
  // The parse misses "straight", reads the slight right as a plain one and
  // adds a spurious right at the end: only "left" matches.
  ir.steps = {MakeStep(StepKind::kTurn, "left"),
              MakeStep(StepKind::kTurn, "right"),
              MakeStep(StepKind::kTurn, "right")};
  const ParserGoldScore s = ScoreParse(ir, g);
  EXPECT_EQ(s.direction.tp, 1);
  EXPECT_EQ(s.direction.gold, 3);
  EXPECT_EQ(s.direction.parsed, 3);
  EXPECT_NEAR(*s.direction.F1(), 2.0 / 6.0, 1e-12);
  // With the magnitude (45° = slight) the order gives left, slight right.
  ir.steps[1].magnitude_deg = 45.0;
  EXPECT_EQ(ScoreParse(ir, g).direction.tp, 2);
  // Out of order items do not both count: [right(slight), left] vs
  // gold [left, right(slight)] is one match.
  GoldInstruction g2;
  g2.directions = {{"left", ""}, {"right", "slight"}};
  ParsedInstruction swapped;
  swapped.steps = {MakeStep(StepKind::kTurn, "right", 45.0),
                   MakeStep(StepKind::kTurn, "left")};
  EXPECT_EQ(ScoreParse(swapped, g2).direction.tp, 1);
  // A walk's heading is a direction; a stop's is not read.
  ParsedInstruction walk;
  walk.steps = {MakeStep(StepKind::kMove, "north-east"),
                MakeStep(StepKind::kStop)};
  GoldInstruction g3;
  g3.directions = {{"northeast", ""}};
  const ParserGoldScore s3 = ScoreParse(walk, g3);
  EXPECT_EQ(s3.direction.tp, 1);
  EXPECT_EQ(s3.direction.parsed, 1);
}

TEST(ScoreParse, DistancesMatchWithinTenPercentAndInTheirUnitKind) {
  GoldInstruction g;
  g.distances = {{false, 10.0}, {false, 12.0}, {true, 4.0}};
  g.counts = {2, 1};
  ParsedInstruction ir;
  Step a = MakeStep(StepKind::kMove);
  a.distance_m = 10.9;  // within 10 % of 10 m
  a.distance_unit = DistanceUnit::kMetric;
  Step b = MakeStep(StepKind::kMove);
  b.distance_m = 13.5;  // 12.5 % off 12 m: a miss
  b.distance_unit = DistanceUnit::kMetric;
  Step c = MakeStep(StepKind::kMove);
  c.distance_m = 4.0;  // 4 metres, but the gold says 4 steps: a miss
  c.distance_unit = DistanceUnit::kMetric;
  c.distance_count = 4.0;
  Step t = MakeStep(StepKind::kTurn, "left");
  t.ordinal = 2;
  ir.steps = {a, b, c, t};
  ParserGoldScore s = ScoreParse(ir, g);
  EXPECT_EQ(s.distance.tp, 1);
  EXPECT_EQ(s.distance.gold, 3);
  EXPECT_EQ(s.distance.parsed, 3);
  EXPECT_EQ(s.count.tp, 1);
  EXPECT_EQ(s.count.gold, 2);
  EXPECT_EQ(s.count.parsed, 1);
  const MatchCounts dc = s.DistanceCount();
  EXPECT_EQ(dc.tp, 2);
  EXPECT_NEAR(*dc.F1(), 4.0 / 9.0, 1e-12);
  // Steps compare by their count, not by metres at the step length.
  ir.steps[2].distance_unit = DistanceUnit::kSteps;
  ir.steps[2].distance_m = 3.0;
  EXPECT_EQ(ScoreParse(ir, g).distance.tp, 2);
}

TEST(ScoreParse, LandmarksNeedOverlappingWordsAndTheSameClass) {
  GoldInstruction g;
  g.landmarks = {
      {"Lentils, beans & pulses section", MentionClass::kMapCategory, ""},
      {"Dairy section", MentionClass::kMapCategory, ""},
      {"red crates", MentionClass::kTransient, "left"},
      {"pet food", MentionClass::kUnknown, ""}};
  Step s = MakeStep(StepKind::kMove);
  s.landmarks = {
      MakeMention("lentils beans and pulses", MentionClass::kMapCategory),
      MakeMention("section", MentionClass::kStructGeneric),  // extra: FP
      // Right words, wrong class: counts for the span only.
      MakeMention("dairy section", MentionClass::kStructDistinctive),
      MakeMention("crates", MentionClass::kTransient, "right")};
  ParsedInstruction ir;
  ir.steps = {s};
  const ParserGoldScore sc = ScoreParse(ir, g);
  EXPECT_EQ(sc.landmark.tp, 2);  // lentils..., crates
  EXPECT_EQ(sc.landmark.gold, 4);
  EXPECT_EQ(sc.landmark.parsed, 4);
  EXPECT_NEAR(*sc.landmark.F1(), 0.5, 1e-12);
  // "section" overlaps the lentils span and the dairy one, but the matching
  // is one-to-one: 3 spans of 4 (lentils, dairy, crates).
  EXPECT_EQ(sc.landmark_span.tp, 3);
  // The crates are matched, on the wrong side.
  EXPECT_EQ(sc.sides_checked, 1);
  EXPECT_EQ(sc.sides_right, 0);
}

TEST(ScoreParse, TerminationNeedsTheStopAndTheTargetsSide) {
  GoldInstruction g;
  g.stop = true;
  g.stop_side = "left";
  ParsedInstruction none;
  none.steps = {MakeStep(StepKind::kMove, "straight")};
  ParserGoldScore s = ScoreParse(none, g);
  EXPECT_EQ(s.termination_right, 0);
  EXPECT_EQ(s.stop_presence_right, 0);
  ParsedInstruction wrong_side;
  Step stop = MakeStep(StepKind::kStop);
  stop.target_side = "right";
  wrong_side.steps = {stop};
  s = ScoreParse(wrong_side, g);
  EXPECT_EQ(s.termination_right, 0);
  EXPECT_EQ(s.stop_presence_right, 1);
  // The last stop step is the one read ("Stop. The X is on your left.").
  Step first = MakeStep(StepKind::kStop);
  Step last = MakeStep(StepKind::kStop);
  last.target_side = "left";
  ParsedInstruction two;
  two.steps = {first, last};
  EXPECT_EQ(ScoreParse(two, g).termination_right, 1);
  // No stop in the gold: right only when the parse has none either.
  GoldInstruction open;
  EXPECT_EQ(ScoreParse(none, open).termination_right, 1);
  EXPECT_EQ(ScoreParse(two, open).termination_right, 0);
}

TEST(ScoreParse, TheRealParserOnATemplateSentence) {
  // One GIST-template instruction through ParseInstruction: every measure is
  // read from the IR as the header defines.
  GoldInstruction g;
  g.target = "Swad Blackeye Peas";
  g.text =
      "Walk straight ahead for about 10 meters, passing the Pickles on your "
      "left, then turn left. Walk a few steps. Then stop. The Swad Blackeye "
      "Peas is on your left.";
  g.directions = {{"straight", ""}, {"left", ""}};
  g.distances = {{false, 10.0}, {true, 3.0}};
  g.landmarks = {{"Pickles", MentionClass::kMapCategory, "left"},
                 {"Swad Blackeye Peas", MentionClass::kTarget, "left"}};
  g.stop = true;
  g.stop_side = "left";
  const ParserGoldScore s = ScoreParse(
      ParseInstruction(g.text, test_support::ShippedJudgeConfig(), g.target),
      g);
  EXPECT_EQ(s.direction.tp, 2);
  EXPECT_EQ(s.distance.tp, 2);
  EXPECT_EQ(s.landmark.tp, 2);
  EXPECT_EQ(s.sides_right, 2);
  EXPECT_EQ(s.termination_right, 1);
}

TEST(ScoreParserGold, TheWholeSetIsScoredPerStyleAndDeterministically) {
  auto gold = ParserGold::Load(ParserGold::DefaultPath());
  ASSERT_TRUE(gold) << gold.error().message;
  const ParserGoldReport r =
      ScoreParserGold(*gold, test_support::ShippedJudgeConfig());
  EXPECT_EQ(r.overall.instructions, static_cast<int>(gold->entries.size()));
  int sum = 0;
  for (const auto& [style, s] : r.by_style) {
    EXPECT_GE(s.instructions, 30) << style;
    sum += s.instructions;
    for (const MatchCounts* m :
         {&s.direction, &s.distance, &s.count, &s.landmark}) {
      EXPECT_LE(m->tp, m->gold) << style;
      EXPECT_LE(m->tp, m->parsed) << style;
    }
  }
  EXPECT_EQ(sum, r.overall.instructions);
  EXPECT_EQ(r.by_style.size(), gold->styles.size());
  const json j = ToJson(r);
  EXPECT_EQ(j["gold"]["version"], "parser_gold_v1");
  EXPECT_EQ(j["gold"]["sha"], gold->sha);
  for (const char* style : {"gist", "navcomposer", "naive", "free"}) {
    ASSERT_TRUE(j["styles"].contains(style)) << style;
    EXPECT_EQ(j["styles"][style]["direction"]["target"], 0.95);
    EXPECT_EQ(j["styles"][style]["distance_count"]["target"], 0.9);
    EXPECT_EQ(j["styles"][style]["landmark"]["target"], 0.85);
    EXPECT_EQ(j["styles"][style]["termination"]["target"], 0.95);
  }
  EXPECT_EQ(
      ToJson(ScoreParserGold(*gold, test_support::ShippedJudgeConfig())).dump(),
      j.dump());
}

}  // namespace
}  // namespace gist::metrics
