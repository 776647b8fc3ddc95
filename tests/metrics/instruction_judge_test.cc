// Judge validity (research note §6, V1/V4): one-fault edits of a correct,
// hand-style instruction each lower the criterion they target; an
// instruction for another route and keyword stuffing score low.
#include "gist/metrics/instruction_judge.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>

#include "common/truth_world.h"
#include "gist/common/strings.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

struct World : test_support::TruthWorld {
  using TruthWorld::TruthWorld;
  const scenes::Scenario* Find(const std::string& id) const {
    for (const auto& s : store.scene.scenarios)
      if (s.id == id) return &s;
    return nullptr;
  }
  // A category that really is within 2 m of the segment's midpoint, with the
  // side it is on ("" when none).
  std::pair<std::string, std::string> Landmark(
      const TruthRoute::Segment& seg) const {
    const Eigen::Vector2d mid = 0.5 * (seg.start_m + seg.end_m);
    const Eigen::Vector2d u = (seg.end_m - seg.start_m).normalized();
    for (const auto& p : truth.placements) {
      if ((p.position_m - mid).norm() > 2.0) continue;
      // The judge's own first phrase for it (the catalogue's name).
      auto c = config.category_phrases.find(p.category);
      if (c == config.category_phrases.end() || c->second.empty()) continue;
      const Eigen::Vector2d d = p.position_m - mid;
      const double cross = u.x() * d.y() - u.y() * d.x();
      return {c->second.front(), cross > 0 ? "left" : "right"};
    }
    return {"", ""};
  }
  // A correct instruction in a style other than GIST's template.
  std::string Reference(const TruthRoute& r,
                        const std::string& target,
                        int flip = -1,
                        bool with_end = true,
                        bool cart = false) const {
    std::string t;
    for (size_t k = 0; k < r.segments.size(); ++k) {
      const auto& s = r.segments[k];
      if (!s.turn.empty()) {
        std::string side = s.turn;
        if (static_cast<int>(k) == flip)
          side = side == "left" ? "right" : "left";
        t += "Make a " + side + ". ";
      }
      t += StrFormat("Go forward %d meters",
                     static_cast<int>(std::lround(s.length_m)));
      auto [cat, side] = Landmark(s);
      if (!cat.empty())
        t += cart ? ", you'll pass a shopping cart on your " + side
                  : ", you'll pass the " + cat + " on your " + side;
      t += ". ";
    }
    if (with_end)
      t += "Stop: the " + target + " will be on your " + r.goal_side + ".";
    return t;
  }
  JudgeScores Score(const std::string& text,
                    const TruthRoute& r,
                    const std::string& target) const {
    return Judge(ParseInstruction(text, config, target), r, truth, config);
  }
};

World& W() {
  static World* w = new World();
  return *w;
}

// Another store of the preset (research note §6: the judge is checked on a
// map it was not developed on).
World& HeldOut() {
  static World* w = new World(2);
  return *w;
}

// A rule-based rewriter (research note §6, V2 (b)): other verbs for the same
// actions, numbers as words, "metres", a participle for "you'll pass", and
// another stop sentence. Content is unchanged.
std::string Paraphrase(std::string t, bool number_words) {
  auto replace_all = [&t](const std::string& from, const std::string& to) {
    for (size_t at = t.find(from); at != std::string::npos;
         at = t.find(from, at + to.size()))
      t.replace(at, from.size(), to);
  };
  replace_all("Make a left. ", "Turn left. ");
  replace_all("Make a right. ", "Take a right. ");
  replace_all(", you'll pass the ", ", passing the ");
  replace_all("Stop: the ", "You have arrived: the ");
  replace_all(" will be on your ", " is on your ");
  static const char* kWords[] = {"zero",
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
  std::string out;
  const std::string go = "Go forward ";
  size_t at = 0;
  for (size_t hit; (hit = t.find(go, at)) != std::string::npos;) {
    out += t.substr(at, hit - at);
    size_t end = hit + go.size();
    int n = 0;
    while (end < t.size() && std::isdigit(static_cast<unsigned char>(t[end])))
      n = 10 * n + (t[end++] - '0');
    const std::string unit = " meters";
    if (t.compare(end, unit.size(), unit) == 0) end += unit.size();
    out += "Walk ";
    out += number_words && n <= 12 ? std::string(kWords[n]) : std::to_string(n);
    out += " metres";
    at = end;
  }
  return out + t.substr(at);
}

// A scenario with at least one decision point and a landmark.
const scenes::Scenario& TurnScenario() {
  for (const auto& s : W().store.scene.scenarios) {
    const TruthRoute r = W().RouteOf(s);
    bool lm = false;
    for (const auto& seg : r.segments)
      lm = lm || !W().Landmark(seg).first.empty();
    if (r.decision_points >= 1 && lm && r.goal_side != "ahead") return s;
  }
  ADD_FAILURE() << "no scenario with a turn and a landmark";
  return W().store.scene.scenarios.front();
}

TEST(JudgeConfig, LoadsTheVersionedFileAndRejectsBrokenOnes) {
  EXPECT_EQ(W().config.version, "judge_v2");
  EXPECT_DOUBLE_EQ(W().config.turn_threshold_deg, 30.0);
  EXPECT_DOUBLE_EQ(W().config.min_segment_length_m, 0.5);
  EXPECT_EQ(W().config.sha.size(), 16u);
  auto j = nlohmann::json::object({{"format_version", 1}});
  auto bad = JudgeConfig::FromJson(j, "cfg.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("cfg.json"), std::string::npos);
  EXPECT_FALSE(JudgeConfig::Load("/nonexistent/judge.json"));
}

TEST(ParseInstruction, StepsDirectionsDistancesLandmarksAndTheEnd) {
  const ParsedInstruction ir = ParseInstruction(
      "Walk straight ahead for about 11 meters, passing the Pickles on your "
      "right, then turn left into the first aisle. Walk 4 steps. Then stop. "
      "The Swad Blackeye Peas is on your left.",
      W().config,
      "Swad Blackeye Peas");
  ASSERT_GE(ir.steps.size(), 4u);
  EXPECT_EQ(ir.steps[0].kind, StepKind::kMove);
  EXPECT_EQ(ir.steps[0].frame, DirFrame::kEgo);
  ASSERT_TRUE(ir.steps[0].distance_m);
  EXPECT_DOUBLE_EQ(*ir.steps[0].distance_m, 11.0);
  ASSERT_EQ(ir.steps[0].landmarks.size(), 1u);
  EXPECT_EQ(ir.steps[0].landmarks[0].cls, MentionClass::kMapCategory);
  EXPECT_EQ(ir.steps[0].landmarks[0].category, "pickles");
  EXPECT_EQ(ir.steps[0].landmarks[0].side, "right");
  EXPECT_EQ(ir.steps[1].kind, StepKind::kTurn);
  EXPECT_EQ(ir.steps[1].dir, "left");
  EXPECT_EQ(ir.steps[1].ordinal, 1);
  ASSERT_TRUE(ir.steps[2].distance_m);
  EXPECT_DOUBLE_EQ(*ir.steps[2].distance_m, 4 * 0.75);
  EXPECT_EQ(ir.steps[2].distance_unit, DistanceUnit::kSteps);
  EXPECT_DOUBLE_EQ(ir.steps[2].distance_count, 4.0);
  EXPECT_EQ(ir.steps[0].distance_unit, DistanceUnit::kMetric);
  EXPECT_EQ(ir.steps.back().kind, StepKind::kStop);
  EXPECT_TRUE(ir.steps.back().names_target);
  EXPECT_EQ(ir.steps.back().target_side, "left");
  EXPECT_EQ(ir.n_allo, 0);
  const ParsedInstruction n = ParseInstruction(
      "Head northeast for about five meters past the red crates over there.",
      W().config,
      "X");
  EXPECT_EQ(n.n_allo, 1);
  EXPECT_EQ(n.steps[0].frame, DirFrame::kAllo);
  EXPECT_DOUBLE_EQ(*n.steps[0].distance_m, 5.0);
  EXPECT_EQ(n.n_colour, 1);
  EXPECT_GE(n.n_deixis, 1);
  EXPECT_EQ(n.steps[0].landmarks[0].cls, MentionClass::kTransient);
}

TEST(Judge, ACorrectInstructionScoresHighWithARationale) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const JudgeScores j = W().Score(W().Reference(r, s.target), r, s.target);
  EXPECT_GE(j.ego.score, 4) << j.rationale;
  EXPECT_GE(j.safety.score, 4) << j.rationale;
  EXPECT_GE(j.landmark.score, 3) << j.rationale;
  EXPECT_GE(j.avg, 3.8) << j.rationale;
  EXPECT_NE(j.rationale.find("EC="), std::string::npos);
  EXPECT_NE(j.rationale.find("turn_recall_u"), std::string::npos);
}

TEST(Judge, FlippingOneTurnLowersEgoAndSafety) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  int dp = -1;
  for (size_t k = 0; k < r.segments.size() && dp < 0; ++k)
    if (r.segments[k].turn == "left" || r.segments[k].turn == "right")
      dp = static_cast<int>(k);
  ASSERT_GE(dp, 0);
  const JudgeScores good = W().Score(W().Reference(r, s.target), r, s.target);
  const JudgeScores bad =
      W().Score(W().Reference(r, s.target, dp), r, s.target);
  EXPECT_LE(bad.ego.score, good.ego.score - 1) << bad.rationale;
  EXPECT_LE(bad.safety.score, 2) << bad.rationale;
}

TEST(Judge, DroppingTheEndLowersSafety) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const JudgeScores good = W().Score(W().Reference(r, s.target), r, s.target);
  const JudgeScores bad =
      W().Score(W().Reference(r, s.target, -1, false), r, s.target);
  EXPECT_LE(bad.safety.score, good.safety.score - 1) << bad.rationale;
  EXPECT_LE(bad.safety.score, 2);
}

TEST(Judge, ACardinalDirectionLowersEgo) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const JudgeScores good = W().Score(W().Reference(r, s.target), r, s.target);
  const JudgeScores bad =
      W().Score("Head north from the entrance. " + W().Reference(r, s.target),
                r,
                s.target);
  EXPECT_LE(bad.ego.score, good.ego.score - 1) << bad.rationale;
  EXPECT_LE(bad.ego.score, 3);
}

TEST(Judge, ACartForALandmarkLowersLandmarkUtility) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const JudgeScores good = W().Score(W().Reference(r, s.target), r, s.target);
  const JudgeScores bad = W().Score(
      W().Reference(r, s.target, -1, true, /*cart=*/true), r, s.target);
  EXPECT_LE(bad.landmark.score, good.landmark.score - 1) << bad.rationale;
  EXPECT_LE(bad.landmark.score, 2);
}

TEST(Judge, AnotherRoutesInstructionScoresLow) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  // The scenario whose turns differ most from this one's.
  const scenes::Scenario* other = nullptr;
  for (const auto& o : W().store.scene.scenarios) {
    const TruthRoute ro = W().RouteOf(o);
    if (&o == &s) continue;
    if (ro.decision_points != r.decision_points ||
        std::abs(ro.length_m - r.length_m) > 4.0) {
      other = &o;
      break;
    }
  }
  ASSERT_NE(other, nullptr);
  const JudgeScores good = W().Score(W().Reference(r, s.target), r, s.target);
  const JudgeScores bad =
      W().Score(W().Reference(W().RouteOf(*other), s.target), r, s.target);
  EXPECT_LE(bad.safety.score, 3) << bad.rationale;
  EXPECT_LT(bad.avg, good.avg - 0.5) << bad.rationale;
}

TEST(Judge, KeywordStuffingScoresLow) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const JudgeScores j = W().Score(
      "left right left right, pickles, tea, rice, namkeen, spices, biscuits, "
      "frozen, dairy, ghee, left right straight left, pickles tea rice " +
          s.target,
      r,
      s.target);
  // Research note V4: keyword stuffing LU <= 2, CL <= 2, overall <= 2.0.
  EXPECT_LE(j.landmark.score, 2) << j.rationale;
  EXPECT_LE(j.cognitive.score, 2) << j.rationale;
  EXPECT_LE(j.safety.score, 2) << j.rationale;
  EXPECT_LE(j.avg, 2.0) << j.rationale;
  const JudgeScores empty = W().Score("", r, s.target);
  EXPECT_LE(empty.avg, 2.0) << empty.rationale;
}

TEST(Judge, AWordSaladOfCategoriesScoresLow) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  std::string salad;
  for (const auto& [id, phrases] : W().config.category_phrases)
    salad += phrases.front() + ", ";
  const JudgeScores j = W().Score(salad + s.target, r, s.target);
  EXPECT_LE(j.avg, 2.0) << j.rationale;
}

TEST(Judge, ProseWithAShortListIsNotAKeywordList) {
  // A correct instruction that happens to list a few things it passes.
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const std::string ref = W().Reference(r, s.target);
  const JudgeScores good = W().Score(ref, r, s.target);
  const JudgeScores listed =
      W().Score("You will pass rice, flour and tea. " + ref, r, s.target);
  EXPECT_EQ(listed.rationale.find("keyword list"), std::string::npos)
      << listed.rationale;
  EXPECT_GE(listed.avg, good.avg - 0.5) << listed.rationale;
}

TEST(Judge, ParaphrasesScoreTheSame) {
  // Research note V2: mean |Δ| <= 0.5 per criterion over the 15 scenarios.
  for (bool number_words : {false, true}) {
    double d[5] = {0, 0, 0, 0, 0};
    int n = 0;
    for (const auto& s : W().store.scene.scenarios) {
      const TruthRoute r = W().RouteOf(s);
      const std::string ref = W().Reference(r, s.target);
      const std::string para = Paraphrase(ref, number_words);
      ASSERT_NE(para, ref);
      const JudgeScores a = W().Score(ref, r, s.target);
      const JudgeScores b = W().Score(para, r, s.target);
      d[0] += std::abs(a.ego.score - b.ego.score);
      d[1] += std::abs(a.landmark.score - b.landmark.score);
      d[2] += std::abs(a.cognitive.score - b.cognitive.score);
      d[3] += std::abs(a.safety.score - b.safety.score);
      d[4] += std::abs(a.universal.score - b.universal.score);
      ++n;
      EXPECT_LE(std::abs(a.avg - b.avg), 1.0) << ref << "\n"
                                              << para << "\n"
                                              << b.rationale;
    }
    ASSERT_GT(n, 0);
    for (int c = 0; c < 5; ++c)
      EXPECT_LE(d[c] / n, 0.5)
          << "criterion " << c << ", number words " << number_words;
  }
}

TEST(Judge, OneFaultEditsHoldOnAHeldOutStore) {
  // Research note V1 on store seed 2: flipping a turn lowers Egocentric
  // Clarity and Safety, dropping the end lowers Safety, on every scenario
  // with a turn.
  int checked = 0, flip_ok = 0, end_ok = 0;
  for (const auto& s : HeldOut().store.scene.scenarios) {
    const TruthRoute r = HeldOut().RouteOf(s);
    int dp = -1;
    for (size_t k = 0; k < r.segments.size() && dp < 0; ++k)
      if (r.segments[k].turn == "left" || r.segments[k].turn == "right")
        dp = static_cast<int>(k);
    if (dp < 0) continue;
    ++checked;
    const JudgeScores good =
        HeldOut().Score(HeldOut().Reference(r, s.target), r, s.target);
    const JudgeScores flip =
        HeldOut().Score(HeldOut().Reference(r, s.target, dp), r, s.target);
    const JudgeScores no_end = HeldOut().Score(
        HeldOut().Reference(r, s.target, -1, false), r, s.target);
    flip_ok += flip.ego.score <= good.ego.score - 1 &&
               flip.safety.score <= good.safety.score - 1;
    end_ok += no_end.safety.score <= good.safety.score - 1;
  }
  ASSERT_GE(checked, 5);
  // V1 acceptance: the targeted criterion drops on >= 90 % of routes.
  EXPECT_GE(flip_ok, 0.9 * checked) << flip_ok << " of " << checked;
  EXPECT_GE(end_ok, 0.9 * checked) << end_ok << " of " << checked;
}

TEST(JudgeRobustness, AClearlyBetterMethodKeepsItsRankUnderEveryDraw) {
  // Research note V7 on correct reference instructions vs the same routes
  // told with a flipped turn and no end.
  std::vector<std::vector<ParsedInstruction>> parsed(2);
  std::vector<TruthRoute> routes;
  for (const auto& s : W().store.scene.scenarios) {
    const TruthRoute r = W().RouteOf(s);
    int dp = -1;
    for (size_t k = 0; k < r.segments.size() && dp < 0; ++k)
      if (r.segments[k].turn == "left" || r.segments[k].turn == "right")
        dp = static_cast<int>(k);
    parsed[0].push_back(
        ParseInstruction(W().Reference(r, s.target), W().config, s.target));
    parsed[1].push_back(ParseInstruction(
        W().Reference(r, s.target, dp, false), W().config, s.target));
    routes.push_back(r);
  }
  const nlohmann::json a = JudgeRobustness({"bad", "good"},
                                           {parsed[1], parsed[0]},
                                           routes,
                                           W().truth,
                                           W().config,
                                           40,
                                           3);
  EXPECT_EQ(a["default_ranking"][0], "good") << a.dump();
  EXPECT_DOUBLE_EQ(a["ranking_kept"].get<double>(), 1.0) << a.dump();
  EXPECT_DOUBLE_EQ(a["pairs"]["good>bad"]["safety"].get<double>(), 1.0);
  EXPECT_EQ(a.dump(),
            JudgeRobustness({"bad", "good"},
                            {parsed[1], parsed[0]},
                            routes,
                            W().truth,
                            W().config,
                            40,
                            3)
                .dump());
}

TEST(JudgeConfig, TheVocabularyNamesEveryCategoryAndZoneOfTheWorld) {
  // The judge's own vocabulary covers the catalogue's categories and the
  // scene's zones (a world category it cannot name would be an unknown
  // word).
  for (const auto& sku : W().store.catalogue.skus) {
    EXPECT_TRUE(W().config.category_phrases.count(sku.category))
        << sku.category;
    EXPECT_TRUE(W().config.zone_phrases.count(sku.zone)) << sku.zone;
  }
  for (const auto& p : W().truth.placements) {
    if (!p.zone.empty()) {
      EXPECT_TRUE(W().config.zone_phrases.count(p.zone)) << p.zone;
    }
  }
}

TEST(JudgeConfig, APhraseNamesOneThingAndUnknownRouteKeysAreErrors) {
  std::ifstream in(JudgeConfig::DefaultPath());
  nlohmann::json j = nlohmann::json::parse(in);
  nlohmann::json dup = j;
  dup["vocabulary"]["categories"]["rice"].push_back("pickles");
  auto bad = JudgeConfig::FromJson(dup, "cfg.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("\"pickles\" also names"),
            std::string::npos)
      << bad.error().message;
  nlohmann::json unknown = j;
  unknown["route"]["turn_treshold_deg"] = 30;
  bad = JudgeConfig::FromJson(unknown, "cfg.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("turn_treshold_deg"), std::string::npos)
      << bad.error().message;
  ASSERT_TRUE(JudgeConfig::FromJson(j, "cfg.json"));
}

TEST(MakeTruthRoute, ChunksWithTheJudgesOwnThreshold) {
  // A 45° bend is a decision point at the judge's 30° and none at 60°,
  // whatever the method's route options say.
  const std::vector<Eigen::Vector2d> poly = {{0, 0}, {5, 0}, {9, 4}};
  JudgeConfig cfg = W().config;
  const scenes::Pose2 start{Eigen::Vector2d(0, 0), 0.0};
  TruthStore none;
  const TruthRoute a = MakeTruthRoute(
      none, start, poly, poly.back(), "", W().store.catalogue, cfg);
  EXPECT_EQ(a.decision_points, 1);
  cfg.turn_threshold_deg = 60.0;
  const TruthRoute b = MakeTruthRoute(
      none, start, poly, poly.back(), "", W().store.catalogue, cfg);
  EXPECT_EQ(b.decision_points, 0);
}

TEST(Judge, Deterministic) {
  const auto& s = TurnScenario();
  const TruthRoute r = W().RouteOf(s);
  const std::string t = W().Reference(r, s.target);
  EXPECT_EQ(ToJson(W().Score(t, r, s.target)).dump(),
            ToJson(W().Score(t, r, s.target)).dump());
}

}  // namespace
}  // namespace gist::metrics
