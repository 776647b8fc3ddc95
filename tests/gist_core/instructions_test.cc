#include "gist/instructions/instructions.h"

#include <gtest/gtest.h>

#include <regex>

#include "gist/instructions/navcomposer.h"
#include "gist/topology/graph.h"

namespace gist::instructions {
namespace {

map::OccupancyGrid FreeGrid() {
  return map::OccupancyGrid(200, 150, 0.1, {0.0, 0.0}, map::Cell::kFree);
}

// An L: east along y = 1 for 10 m, then a left turn north for 6 m; the goal
// is off the last leg to the left (west).
struct Fixture {
  map::OccupancyGrid grid = FreeGrid();
  routing::RouteResult route;
  std::vector<semantic::Product> products;
  RoutePrompt prompt;
  Fixture() {
    topology::Graph g;
    const int a = g.AddNode({1, 1}, topology::NodeKind::kEndpoint);
    const int b = g.AddNode({11, 1}, topology::NodeKind::kJunction);
    const int c = g.AddNode({11, 7}, topology::NodeKind::kEndpoint);
    g.AddEdge(a, b);
    g.AddEdge(b, c);
    route = *routing::Route(g, grid, {1, 1}, {10.4, 6.2}, {});
    semantic::Product p;
    p.sharp = true;
    p.position_m = {6, 2};  // left of the first leg, near its midpoint
    products.push_back(p);
    p.position_m = {12, 4};  // right of the second leg
    products.push_back(p);
    auto marks = FindLandmarks(route, grid, products, {"Pickles", "Tea"}, {});
    prompt.route = route;
    prompt.landmarks = *marks;
    prompt.target = "Swad Blackeye Peas";
    prompt.target_zone = "Lentils, beans & pulses";
  }
};

TEST(SpokenDistance, RoundsAsPeopleSayIt) {
  InstructionOptions o;
  EXPECT_EQ(SpokenDistance(0.6, o), "a few steps");
  EXPECT_EQ(SpokenDistance(1.2, o), "about 1 meter");
  EXPECT_EQ(SpokenDistance(4.6, o), "about 5 meters");
  EXPECT_EQ(SpokenDistance(11.4, o), "about 11 meters");
  EXPECT_EQ(SpokenDistance(23.0, o), "about 25 meters");
  o.fine_round_m = 0.5;
  EXPECT_EQ(SpokenDistance(2.3, o), "about 2.5 meters");
}

TEST(TemplateLanguageModel, EgocentricChunkedWithLandmarksAndADefiniteEnd) {
  Fixture f;
  ASSERT_TRUE(f.route.ok());
  ASSERT_EQ(f.route.segments.size(), 2u);
  auto text = TemplateLanguageModel({}).Write(f.prompt);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text,
            "Walk straight ahead for about 10 meters, passing the Pickles on "
            "your left, then turn left. Walk for about 5 meters, passing the "
            "Tea on your right. Then stop. The Swad Blackeye Peas is on your "
            "left, in the Lentils, beans & pulses section.");
  const std::regex cardinal("north|south|east|west", std::regex::icase);
  EXPECT_FALSE(std::regex_search(*text, cardinal));
  // Deterministic.
  EXPECT_EQ(*TemplateLanguageModel({}).Write(f.prompt), *text);
}

TEST(TemplateLanguageModel, AblationsRemoveWhatTheySay) {
  Fixture f;
  InstructionOptions o;
  o.landmarks = false;
  auto t = TemplateLanguageModel(o).Write(f.prompt);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->find("passing"), std::string::npos);
  o = {};
  o.distances = false;
  t = TemplateLanguageModel(o).Write(f.prompt);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->find("meter"), std::string::npos);
  EXPECT_NE(t->find("turn left"), std::string::npos);
  o = {};
  o.chunking = false;
  t = TemplateLanguageModel(o).Write(f.prompt);
  ASSERT_TRUE(t);
  EXPECT_NE(t->find("Turn left."), std::string::npos);
  EXPECT_NE(t->find("You will pass the Pickles on your left."),
            std::string::npos);
}

TEST(TemplateLanguageModel, TurnFromTheStartHeading) {
  Fixture f;
  f.prompt.start_heading_deg = 90.0;  // facing north; the route leaves east
  auto t = TemplateLanguageModel({}).Write(f.prompt);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->rfind("Turn right and walk for about 10 meters", 0), 0u) << *t;
  f.prompt.start_heading_deg = 10.0;  // within 30°: straight ahead
  t = TemplateLanguageModel({}).Write(f.prompt);
  EXPECT_EQ(t->rfind("Walk straight ahead", 0), 0u);
}

TEST(TemplateLanguageModel, ZoneEstimatesAndBadInput) {
  Fixture f;
  f.prompt.zone_estimate = true;
  auto t = TemplateLanguageModel({}).Write(f.prompt);
  ASSERT_TRUE(t);
  EXPECT_NE(t->find("should be in the Lentils, beans & pulses section, on "
                    "your left."),
            std::string::npos);
  f.prompt.target = "";
  EXPECT_FALSE(TemplateLanguageModel({}).Write(f.prompt));
  f.prompt.target = "X";
  f.prompt.route.status = routing::RouteStatus::kNoPath;
  EXPECT_FALSE(TemplateLanguageModel({}).Write(f.prompt));
}

TEST(InstructionOptions, JsonRoundTripUnknownKeysAndDefaults) {
  EXPECT_TRUE(InstructionOptions{}.Validate());
  InstructionOptions o;
  o.chunking = false;
  o.coarse_round_m = 2.0;
  auto back = InstructionOptionsFromJson(ToJson(o), "instructions");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto bad = InstructionOptionsFromJson({{"chunked", true}}, "instructions");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("chunked"), std::string::npos);
  bad = InstructionOptionsFromJson({{"fine_round_m", 0}}, "instructions");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("fine_round_m"), std::string::npos);
}

TEST(NaiveInstruction, CardinalDirectionDistanceAndStoreSize) {
  EXPECT_EQ(CardinalName({1, 0}), "east");
  EXPECT_EQ(CardinalName({1, 1}), "northeast");
  EXPECT_EQ(CardinalName({0, 1}), "north");
  EXPECT_EQ(CardinalName({-1, -0.1}), "west");
  EXPECT_EQ(CardinalName({0.2, -1}), "south");
  NaivePrompt p;
  p.target = "Swad Blackeye Peas";
  p.total_distance_m = 8.6;
  p.store_size_m = {19.6, 16.8};
  p.direction_m = {3, 3};
  EXPECT_EQ(NaiveInstruction(p, {}),
            "Head northeast from the entrance for about 9 meters. The store "
            "is about 20 by 17 meters. You will find the Swad Blackeye Peas "
            "directly in front of you.");
}

// What the vision model reports at the fixture route's five key frames.
std::vector<std::vector<SeenObject>> SeenAlongTheFixture() {
  return {
      {{"shelving unit", -0.6, 0.3, false}, {"shopping cart", 0.1, 0.2, false}},
      {{"red crates", 0.5, 0.4, false}},
      {{"yellow wall", 0.0, 0.5, false}},
      {},
      {{"Swad Blackeye Peas", 0.6, 0.1, true},
       {"shelving unit", 0.5, 0.3, false}}};
}

TEST(NavComposer, ActionFramesOnePerRunAndNoDistancesInTheText) {
  Fixture f;
  NavComposerOptions o;
  const auto frames = ActionFrames(f.route, o);
  // forward, forward (middle of the 10 m run), turn left, forward, stop.
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[0].action, NavAction::kForward);
  EXPECT_EQ(frames[1].action, NavAction::kForward);
  EXPECT_EQ(frames[2].action, NavAction::kTurnLeft);
  EXPECT_EQ(frames[4].action, NavAction::kStop);
  const std::vector<std::vector<SeenObject>> seen = SeenAlongTheFixture();
  const std::string text =
      ComposeNavComposer(frames, seen, "Swad Blackeye Peas", o);
  EXPECT_NE(text.find("shopping cart"), std::string::npos) << text;
  EXPECT_NE(text.find("Turn left toward the yellow wall"), std::string::npos)
      << text;
  EXPECT_NE(text.find("Swad Blackeye Peas on the shelving unit to your right"),
            std::string::npos)
      << text;
  EXPECT_FALSE(std::regex_search(text, std::regex("[0-9]|meter")));
  EXPECT_EQ(ComposeNavComposer(frames, seen, "Swad Blackeye Peas", o), text);
  EXPECT_TRUE(NavComposerOptionsFromJson(ToJson(o), "navcomposer"));
  EXPECT_FALSE(
      NavComposerOptionsFromJson({{"seed", -1}, {"x", 1}}, "navcomposer"));
}

TEST(NavComposer, TraceListsEachKeyFramesActionAndObjects) {
  Fixture f;
  NavComposerOptions o;
  o.objects_per_frame = 1;
  const auto frames = ActionFrames(f.route, o);
  ASSERT_EQ(frames.size(), 5u);
  const std::vector<std::vector<SeenObject>> seen = SeenAlongTheFixture();
  EXPECT_EQ(NavComposerTrace(frames, seen, "Swad Blackeye Peas", o),
            "Step 1: walk forward. Objects: shelving unit (on your left).\n"
            "Step 2: walk forward. Objects: red crates (on your right).\n"
            "Step 3: turn left. Objects: yellow wall (ahead).\n"
            "Step 4: walk forward.\n"
            "Step 5: stop. Objects: shelving unit (on your right). Target: "
            "Swad Blackeye Peas (on your right).\n");
}

TEST(NavComposer, StatesTheTurnFromTheStartHeadingAsGistDoes) {
  // The first segment leaves east (0°): facing north (90°) the trace begins
  // with a right turn, as GIST's template says "Turn right and walk"; within
  // the threshold (10°) there is none; facing west, a turn around.
  Fixture f;
  NavComposerOptions o;
  const auto none = ActionFrames(f.route, o);
  const auto north = ActionFrames(f.route, o, 90.0);
  ASSERT_EQ(north.size(), none.size() + 1);
  EXPECT_EQ(north[0].action, NavAction::kTurnRight);
  EXPECT_EQ(ActionFrames(f.route, o, 10.0).size(), none.size());
  EXPECT_EQ(ActionFrames(f.route, o, 180.0)[0].action, NavAction::kTurnAround);
  const std::string text = ComposeNavComposer(north, {}, "X", o);
  EXPECT_EQ(text.rfind("Turn right.", 0), 0u) << text;
  o.start_turn_threshold_deg = 0.0;
  EXPECT_FALSE(o.Validate());
}

}  // namespace
}  // namespace gist::instructions
