#include "web_app.h"

#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <atomic>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "gist/capture/capture.h"
#include "gist/semantic/product_map.h"
#include "web_server.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

// A one-frame capture (no ground truth), a 4 m × 2 m free grid with a shelf
// along its top, a one-edge graph and two mapped products: the smallest
// bundle gist serve answers on.
class WebAppTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("gist_web_app_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    capture::Intrinsics k{700, 700, 480, 360, 960, 720};
    auto writer = capture::CaptureWriter::Create(*dir_ / "cap", k, {});
    ASSERT_TRUE(writer.has_value());
    cv::Mat depth(capture::kDepthHeight,
                  capture::kDepthWidth,
                  CV_16UC1,
                  cv::Scalar(1500));
    ASSERT_TRUE(writer->WriteFrame(0, {}, depth, {}));
    capture::Frame f;
    f.id = capture::FrameId(0);
    f.world_T_camera.translation() = Eigen::Vector3d(0.3, 0, -0.8);
    ASSERT_TRUE(writer->Finish({f}, {}));
    auto cap = capture::Capture::Open(*dir_ / "cap");
    ASSERT_TRUE(cap.has_value());

    map::OccupancyBuild occupancy;
    occupancy.grid = map::OccupancyGrid(80, 40, 0.05, {0, 0}, map::Cell::kFree);
    occupancy.grid.FillBox({0, 1.6}, {4, 2}, map::Cell::kOccupied);
    topology::Topology topology;
    topology.graph.AddEdge(
        topology.graph.AddNode({0.5, 0.8}, topology::NodeKind::kEndpoint),
        topology.graph.AddNode({3.5, 0.8}, topology::NodeKind::kEndpoint));
    semantic::SemanticBuild semantic;
    semantic::Mosaic m;
    m.image = cv::Mat(100, 100, CV_8UC3, cv::Scalar(255, 255, 255));
    semantic.mosaics.push_back(m);
    auto add = [&](const char* name, const char* brand, double x) {
      semantic::Product p;
      p.label = {true, name, brand, "bag", "dal", false};
      p.key = std::string(name) + "|" + brand;
      p.position_m = {x, 1.6};
      p.raw_position_m = {x, 1.7};
      p.access_m = {x, 1.55};
      p.height_m = 1.1;
      p.count = 2;
      p.sharp = true;
      p.id = static_cast<int>(semantic.products.products.size());
      semantic.products.products.push_back(p);
    };
    add("Laxmi Chana Dal", "Laxmi", 2.0);
    add("Swad Basmati Rice", "Swad", 3.2);
    semantic::BindProducts(topology.graph, occupancy.grid, &semantic.products);
    bundle::SemanticPart part{
        &semantic, "classical", "simulated", "simulated", {}};
    fs::create_directories(*dir_ / "map");
    auto written = bundle::WriteMapBundle(*dir_ / "map",
                                          (*dir_ / "cap").string(),
                                          *cap,
                                          {},
                                          occupancy,
                                          topology,
                                          &part);
    ASSERT_TRUE(written) << written.error().message;
    auto app = WebApp::Create(*dir_ / "map", {});
    ASSERT_TRUE(app.has_value()) << app.error().message;
    app_ = app->release();
  }
  static void TearDownTestSuite() {
    delete app_;
    fs::remove_all(*dir_);
    delete dir_;
  }

  static WebResponse Get(
      const std::string& path,
      std::vector<std::pair<std::string, std::string>> params = {}) {
    WebRequest r;
    r.path = path;
    r.params = std::move(params);
    return app_->Handle(r);
  }
  static nlohmann::json Body(const WebResponse& r) {
    return nlohmann::json::parse(r.body);
  }
  // The response is a JSON error with `status` whose message contains `part`.
  static void ExpectError(const WebResponse& r,
                          int status,
                          const std::string& part) {
    EXPECT_EQ(r.status, status) << r.body;
    EXPECT_EQ(r.content_type, "application/json");
    auto j = nlohmann::json::parse(r.body, nullptr, false);
    ASSERT_TRUE(j.is_object()) << r.body;
    ASSERT_TRUE(j.contains("error")) << r.body;
    EXPECT_NE(j["error"].get<std::string>().find(part), std::string::npos)
        << j["error"];
  }

  static fs::path* dir_;
  static WebApp* app_;
};
fs::path* WebAppTest::dir_ = nullptr;
WebApp* WebAppTest::app_ = nullptr;

TEST(IsValidUtf8, AcceptsWellFormedAndRejectsMalformed) {
  EXPECT_TRUE(IsValidUtf8(""));
  EXPECT_TRUE(IsValidUtf8("basmati rice"));
  EXPECT_TRUE(IsValidUtf8("d\xc4\x81l"));                // ā
  EXPECT_TRUE(IsValidUtf8("\xe0\xa4\xa6\xe0\xa4\xbe"));  // दा
  EXPECT_TRUE(IsValidUtf8("\xf0\x9f\x8d\x9a"));          // 🍚
  EXPECT_FALSE(IsValidUtf8("\xff"));
  EXPECT_FALSE(IsValidUtf8("\x80"));              // lone continuation
  EXPECT_FALSE(IsValidUtf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(IsValidUtf8("\xe0\x80\xaf"));      // overlong '/'
  EXPECT_FALSE(IsValidUtf8("\xed\xa0\x80"));      // surrogate D800
  EXPECT_FALSE(IsValidUtf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_FALSE(IsValidUtf8("ab\xe0\xa4"));        // cut short
  EXPECT_FALSE(IsValidUtf8("\xc3"));
}

TEST_F(WebAppTest, ServesThePageAndItsFilesFromTheBinary) {
  const WebResponse index = Get("/");
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("<html lang=\"en\">"), std::string::npos);
  EXPECT_EQ(Get("/index.html").body, index.body);
  EXPECT_EQ(Get("/app.js").content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(Get("/style.css").content_type, "text/css; charset=utf-8");
  const WebResponse png = Get("/map.png");
  EXPECT_EQ(png.status, 200);
  EXPECT_EQ(png.body.substr(1, 3), "PNG");
}

TEST_F(WebAppTest, PathsOutsideThePageAre404) {
  for (const char* p : {"/../etc/passwd",
                        "/../../../../etc/passwd",
                        "/%2e%2e/etc/passwd",
                        "/etc/passwd",
                        "/app.js/../../map/map.json",
                        "/map.json",
                        "/occupancy.pgm",
                        "//index.html",
                        "/api/../index.html",
                        "/api/nothing"})
    ExpectError(Get(p), 404, "not found");
}

TEST_F(WebAppTest, SearchAnswersAsGistSearchJson) {
  const WebResponse r = Get("/api/search", {{"q", "chana dal"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const nlohmann::json j = Body(r);
  EXPECT_EQ(j["status"], "found");
  ASSERT_FALSE(j["hits"].empty());
  EXPECT_EQ(j["hits"][0]["name"], "Laxmi Chana Dal");
  EXPECT_EQ(j["hits"][0]["class"], "exact");
  EXPECT_FALSE(j["hits"][0]["reason"].get<std::string>().empty());
  ASSERT_TRUE(j.contains("route"));
  EXPECT_EQ(j["route"]["status"], "ok");
  // The walk starts at the capture's first pose (x, −z of the camera).
  EXPECT_NEAR(j["from_m"][0].get<double>(), 0.3, 1e-9);
  EXPECT_NEAR(j["from_m"][1].get<double>(), 0.8, 1e-9);
}

TEST_F(WebAppTest, MapInfoGivesTheGridFrameAndStart) {
  const WebResponse r = Get("/api/map");
  ASSERT_EQ(r.status, 200) << r.body;
  const nlohmann::json j = Body(r);
  EXPECT_EQ(j["width"], 80);
  EXPECT_EQ(j["height"], 40);
  EXPECT_DOUBLE_EQ(j["resolution_m"].get<double>(), 0.05);
  EXPECT_EQ(j["products"], 2);
  EXPECT_NE(j["start"]["source"].get<std::string>().find("first pose"),
            std::string::npos);
}

TEST_F(WebAppTest, RouteGivesInstructionsAsSteps) {
  const WebResponse r = Get("/api/route", {{"to", "Swad Basmati Rice"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const nlohmann::json j = Body(r);
  EXPECT_EQ(j["target"]["name"], "Swad Basmati Rice");
  EXPECT_EQ(j["route"]["status"], "ok");
  EXPECT_GE(j["route"]["path_m"].size(), 2u);
  ASSERT_TRUE(j["steps"].is_array());
  ASSERT_FALSE(j["steps"].empty());
  std::string joined;
  for (const auto& s : j["steps"])
    joined += (joined.empty() ? "" : " ") + s.get<std::string>();
  EXPECT_EQ(joined, j["instruction"].get<std::string>());
}

TEST_F(WebAppTest, RouteFromAGivenPoint) {
  const WebResponse r =
      Get("/api/route", {{"to", "Laxmi Chana Dal"}, {"from", "3.5,0.8"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NEAR(Body(r)["start"]["position_m"][0].get<double>(), 3.5, 1e-9);
}

TEST_F(WebAppTest, MissingUnknownAndRepeatedParametersAre400) {
  ExpectError(Get("/api/search"), 400, "missing parameter q");
  ExpectError(Get("/api/route"), 400, "missing parameter to");
  ExpectError(Get("/api/search", {{"q", "dal"}, {"x", "1"}}),
              400,
              "unknown parameter 'x'");
  ExpectError(
      Get("/api/search", {{"q", "dal"}, {"q", "rice"}}), 400, "given twice");
  ExpectError(Get("/api/route", {{"to", "dal"}, {"from", "here"}}),
              400,
              "from: must be X,Y");
  ExpectError(Get("/api/route", {{"to", "dal"}, {"from", "nan,1"}}),
              400,
              "from: must be X,Y");
  ExpectError(Get("/api/search", {{"q", "!!!"}}), 400, "parameter q:");
}

TEST_F(WebAppTest, HugeAndMalformedQueriesAre400) {
  ExpectError(Get("/api/search", {{"q", std::string(1025, 'a')}}),
              400,
              "1025 bytes, at most 1024");
  ExpectError(Get("/api/route", {{"to", std::string(100000, 'a')}}),
              400,
              "at most 1024");
  ExpectError(Get("/api/search", {{"q", "dal\xff"}}), 400, "not valid UTF-8");
  ExpectError(Get("/api/search", {{"q", "\xc0\xaf"}}), 400, "not valid UTF-8");
  ExpectError(Get("/api/search", {{"q\xff", "dal"}}), 400, "not valid UTF-8");
  // Valid non-ASCII is an answer (search ignores the non-ASCII letters).
  EXPECT_EQ(Get("/api/search", {{"q", "d\xc4\x81l chana"}}).status, 200);
}

TEST_F(WebAppTest, NoTargetIs404AndWrongMethodsAre405) {
  ExpectError(Get("/api/route", {{"to", "xqzvbnm wqrtp"}}), 404, "to:");
  WebRequest post;
  post.method = "POST";
  post.path = "/api/search";
  ExpectError(app_->Handle(post), 405, "takes GET");
  post.path = "/";
  ExpectError(app_->Handle(post), 405, "GET");
  WebRequest get;
  get.path = "/api/localize";
  ExpectError(app_->Handle(get), 405, "takes POST");
}

TEST_F(WebAppTest, LocalizeRefusesWhatItCannotRead) {
  WebRequest r;
  r.method = "POST";
  r.path = "/api/localize";
  r.content_type = "text/plain";
  r.body = "hello";
  ExpectError(app_->Handle(r), 415, "must be image/jpeg");
  r.content_type = "image/jpeg";
  ExpectError(app_->Handle(r), 400, "not a JPEG or PNG");
  r.content_type = "application/json";
  r.body = "{\"image_base64\": \"***\"}";
  ExpectError(app_->Handle(r), 400, "not base64");
  r.body = "{\"frame\": 0, \"extra\": 1}";
  ExpectError(app_->Handle(r), 400, "unknown key");
  r.body = "[1]";
  ExpectError(app_->Handle(r), 400, "not a JSON object");
  r.body = "{}";
  ExpectError(app_->Handle(r), 400, "exactly one of");
}

TEST_F(WebAppTest, APostedPhotoHasNoLabelsWithoutALabeller) {
  cv::Mat photo(48, 64, CV_8UC3, cv::Scalar(40, 120, 200));
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", photo, jpeg));
  WebRequest r;
  r.method = "POST";
  r.path = "/api/localize";
  r.content_type = "image/jpeg";
  r.body.assign(jpeg.begin(), jpeg.end());
  const WebResponse w = app_->Handle(r);
  ExpectError(w, 422, "no labels: a 64x48 frame");
  EXPECT_EQ(Body(w)["status"], "no_labels");
}

TEST_F(WebAppTest, LocalizingACaptureFrameWithoutPerceptionIs503) {
  WebRequest r;
  r.method = "POST";
  r.path = "/api/localize";
  r.content_type = "application/json";
  r.body = "{\"frame\": 0}";
  ExpectError(app_->Handle(r), 503, "no detector or labeller");
}

TEST(WebAppOptions, ValidateNamesTheField) {
  WebApp::Options o;
  EXPECT_TRUE(o.Validate());
  o.max_results = 0;
  ASSERT_FALSE(o.Validate());
  EXPECT_EQ(o.Validate().error().message,
            "serve.max_results = 0: must be in [1, 100]");
  o = {};
  o.max_param_bytes = 8;
  ASSERT_FALSE(o.Validate());
  EXPECT_NE(o.Validate().error().message.find("serve.max_param_bytes"),
            std::string::npos);
}

// Over a real socket on an ephemeral loopback port: hostile requests get
// 4xx and the server keeps answering, also under concurrent load.
TEST_F(WebAppTest, ServerOnLoopbackSurvivesHostileRequests) {
  httplib::Server server;
  ServerLimits limits;
  limits.max_body_bytes = 64 * 1024;
  limits.threads = 4;
  MountWebApp(*app_, limits, &server);
  const int port = server.bind_to_any_port("127.0.0.1");
  ASSERT_GT(port, 0);
  std::thread listener([&] { server.listen_after_bind(); });
  while (!server.is_running())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));

  // The port is this server's alone (no SO_REUSEPORT).
  {
    httplib::Server second;
    MountWebApp(*app_, limits, &second);
    EXPECT_FALSE(second.bind_to_port("127.0.0.1", port));
  }

  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10, 0);
  auto ok = client.Get("/api/search?q=basmati%20rice");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(ok->get_header_value("X-Content-Type-Options"), "nosniff");

  auto status = [&](httplib::Result r) { return r ? r->status : -1; };
  EXPECT_EQ(status(client.Get("/../../etc/passwd")), 404);
  EXPECT_EQ(status(client.Get("/%2e%2e/%2e%2e/etc/passwd")), 404);
  EXPECT_EQ(status(client.Get("/api/search?q=%ff%fe")), 400);
  EXPECT_EQ(status(client.Get("/api/search")), 400);
  EXPECT_EQ(status(client.Get("/api/route?to=")), 400);
  EXPECT_EQ(status(client.Get("/api/search?q=" + std::string(2000, 'x'))), 400);
  // Longer than httplib's request-line limit (8 kB): refused by httplib.
  const auto huge = client.Get("/api/search?q=" + std::string(20000, 'x'));
  ASSERT_TRUE(huge);
  EXPECT_GE(huge->status, 400);
  EXPECT_LT(huge->status, 500);
  EXPECT_NE(huge->body.find("\"error\""), std::string::npos);
  // A body over the limit: 413 before it is read.
  const auto big =
      client.Post("/api/localize", std::string(128 * 1024, 'x'), "image/jpeg");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  EXPECT_NE(big->body.find("\"error\""), std::string::npos);

  // Concurrent clients: every answer equals the single-threaded one.
  const std::string expected =
      client.Get("/api/route?to=Laxmi%20Chana%20Dal")->body;
  std::atomic<int> mismatches{0};
  std::vector<std::thread> workers;
  for (int t = 0; t < 4; ++t) {
    workers.emplace_back([&] {
      httplib::Client c("127.0.0.1", port);
      for (int i = 0; i < 25; ++i) {
        auto r = c.Get("/api/route?to=Laxmi%20Chana%20Dal");
        if (!r || r->status != 200 || r->body != expected) ++mismatches;
        auto s = c.Get("/api/search?q=%c0%af");
        if (!s || s->status != 400) ++mismatches;
      }
    });
  }
  for (auto& w : workers) w.join();
  EXPECT_EQ(mismatches.load(), 0);

  auto after = client.Get("/api/search?q=chana");
  ASSERT_TRUE(after);
  EXPECT_EQ(after->status, 200);
  server.stop();
  listener.join();
}

}  // namespace
}  // namespace gist::harness
