// The LLM back ends (labeller, judge, instructions, zones, search) against
// the loopback server: what they send, what they make of good, malformed and
// out-of-range replies, and that failures are recorded, never papered over.
#include <gtest/gtest.h>

#include "gist/models/llm_instructions.h"
#include "gist/models/llm_judge.h"
#include "gist/models/llm_labeler.h"
#include "gist/models/llm_navcomposer.h"
#include "gist/models/llm_search.h"
#include "gist/models/llm_zones.h"
#include "gist/models/prompt.h"
#include "models/loopback_server.h"

namespace gist::models {
namespace {

using nlohmann::json;
using testing::ChatCompletion;
using testing::LoopbackServer;
using testing::UserText;

std::unique_ptr<ChatClient> ClientFor(const LoopbackServer& server) {
  ChatOptions o;
  o.endpoint = server.url();
  o.model = "test-vlm";
  o.api_key_env = "";
  o.timeout_s = 2.0;
  o.max_retries = 0;
  auto c = ChatClient::Create(o);
  GIST_CHECK(c.has_value(), "client");
  return *std::move(c);
}

// A server that answers every request with `content`.
LoopbackServer::Handler Always(std::string content) {
  return [content](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{200, ChatCompletion(content)};
  };
}

TEST(Prompts, EveryShippedPromptLoadsWithItsVersion) {
  for (const char* f : {"labeler_v1",
                        "zones_v1",
                        "search_v1",
                        "instructions_v1",
                        "judge_v1",
                        "navcomposer_v1"}) {
    auto p = LoadPrompt(f);
    ASSERT_TRUE(p) << p.error().message;
    EXPECT_EQ(p->version, 1) << f;
    EXPECT_FALSE(p->system.empty()) << f;
  }
  auto missing = LoadPrompt("nope_v9");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("prompts/nope_v9.json"),
            std::string::npos);
}

TEST(Prompts, FillNamesAMissingPlaceholder) {
  Prompt p;
  p.file = "x_v1";
  EXPECT_EQ(*p.Fill("a {{b}} c", {{"b", "B"}}), "a B c");
  auto bad = p.Fill("{{b}} {{c}}", {{"b", "B"}});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("{{c}}"), std::string::npos);
}

semantic::Mosaic ThreeCellMosaic() {
  semantic::Mosaic m;
  m.index = 7;
  m.image = cv::Mat(60, 60, CV_8UC3, cv::Scalar(255, 255, 255));
  m.crops = {0, 1, 2};
  m.cells = {
      cv::Rect(0, 0, 20, 20), cv::Rect(20, 0, 20, 20), cv::Rect(40, 0, 20, 20)};
  return m;
}

const char* kThreeCells = R"({"cells": [
  {"cell": 0, "is_product": true, "name": "Laxmi Chana Dal", "brand": "Laxmi",
   "packaging": "bag", "category": "Lentils & Pulses", "blurry": false},
  {"cell": 1, "is_product": false, "name": "", "brand": "", "packaging": "",
   "category": "", "blurry": false},
  {"cell": 2, "is_product": true, "name": "Tata Salt", "brand": "Tata",
   "packaging": "box", "category": "Salt", "blurry": true}]})";

TEST(LlmLabeler, LabelsEveryCellFromTheMosaicImage) {
  LoopbackServer server(Always(kThreeCells));
  auto client = ClientFor(server);
  LlmLabeler labeler(client.get());
  EXPECT_EQ(labeler.name(), "llm:test-vlm/labeler_v1");
  const semantic::Mosaic m = ThreeCellMosaic();
  auto labels = labeler.Label({&m, {}});
  ASSERT_TRUE(labels) << labels.error().message;
  ASSERT_EQ(labels->size(), 3u);
  EXPECT_EQ((*labels)[0].name, "Laxmi Chana Dal");
  EXPECT_EQ((*labels)[0].category, "Lentils & Pulses");
  EXPECT_FALSE((*labels)[1].is_product);
  EXPECT_TRUE((*labels)[2].blurry);
  EXPECT_EQ(labeler.calls(), 1);
  EXPECT_TRUE(labeler.failures().empty());
  // The request carries the mosaic as a PNG data URI and the cell count.
  const json body = json::parse(server.received()[0].body);
  const std::string url = body["messages"][1]["content"][1]["image_url"]["url"];
  EXPECT_EQ(url.rfind("data:image/png;base64,iVBOR", 0), 0u);
  EXPECT_NE(UserText(server.received()[0].body).find("(3 crops)"),
            std::string::npos);
}

TEST(LlmLabeler, AMalformedReplyIsARecordedFailureNotAGuess) {
  const std::string wrong_type =
      json::parse(kThreeCells)
          .dump()
          .replace(json::parse(kThreeCells).dump().find("\"Tata\""), 6, "42");
  for (const std::string& bad : {std::string("I see three products"),
                                 std::string(R"({"cells": []})"),
                                 wrong_type}) {
    LoopbackServer server(Always(bad));
    auto client = ClientFor(server);
    LlmLabeler labeler(client.get());
    const semantic::Mosaic m = ThreeCellMosaic();
    auto labels = labeler.Label({&m, {}});
    ASSERT_TRUE(labels) << labels.error().message;
    ASSERT_EQ(labels->size(), 3u);
    for (const auto& l : *labels) EXPECT_FALSE(l.is_product) << bad;
    ASSERT_EQ(labeler.failures().size(), 1u) << bad;
    EXPECT_EQ(labeler.failures()[0].rfind("mosaic 7: ", 0), 0u);
  }
  EXPECT_EQ(ParseLabelReply(wrong_type, 3).error().message,
            "cells[2].brand: must be a string");
}

TEST(LlmLabeler, AFailedRequestIsAnError) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{500, "down"};
  });
  auto client = ClientFor(server);
  LlmLabeler labeler(client.get());
  const semantic::Mosaic m = ThreeCellMosaic();
  auto labels = labeler.Label({&m, {}});
  ASSERT_FALSE(labels);
  EXPECT_NE(labels.error().message.find("labeller, mosaic 7"),
            std::string::npos);
}

metrics::TruthRoute TwoSegmentRoute() {
  metrics::TruthRoute r;
  r.length_m = 14.0;
  r.decision_points = 1;
  r.goal_side = "left";
  metrics::TruthRoute::Segment a, b;
  a.length_m = 11.0;
  b.length_m = 3.0;
  b.turn = "right";
  r.segments = {a, b};
  return r;
}

TEST(LlmJudge, OneRequestPerCriterionWithItsRubric) {
  LoopbackServer server([](const LoopbackServer::Request& r) {
    return LoopbackServer::Reply{
        200,
        ChatCompletion(
            json{{"score", 1 + r.index}, {"reason", "because"}}.dump())};
  });
  auto client = ClientFor(server);
  LlmJudge judge(client.get());
  auto s = judge.Judge(
      "Walk 11 meters, turn right.", "Tata Salt", TwoSegmentRoute());
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(server.requests(), 5);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(s->criteria[k].score, k + 1);
  ASSERT_TRUE(s->avg);
  EXPECT_DOUBLE_EQ(*s->avg, 3.0);
  const auto received = server.received();
  EXPECT_NE(UserText(received[0].body).find("Egocentric clarity"),
            std::string::npos);
  EXPECT_NE(UserText(received[4].body).find("Universal design"),
            std::string::npos);
  EXPECT_NE(UserText(received[0].body).find("Segment 2: turn right"),
            std::string::npos);
}

TEST(LlmJudge, UnparseableScoresAreFailuresNeverAMidpoint) {
  const std::vector<std::string> replies = {R"({"score": 3.5})",
                                            R"({"score": "4"})",
                                            R"({"score": 6})",
                                            "four out of five",
                                            R"({"score": 5, "reason": "ok"})"};
  LoopbackServer server([&](const LoopbackServer::Request& r) {
    return LoopbackServer::Reply{200, ChatCompletion(replies[r.index])};
  });
  auto client = ClientFor(server);
  LlmJudge judge(client.get());
  auto s = judge.Judge("text", "Tata Salt", TwoSegmentRoute());
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->failures, 4);
  for (int k = 0; k < 4; ++k) {
    EXPECT_FALSE(s->criteria[k].score.has_value()) << k;
    EXPECT_FALSE(s->criteria[k].failure.empty()) << k;
  }
  EXPECT_EQ(s->criteria[4].score, 5);
  EXPECT_FALSE(s->avg.has_value());
  const json j = ToJson(*s);
  EXPECT_TRUE(j["ego"].is_null());
  EXPECT_TRUE(j["avg"].is_null());
  EXPECT_EQ(j["universal"], 5);
}

// A 20×10 grid at 0.1 m with a shelf along its bottom row, a
// straight-then-left route with a branch it does not take, one landmark.
struct RouteFixture {
  map::OccupancyGrid grid{
      20, 10, 0.1, Eigen::Vector2d::Zero(), map::Cell::kFree};
  topology::Graph graph;
  instructions::RoutePrompt prompt;
  RouteFixture() {
    const int a = graph.AddNode({0.1, 0.5}, topology::NodeKind::kEndpoint);
    const int b = graph.AddNode({1.5, 0.5}, topology::NodeKind::kTurn);
    const int c = graph.AddNode({1.5, 0.9}, topology::NodeKind::kEndpoint);
    const int d = graph.AddNode({1.9, 0.5}, topology::NodeKind::kEndpoint);
    graph.AddEdge(a, b);
    graph.AddEdge(b, c);
    graph.AddEdge(b, d);  // a branch the route does not take
    for (int col = 0; col < 20; ++col) grid.set(col, 0, map::Cell::kOccupied);
    auto& r = prompt.route;
    r.status = routing::RouteStatus::kOk;
    r.start_m = {0.1, 0.5};
    r.goal_m = {1.5, 0.9};
    r.path_m = {{0.1, 0.5}, {1.5, 0.5}, {1.5, 0.9}};
    routing::RouteSegment s1, s2;
    s1.length_m = 1.4;
    s2.turn = routing::Turn::kLeft;
    s2.turn_angle_deg = 90;
    s2.length_m = 0.4;
    s2.heading_deg = 90;
    r.segments = {s1, s2};
    r.goal_side = routing::GoalSide::kLeft;
    instructions::Landmark l;
    l.category = "Pickles";
    l.segment = 0;
    l.along_m = 0.7;
    l.side = routing::Side::kRight;
    l.position_m = {0.8, 0.2};
    prompt.landmarks = {l};
    prompt.target = "Mother's Recipe Pickle";
    prompt.target_zone = "Pickles & chutneys";
  }
};

TEST(LlmLanguageModel, SendsSegmentsLandmarksAndTheAnnotatedImage) {
  LoopbackServer server(Always(
      R"({"instructions": "Walk about 1 meter, then turn left. It is on your left."})"));
  auto client = ClientFor(server);
  RouteFixture f;
  LlmLanguageModel writer(client.get(), &f.grid, &f.graph);
  EXPECT_EQ(writer.name(), "llm:test-vlm/instructions_v1/full");
  auto text = writer.Write(f.prompt);
  ASSERT_TRUE(text) << text.error().message;
  EXPECT_EQ(*text, "Walk about 1 meter, then turn left. It is on your left.");
  const std::string user = UserText(server.received()[0].body);
  EXPECT_NE(user.find("Segment 2: turn left (90 degrees), then walk 0.4 m."),
            std::string::npos)
      << user;
  EXPECT_NE(user.find("Landmark 1: Pickles, on your right"), std::string::npos);
  EXPECT_NE(user.find("Target: Mother's Recipe Pickle, in the Pickles"),
            std::string::npos);
  const json body = json::parse(server.received()[0].body);
  EXPECT_EQ(body["messages"][1]["content"].size(), 2u);  // text + image
  EXPECT_EQ(writer.cardinal_replies(), 0);
}

TEST(LlmNavComposerSummarizer, SendsTheTraceAndTheTargetOnly) {
  LoopbackServer server(Always(
      R"({"instructions": "Walk past the cart and turn right; the Ghee is on your right."})"));
  auto client = ClientFor(server);
  LlmNavComposerSummarizer s(client.get());
  EXPECT_EQ(s.name(), "llm:test-vlm/navcomposer_v1");
  const std::string trace =
      "Step 1: walk forward. Objects: shopping cart (on your left).\n"
      "Step 2: stop. Target: Ghee (on your right).\n";
  auto text = s.Summarize(trace, "Ghee");
  ASSERT_TRUE(text) << text.error().message;
  EXPECT_EQ(*text,
            "Walk past the cart and turn right; the Ghee is on your right.");
  const std::string user = UserText(server.received()[0].body);
  EXPECT_NE(user.find(trace), std::string::npos) << user;
  EXPECT_NE(user.find("looking for: Ghee."), std::string::npos) << user;
  // No map image: NavComposer has none.
  const json body = json::parse(server.received()[0].body);
  EXPECT_EQ(body["messages"][1]["content"].size(), 1u);
}

TEST(LlmNavComposerSummarizer, AMalformedReplyIsAParseErrorNamingThePrompt) {
  LoopbackServer server(Always(R"({"text": "Go."})"));
  auto client = ClientFor(server);
  LlmNavComposerSummarizer s(client.get());
  auto text = s.Summarize("Step 1: stop.\n", "Ghee");
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, ErrorCode::kParse);
  EXPECT_NE(text.error().message.find("navcomposer_v1"), std::string::npos)
      << text.error().message;
  EXPECT_FALSE(s.Summarize("", "Ghee"));
}

TEST(LlmLanguageModel, VisualAblationsChangeImageAndText) {
  LoopbackServer server(Always(R"({"instructions": "Head north."})"));
  auto client = ClientFor(server);
  RouteFixture f;
  std::vector<cv::Mat> images;
  for (VisualInput v : {VisualInput::kFull,
                        VisualInput::kTopologyOnly,
                        VisualInput::kMapOnly,
                        VisualInput::kTextOnly,
                        VisualInput::kNaiveMap}) {
    LlmLanguageModel writer(client.get(), &f.grid, &f.graph, v);
    auto text = writer.Write(f.prompt);
    ASSERT_TRUE(text) << text.error().message;
    EXPECT_EQ(writer.cardinal_replies(), 1);  // "north" is flagged
    images.push_back(writer.Image(f.prompt));
    auto inputs = writer.Inputs(f.prompt);
    ASSERT_TRUE(inputs);
    const bool naive = v == VisualInput::kNaiveMap;
    EXPECT_EQ(inputs->find("Segment 1") == std::string::npos, naive);
    EXPECT_EQ(inputs->find("Pickles,") == std::string::npos, naive);
  }
  EXPECT_TRUE(images[3].empty());  // text only: no image
  for (int i : {0, 1, 2, 4}) ASSERT_FALSE(images[i].empty()) << i;
  // Every image differs from every other (graph, occupancy, route drawn).
  for (int i : {0, 1, 2, 4})
    for (int j : {0, 1, 2, 4})
      if (i < j) {
        EXPECT_GT(cv::norm(images[i], images[j], cv::NORM_L1), 0);
      }
  // Text only sends no image part.
  const auto received = server.received();
  EXPECT_EQ(json::parse(received[3].body)["messages"][1]["content"].size(), 1u);
  EXPECT_TRUE(HasCardinalWord("go North-east"));
  EXPECT_FALSE(HasCardinalWord("the Eastern masala, on your left"));  // a brand
}

TEST(LlmLanguageModel, MalformedReplyIsAParseError) {
  LoopbackServer server(Always(R"({"text": "Walk."})"));
  auto client = ClientFor(server);
  RouteFixture f;
  LlmLanguageModel writer(client.get(), &f.grid, &f.graph);
  auto text = writer.Write(f.prompt);
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, ErrorCode::kParse);
}

const semantic::Ontology& DefaultOntology() {
  static const semantic::Ontology onto = [] {
    auto o = semantic::Ontology::Load(semantic::Ontology::DefaultPath());
    GIST_CHECK(o.has_value(), "ontology");
    return *std::move(o);
  }();
  return onto;
}

semantic::ProductLabel Label(std::string name, std::string category) {
  semantic::ProductLabel l;
  l.name = std::move(name);
  l.category = std::move(category);
  return l;
}

TEST(LlmZoneAssigner, AsksOncePerLabelAndChecksTheZoneId) {
  LoopbackServer server([](const LoopbackServer::Request& r) {
    const std::string user = UserText(r.body);
    if (user.find("Chana") != std::string::npos)
      return LoopbackServer::Reply{
          200, ChatCompletion(R"({"zone": "lentils_beans_pulses"})")};
    if (user.find("Mystery") != std::string::npos)
      return LoopbackServer::Reply{200,
                                   ChatCompletion(R"({"zone": "moon_aisle"})")};
    return LoopbackServer::Reply{200, ChatCompletion("no idea")};
  });
  auto client = ClientFor(server);
  LlmZoneAssigner zones(client.get(), DefaultOntology());
  const auto dal = Label("Laxmi Chana Dal", "Lentils & Pulses");
  EXPECT_EQ(zones.ZoneOf(dal), "lentils_beans_pulses");
  EXPECT_EQ(zones.ZoneOf(dal), "lentils_beans_pulses");
  EXPECT_EQ(server.requests(), 1);  // remembered
  EXPECT_NE(UserText(server.received()[0].body).find("spices: "),
            std::string::npos);  // the zone list is in the prompt
  EXPECT_EQ(zones.ZoneOf(Label("Mystery Thing", "?")), "");
  EXPECT_EQ(zones.ZoneOf(Label("Other", "?")), "");
  ASSERT_EQ(zones.failures().size(), 2u);
  EXPECT_NE(zones.failures()[0].find("moon_aisle"), std::string::npos);
  EXPECT_TRUE(zones.errors().empty());
  semantic::ProductLabel none;
  none.is_product = false;
  EXPECT_EQ(zones.ZoneOf(none), "");
  EXPECT_EQ(server.requests(), 3);
}

TEST(LlmZoneAssigner, AFailedRequestIsRecordedAsAnError) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{404, "no such model"};
  });
  auto client = ClientFor(server);
  LlmZoneAssigner zones(client.get(), DefaultOntology());
  EXPECT_EQ(zones.ZoneOf(Label("Laxmi Chana Dal", "dal")), "");
  ASSERT_EQ(zones.errors().size(), 1u);
  EXPECT_NE(zones.errors()[0].find("HTTP 404"), std::string::npos);
}

std::vector<semantic::Product> ThreeProducts() {
  std::vector<semantic::Product> ps(3);
  const char* names[] = {"Laxmi Chana Dal", "Swad Basmati Rice", "Tata Salt"};
  for (int i = 0; i < 3; ++i) {
    ps[i].id = i;
    ps[i].label = Label(names[i], "");
    ps[i].sharp = true;
    ps[i].position_m = {1.0 + i, 2.0};
    ps[i].access_m = {1.0 + i, 1.5};
  }
  return ps;
}

TEST(LlmSearch, HitsAndTargetsFromTheModelsChoice) {
  LoopbackServer server(Always(R"({"intent": "product", "dish": "",
    "ingredients": [],
    "exact": [{"name": "Swad Basmati Rice", "reason": "basmati rice"}],
    "alternative": [{"name": "Golden Rice", "reason": "invented"}],
    "related": [{"name": "Laxmi Chana Dal", "reason": "also a staple"}]})"));
  auto client = ClientFor(server);
  semantic::ProductSearch offline(DefaultOntology(), ThreeProducts());
  LlmSearch search(client.get(), offline);
  auto a = search.Search("basmtai rice");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->status, semantic::SearchStatus::kFound);
  ASSERT_EQ(a->hits.size(), 2u);
  EXPECT_EQ(a->hits[0].name, "Swad Basmati Rice");
  EXPECT_EQ(a->hits[0].hit_class, semantic::HitClass::kExact);
  EXPECT_EQ(a->hits[1].hit_class, semantic::HitClass::kRelated);
  ASSERT_EQ(a->targets.size(), 1u);
  EXPECT_EQ(a->targets[0].kind, semantic::TargetKind::kProduct);
  EXPECT_EQ(a->targets[0].position_m, Eigen::Vector2d(2.0, 1.5));
  ASSERT_EQ(a->notes.size(), 1u);  // the invented name
  EXPECT_NE(a->notes[0].find("Golden Rice"), std::string::npos);
  const std::string user = UserText(server.received()[0].body);
  EXPECT_NE(user.find("Tata Salt\n"), std::string::npos);
}

TEST(LlmSearch, DishesGetATargetPerIngredient) {
  LoopbackServer server(Always(R"({"intent": "dish", "dish": "dal chawal",
    "ingredients": ["dal", "rice", "ghee"],
    "exact": [{"name": "Laxmi Chana Dal", "reason": "dal", "ingredient": "dal"},
              {"name": "Swad Basmati Rice", "reason": "rice",
               "ingredient": "rice"}],
    "alternative": [], "related": []})"));
  auto client = ClientFor(server);
  semantic::ProductSearch offline(DefaultOntology(), ThreeProducts());
  LlmSearch search(client.get(), offline);
  auto a = search.Search("what do I need for dal chawal");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->intent, semantic::SearchIntent::kDish);
  EXPECT_EQ(a->status, semantic::SearchStatus::kPartial);
  ASSERT_EQ(a->targets.size(), 3u);
  EXPECT_EQ(a->targets[2].kind, semantic::TargetKind::kNone);
}

TEST(LlmSearch, AMalformedReplyIsARecordedNotFound) {
  LoopbackServer server(Always(R"({"intent": "shopping", "dish": "",
    "ingredients": [], "exact": [], "alternative": [], "related": []})"));
  auto client = ClientFor(server);
  semantic::ProductSearch offline(DefaultOntology(), ThreeProducts());
  LlmSearch search(client.get(), offline);
  auto a = search.Search("rice");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->status, semantic::SearchStatus::kNotFound);
  EXPECT_TRUE(a->hits.empty());
  ASSERT_FALSE(a->notes.empty());
  EXPECT_NE(a->notes[0].find("llm failure"), std::string::npos);
}

}  // namespace
}  // namespace gist::models
