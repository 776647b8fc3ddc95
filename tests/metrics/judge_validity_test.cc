#include "gist/metrics/judge_validity.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/truth_world.h"

namespace gist::metrics {
namespace {

// What an instruction says, as the judge's parser reads it: the turns in
// order, the stated distances, the landmarks with their sides, the end.
struct RewriteContent {
  std::vector<std::string> turns;
  std::vector<double> distances;
  std::vector<std::string> marks;
  std::string target_side;
  bool stop = false;
};

RewriteContent ReadContent(const std::string& text, const JudgeConfig& cfg) {
  const ParsedInstruction ir =
      ParseInstruction(text, cfg, "Aachi Biryani Masala");
  RewriteContent c;
  for (const Step& s : ir.steps) {
    if (s.kind == StepKind::kTurn) c.turns.push_back(s.dir);
    if (s.distance_m) c.distances.push_back(*s.distance_m);
    for (const Mention& m : s.landmarks)
      if (m.cls == MentionClass::kMapCategory)  // the grounded landmarks
        c.marks.push_back(m.category + m.zone + "/" + m.side);
    if (s.kind == StepKind::kStop) {
      c.stop = true;
      if (!s.target_side.empty()) c.target_side = s.target_side;
    }
  }
  return c;
}

TEST(RewriteGistStyles, KeepsEveryTurnDistanceLandmarkAndTheEnd) {
  // GIST's template forms (gist_core/src/instructions/instructions.cc),
  // both endings.
  for (const std::string& gist :
       {std::string("Turn left and walk for about 3 meters, passing the "
                    "Beans & whole pulses on your left, then turn right. "
                    "Walk for about 12 meters, passing the Pickles on your "
                    "left and the Tea on your right, then turn left. Walk a "
                    "few steps. Then stop. The Aachi Biryani Masala is on "
                    "your right, in the Spices & masalas section."),
        std::string("Walk straight ahead for about 2.5 meters, passing the "
                    "Masala mixes on your right, then turn right. Walk for "
                    "about 1 meter. Then stop. The Aachi Biryani Masala "
                    "should be in the Spices & masalas section, on your "
                    "left.")}) {
    const RewriteContent want =
        ReadContent(gist, test_support::ShippedJudgeConfig());
    const std::vector<StyleRewrite> rw = RewriteGistStyles(gist);
    ASSERT_EQ(rw.size(), 2u);
    for (const StyleRewrite& r : rw) {
      EXPECT_EQ(r.rewritten, r.sentences) << r.style << ": " << r.text;
      EXPECT_NE(r.text, gist);
      const RewriteContent got =
          ReadContent(r.text, test_support::ShippedJudgeConfig());
      EXPECT_EQ(got.turns, want.turns) << r.style << ": " << r.text;
      EXPECT_EQ(got.distances, want.distances) << r.style << ": " << r.text;
      EXPECT_EQ(got.marks, want.marks) << r.style << ": " << r.text;
      EXPECT_EQ(got.target_side, want.target_side) << r.style << ": " << r.text;
      EXPECT_TRUE(got.stop) << r.style << ": " << r.text;
    }
  }
}

TEST(RewriteGistStyles, LeavesOtherSentencesAsTheyAre) {
  const auto rw = RewriteGistStyles("Head north for 9 meters. Then stop.");
  ASSERT_EQ(rw.size(), 2u);
  EXPECT_EQ(rw[0].rewritten, 0);
  EXPECT_EQ(rw[0].text, "Head north for 9 meters. Then stop.");
}

TEST(MakeValiditySet, EditsChangeOneThingAndMustFailTextsScoreLow) {
  const test_support::TruthWorld w(1);
  const scenes::Scenario* sc = nullptr;
  TruthRoute r;
  for (const auto& s : w.store.scene.scenarios) {
    r = w.RouteOf(s);
    if (r.decision_points >= 1) {
      sc = &s;
      break;
    }
  }
  ASSERT_NE(sc, nullptr);
  const ValiditySet v =
      MakeValiditySet(r, w.truth, w.config, sc->target, "Walk 2 meters.");
  std::vector<std::string> names;
  for (const ValidityCase& c : v.v1) {
    names.push_back(c.name);
    EXPECT_NE(c.text, v.reference) << c.name;
    EXPECT_FALSE(c.targets.empty()) << c.name;
  }
  for (const char* n : {"flip_turn", "drop_turn", "cardinal_turns", "no_stop"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // The reference states every turn of the route; the flipped one the other
  // side at the first.
  const RewriteContent want = ReadContent(v.reference, w.config);
  int turns = 0;
  for (const auto& seg : r.segments) turns += !seg.turn.empty();
  EXPECT_EQ(static_cast<int>(want.turns.size()), turns) << v.reference;
  const JudgeScores ref_scores =
      Judge(ParseInstruction(v.reference, w.config, sc->target),
            r,
            w.truth,
            w.config);
  for (const ValidityCase& c : v.v4) {
    const JudgeScores j = Judge(
        ParseInstruction(c.text, w.config, sc->target), r, w.truth, w.config);
    EXPECT_LT(j.avg, ref_scores.avg) << c.name << ": " << j.rationale;
  }
  EXPECT_EQ(MakeValiditySet(r, w.truth, w.config, sc->target, "").reference,
            v.reference);
}

}  // namespace
}  // namespace gist::metrics
