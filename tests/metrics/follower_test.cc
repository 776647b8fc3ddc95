#include "gist/metrics/follower.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/truth_world.h"
#include "gist/common/strings.h"

namespace gist::metrics {
namespace {

using Eigen::Vector2d;

TEST(PathMetrics, DtwAndNdtwGolden) {
  // r4r's doctest paths; with Euclidean distance the optimal warping is the
  // same diagonal: DTW = 0 + 0 + 1 + 2.
  const std::vector<Vector2d> p = {{0, 0}, {1, 0}, {2, 0}, {3, 0}};
  const std::vector<Vector2d> r = {{0, 0}, {1, 0}, {2, 1}, {3, 2}};
  EXPECT_NEAR(Dtw(p, r), 3.0, 1e-12);
  EXPECT_NEAR(Ndtw(p, r, 3.0), 0.778800783, 1e-9);
  EXPECT_NEAR(Ndtw(r, r, 3.0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(Spl(true, 10.0, 12.5), 0.8);
  EXPECT_DOUBLE_EQ(Spl(true, 10.0, 9.0), 1.0);
  EXPECT_DOUBLE_EQ(Spl(false, 10.0, 10.0), 0.0);
  const auto s = Resample({{0, 0}, {1, 0}, {1, 1.2}}, 0.5);
  ASSERT_EQ(s.size(), 6u);  // 0, .5, 1, (1,.5), (1,1), (1,1.2)
  EXPECT_NEAR((s[3] - Vector2d(1, 0.5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.back() - Vector2d(1, 1.2)).norm(), 0.0, 1e-12);
}

TEST(PathMetrics, ClsGolden) {
  // r4r cls.py's doctest cases (research note §1.2), in the (prediction,
  // reference) order of its __call__; the doctest itself passes them
  // swapped and asserts 0.441971961 for the last. The nearest points are
  // axis neighbours, so Euclidean and Manhattan distances agree. Values
  // from the formula by hand, to 1e-9.
  const std::vector<Vector2d> r = {
      {0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}, {3, 2}};
  EXPECT_NEAR(Cls(r, r, 3.0), 1.0, 1e-12);
  EXPECT_NEAR(Cls({{0, 0}, {0, 1}, {1, 1}, {2, 1}, {3, 1}, {3, 2}}, r, 3.0),
              0.819949151,
              1e-9);
  EXPECT_NEAR(Cls({{0, 1}, {1, 1}, {2, 1}, {3, 1}}, r, 3.0), 0.643569462, 1e-9);
  EXPECT_DOUBLE_EQ(Cls({}, r, 3.0), 0.0);
}

using World = test_support::TruthWorld;
World& W() {
  static World* w = new World();
  return *w;
}

// Exact directions in a plain style: distances to the metre, every turn.
std::string Exact(const TruthRoute& r,
                  const std::string& target,
                  int flip,
                  bool end) {
  std::string t;
  for (size_t k = 0; k < r.segments.size(); ++k) {
    const auto& s = r.segments[k];
    if (!s.turn.empty()) {
      std::string side = s.turn;
      if (static_cast<int>(k) == flip) side = side == "left" ? "right" : "left";
      t += "Turn " + side + ". ";
    }
    t += StrFormat("Walk %.1f meters. ", s.length_m);
  }
  if (end) t += "Stop, the " + target + " is on your " + r.goal_side + ".";
  return t;
}

FollowerParams Noiseless() {
  FollowerParams p;
  p.distance_sigma = p.person_scale_sigma = 0;
  p.opening_detection = 1;
  p.count_error = p.left_right_slip = 0;
  p.recognition = 1;
  p.forget_base = p.forget_slope = 0;
  p.straight_at_silent_junction = 1;
  p.close_turn_miss = 0;
  p.turn_overshoot_mean_deg = p.turn_overshoot_sigma_deg = 0;
  p.step_length_mean_m = 0.75;  // the judge's assumed step
  p.step_length_sigma_m = p.step_count_cv = 0;
  p.trials = 5;
  return p;
}

struct Case {
  const scenes::Scenario* scenario;
  TruthRoute route;
};

Case TurnCase() {
  for (const auto& s : W().store.scene.scenarios) {
    TruthRoute r = MakeTruthRoute(W().truth,
                                  W().store.scene.entrance,
                                  s.route_m,
                                  s.goal_m,
                                  s.sku_id,
                                  W().store.catalogue,
                                  W().config);
    bool side_turn = false;
    for (const auto& seg : r.segments)
      side_turn = side_turn || seg.turn == "left" || seg.turn == "right";
    if (side_turn && r.decision_points >= 2) return {&s, r};
  }
  ADD_FAILURE() << "no scenario with two turns";
  return {};
}

FollowOutcome FollowText(const Case& c,
                         const std::string& text,
                         const FollowerParams& p,
                         uint64_t seed = 7) {
  FollowTask task;
  task.instruction = ParseInstruction(text, W().config, c.scenario->target);
  task.start = W().store.scene.entrance;
  task.route = c.route;
  task.task_seed = seed;
  return Follow(task, W().truth, p);
}

TEST(Follower, ExactDirectionsWithoutNoiseAlwaysArrive) {
  const Case c = TurnCase();
  const FollowOutcome o =
      FollowText(c, Exact(c.route, c.scenario->target, -1, true), Noiseless());
  EXPECT_DOUBLE_EQ(o.success, 1.0);
  EXPECT_GT(o.spl, 0.9);
  EXPECT_GT(o.ndtw, 0.9);
  EXPECT_DOUBLE_EQ(o.no_stop, 0.0);
  EXPECT_DOUBLE_EQ(o.success_3m, 1.0);
  EXPECT_DOUBLE_EQ(o.oracle_success, 1.0);
  EXPECT_DOUBLE_EQ(o.sdtw, o.ndtw);
  EXPECT_GT(o.cls, 0.9);
}

// Exact directions whose walks name no direction ("Walk 5.0 meters.") or
// name it ("Walk straight 5.0 meters."), every turn given.
std::string Walks(const TruthRoute& r, const std::string& target, bool said) {
  std::string t;
  for (const auto& s : r.segments) {
    if (!s.turn.empty()) t += "Turn " + s.turn + ". ";
    t += StrFormat(said ? "Walk straight %.1f meters. " : "Walk %.1f meters. ",
                   s.length_m);
  }
  return t + "Stop, the " + target + " is on your " + r.goal_side + ".";
}

TEST(Follower, ASilentJunctionIsCrossedStraightOnlyWithItsProbability) {
  // The documented straight_at_silent_junction is used: at a junction a walk
  // passes without naming its direction, the person goes straight with p.
  const Case c = TurnCase();
  FollowerParams p = Noiseless();
  p.trials = 100;
  EXPECT_DOUBLE_EQ(
      FollowText(c, Walks(c.route, c.scenario->target, false), p).success, 1.0);
  p.straight_at_silent_junction = 0.3;
  const FollowOutcome silent =
      FollowText(c, Walks(c.route, c.scenario->target, false), p);
  const FollowOutcome said =
      FollowText(c, Walks(c.route, c.scenario->target, true), p);
  EXPECT_LT(silent.success, 0.9);
  EXPECT_DOUBLE_EQ(said.success, 1.0);
  EXPECT_GE(silent.oracle_success, silent.success);
  EXPECT_LE(silent.sdtw, silent.ndtw);
}

TEST(Follower, StepsAreWalkedWithThePersonsOwnStepLength) {
  const Case c = TurnCase();
  std::string t;
  for (const auto& s : c.route.segments) {
    if (!s.turn.empty()) t += "Turn " + s.turn + ". ";
    t += StrFormat("Walk %d steps. ",
                   static_cast<int>(std::lround(s.length_m / 0.75)));
  }
  t += "Stop, the " + c.scenario->target + " is on your " + c.route.goal_side +
       ".";
  FollowerParams p = Noiseless();
  EXPECT_DOUBLE_EQ(FollowText(c, t, p).success, 1.0) << t;
  // Short steps (0.45 m against the assumed 0.75 m): the person stops well
  // short and turns at the wrong opening or none.
  p.step_length_mean_m = 0.45;
  EXPECT_LT(FollowText(c, t, p).success, 0.5) << t;
}

TEST(Follower, TheSecondOfTwoCloseTurnsIsMissedWithItsProbability) {
  const Case c = TurnCase();  // two decision points
  const std::string text = Exact(c.route, c.scenario->target, -1, true);
  FollowerParams p = Noiseless();
  p.close_turn_distance_m = 1000.0;  // every turn after the first is close
  p.close_turn_miss = 1.0;
  EXPECT_DOUBLE_EQ(FollowText(c, text, p).success, 0.0);
  p.close_turn_miss = 0.0;
  EXPECT_DOUBLE_EQ(FollowText(c, text, p).success, 1.0);
}

TEST(Follower, ABlindFollowerCannotUseAColourLandmark) {
  // Turns anchored only by "the red crates": usable and present, the person
  // turns where the text meant; unusable (blind), at the first opening.
  const Case c = TurnCase();
  std::string t;
  for (const auto& s : c.route.segments) {
    if (!s.turn.empty()) t += "Turn " + s.turn + " at the red crates. ";
  }
  t += "Stop, the " + c.scenario->target + " is on your " + c.route.goal_side +
       ".";
  FollowerParams p = Noiseless();
  p.transient_present = 1.0;
  p.trials = 20;
  const FollowOutcome sighted = FollowText(c, t, p);
  p.visual_landmark_usable = 0.0;
  const FollowOutcome blind = FollowText(c, t, p);
  EXPECT_GE(sighted.ndtw, blind.ndtw) << t;
  auto low = ApplyPersona({}, "low_vision");
  auto cane = ApplyPersona({}, "blind_cane");
  ASSERT_TRUE(low && cane);
  EXPECT_DOUBLE_EQ(low->visual_landmark_usable, 0.5);
  EXPECT_DOUBLE_EQ(cane->visual_landmark_usable, 0.0);
}

TEST(Follower, NoStopNoSuccessAndAFlippedTurnFails) {
  const Case c = TurnCase();
  FollowOutcome o =
      FollowText(c, Exact(c.route, c.scenario->target, -1, false), Noiseless());
  EXPECT_DOUBLE_EQ(o.success, 0.0);
  EXPECT_DOUBLE_EQ(o.no_stop, 1.0);
  int dp = -1;
  for (size_t k = 0; k < c.route.segments.size() && dp < 0; ++k)
    if (c.route.segments[k].turn == "left" ||
        c.route.segments[k].turn == "right")
      dp = static_cast<int>(k);
  o = FollowText(c, Exact(c.route, c.scenario->target, dp, true), Noiseless());
  EXPECT_LT(o.success, 0.5);
}

TEST(Follower, NoiseLowersSuccessAndTrialsAreReproducible) {
  const Case c = TurnCase();
  const std::string text = Exact(c.route, c.scenario->target, -1, true);
  FollowerParams p;
  p.trials = 200;
  const FollowOutcome a = FollowText(c, text, p);
  const FollowOutcome b = FollowText(c, text, p);
  EXPECT_EQ(ToJson(a).dump(), ToJson(b).dump());
  EXPECT_EQ(a.example_path_m.size(), b.example_path_m.size());
  // Strict 1.5 m rule, σ_d = 0.2 per walk, silent junctions: low, not nil.
  EXPECT_GT(a.success, 0.0);
  EXPECT_LT(a.success, 1.0);
  p.distance_sigma = 0.6;
  const FollowOutcome worse = FollowText(c, text, p);
  EXPECT_LT(worse.success, a.success);
}

TEST(Follower, CardinalDirectionsAreWorseThanEgocentricOnes) {
  const Case c = TurnCase();
  FollowerParams p;
  p.trials = 200;
  const FollowOutcome ego =
      FollowText(c, Exact(c.route, c.scenario->target, -1, true), p);
  const FollowOutcome naive = FollowText(
      c,
      StrFormat("Head north from the entrance for about %.0f meters. You will "
                "find the %s directly in front of you.",
                c.route.length_m,
                c.scenario->target.c_str()),
      p);
  EXPECT_LT(naive.success, ego.success);
}

TEST(Follower, AStopNamingTheTargetEndsWhereItIsSeen) {
  // "Walk 4 m too far … the X is on your left": the person stops where they
  // see the X (research note §5.5: the first condition to fire ends the
  // walk), unless they cannot recognise it.
  const Case c = TurnCase();
  std::string text = Exact(c.route, c.scenario->target, -1, true);
  const auto& last = c.route.segments.back();
  const std::string stated = StrFormat("Walk %.1f meters. ", last.length_m);
  const size_t at = text.rfind(stated);
  ASSERT_NE(at, std::string::npos);
  text.replace(
      at, stated.size(), StrFormat("Walk %.1f meters. ", last.length_m + 4.0));
  FollowerParams p = Noiseless();
  const FollowOutcome seen = FollowText(c, text, p);
  p.recognition = 0.0;
  const FollowOutcome unseen = FollowText(c, text, p);
  EXPECT_DOUBLE_EQ(seen.success, 1.0);
  EXPECT_DOUBLE_EQ(unseen.success, 0.0);
}

TEST(Follower, ThenStopAndATargetSentenceAreOneStop) {
  // GIST's ending: "… Then stop. The X is on your left, in the Y section."
  const Case c = TurnCase();
  std::string text;
  for (size_t k = 0; k < c.route.segments.size(); ++k) {
    const auto& seg = c.route.segments[k];
    if (!seg.turn.empty()) text += "Turn " + seg.turn + ". ";
    const bool last = k + 1 == c.route.segments.size();
    text += StrFormat("Walk for about %.0f meters. ",
                      seg.length_m + (last ? 4.0 : 0.0));
  }
  text += "Then stop. The " + c.scenario->target + " is on your " +
          c.route.goal_side + ", in the Dairy section.";
  FollowerParams p = Noiseless();
  const FollowOutcome seen = FollowText(c, text, p);
  p.recognition = 0.0;
  const FollowOutcome unseen = FollowText(c, text, p);
  EXPECT_DOUBLE_EQ(seen.success, 1.0) << text;
  EXPECT_DOUBLE_EQ(unseen.success, 0.0) << text;
}

TEST(Follower, PersonasApplyTheirOverridesAndABlindFollowerDoesWorse) {
  auto poor = ApplyPersona({}, "sighted_poor_sod");
  ASSERT_TRUE(poor);
  EXPECT_DOUBLE_EQ(poor->distance_sigma, 0.30);
  EXPECT_DOUBLE_EQ(poor->heading_known, 0.2);
  auto bad = ApplyPersona({}, "pirate");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("blind_cane"), std::string::npos);
  for (const std::string& name : FollowerPersonas()) {
    auto pp = ApplyPersona({}, name);
    ASSERT_TRUE(pp) << name;
    EXPECT_TRUE(pp->Validate()) << name;
  }
  const Case c = TurnCase();
  const std::string text = Exact(c.route, c.scenario->target, -1, true);
  FollowerParams p;
  p.trials = 200;
  auto blind = ApplyPersona(p, "blind_cane");
  ASSERT_TRUE(blind);
  // Not recognising the target, the blind person stops where the stated
  // distance runs out: farther from it on average, and never more often
  // right. (Strict success alone can tie: both 57/200 on this route.)
  const FollowOutcome b = FollowText(c, text, *blind);
  const FollowOutcome s = FollowText(c, text, p);
  EXPECT_LE(b.success, s.success);
  EXPECT_LT(b.success_3m, s.success_3m);
  EXPECT_GT(b.navigation_error_m, s.navigation_error_m);
}

TEST(Follower, TurnMagnitudePicksAmongBranchesOnOneSide) {
  // A junction 5 m ahead with two branches on the left, at 90° and 45°
  // (and one straight on). The person turns by the prototype angle (90°
  // plain, 45° for "bear left") plus the over-rotation and takes the branch
  // nearest it: 90 + 17 → the 90° branch; 45 + 17 → the 45° one; a plain
  // turn under-rotated by 40° (50°) → the 45° one. The goal is 5 m into the
  // 90° branch; "Walk 4 meters" ends 1 m short of it.
  scenes::Scene scene;
  scene.aisle_graph.nodes = {{0, {0, 0}, "entrance"},
                             {1, {0, 5}, "junction"},
                             {2, {-5, 5}, "end"},
                             {3, {-3.5, 8.5}, "end"},
                             {4, {0, 10}, "end"}};
  scene.aisle_graph.edges = {
      {0, 1, 5.0}, {1, 2, 5.0}, {1, 3, 4.95}, {1, 4, 5.0}};
  TruthStore truth;
  truth.scene = &scene;
  FollowTask task;
  task.start = {Vector2d(0, 0), M_PI / 2};
  task.route.polyline_m = {{0, 0}, {0, 5}, {-5, 5}};
  task.route.goal_m = task.route.target_m = {-5, 5};
  task.route.length_m = 10.0;
  FollowerParams p = Noiseless();
  p.turn_overshoot_mean_deg = 17.0;
  auto follow = [&](const std::string& text) {
    task.instruction = ParseInstruction(text, W().config, "X");
    return Follow(task, truth, p).success;
  };
  EXPECT_DOUBLE_EQ(follow("Walk 5 meters. Turn left. Walk 4 meters. Stop."),
                   1.0);
  EXPECT_DOUBLE_EQ(follow("Walk 5 meters. Bear left. Walk 4 meters. Stop."),
                   0.0);
  p.turn_overshoot_mean_deg = -40.0;
  EXPECT_DOUBLE_EQ(follow("Walk 5 meters. Turn left. Walk 4 meters. Stop."),
                   0.0);
}

TEST(FollowerParams, JsonRoundTripUnknownKeysAndDefaults) {
  EXPECT_TRUE(FollowerParams{}.Validate());
  FollowerParams p;
  p.trials = 17;
  p.left_right_slip = 0.05;
  auto back = FollowerParamsFromJson(ToJson(p), "follower");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(p));
  auto bad = FollowerParamsFromJson({{"slip", 0.1}}, "follower");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("slip"), std::string::npos);
  bad = FollowerParamsFromJson({{"recognition", 2.0}}, "follower");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("recognition"), std::string::npos);
}

}  // namespace
}  // namespace gist::metrics
