#include "web_app.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "harness/http_test_client.h"
#include "harness/tiny_web_map.h"
#include "web_server.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

// The smallest bundle gist serve answers on (harness/tiny_web_map.h).
class WebAppTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("gist_web_app_test_" + std::to_string(::getpid())));
    test_support::WriteTinyWebMap(*dir_);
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
  ServerLimits limits;
  limits.max_body_bytes = 64 * 1024;
  limits.threads = 4;
  test_support::RunningServer server(*app_, limits);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  // One request on its own connection: the answer, or status -1.
  auto get = [&](const std::string& target, std::string body = {}) {
    const int fd = test_support::Connect(server.port());
    test_support::Answer a;
    a.status = -1;
    if (fd < 0) return a;
    const std::string method = body.empty() ? "GET" : "POST";
    test_support::SendAll(
        fd,
        method + " " + target + " HTTP/1.1\r\nHost: t\r\n" +
            (body.empty() ? ""
                          : "Content-Type: image/jpeg\r\nContent-Length: " +
                                std::to_string(body.size()) + "\r\n") +
            "\r\n" + body);
    auto answers = test_support::ReadAnswers(fd, 1, deadline);
    ::close(fd);
    return answers.empty() ? a : answers[0];
  };
  auto status = [&](const std::string& target) { return get(target).status; };

  const auto ok = get("/api/search?q=basmati%20rice");
  EXPECT_EQ(ok.status, 200);
  EXPECT_TRUE(ok.HasField("X-Content-Type-Options: nosniff"));

  EXPECT_EQ(status("/../../etc/passwd"), 404);
  EXPECT_EQ(status("/%2e%2e/%2e%2e/etc/passwd"), 404);
  EXPECT_EQ(status("/api/search?q=%ff%fe"), 400);
  EXPECT_EQ(status("/api/search"), 400);
  EXPECT_EQ(status("/api/route?to="), 400);
  EXPECT_EQ(status("/api/search?q=" + std::string(2000, 'x')), 400);
  // Longer than the request-line limit (8 kB): refused by the server.
  const auto huge = get("/api/search?q=" + std::string(20000, 'x'));
  EXPECT_EQ(huge.status, 414);
  EXPECT_NE(huge.body.find("\"error\""), std::string::npos);
  // A body over the limit: 413 before it is read.
  const auto big = get("/api/localize", std::string(128 * 1024, 'x'));
  EXPECT_EQ(big.status, 413);
  EXPECT_NE(big.body.find("\"error\""), std::string::npos);

  // Concurrent keep-alive clients: every answer equals the single-threaded
  // one.
  const std::string expected = get("/api/route?to=Laxmi%20Chana%20Dal").body;
  ASSERT_FALSE(expected.empty());
  std::atomic<int> mismatches{0};
  std::vector<std::thread> workers;
  for (int t = 0; t < 4; ++t) {
    workers.emplace_back([&] {
      const int fd = test_support::Connect(server.port());
      for (int i = 0; i < 25; ++i) {
        test_support::SendAll(
            fd,
            "GET /api/route?to=Laxmi%20Chana%20Dal HTTP/1.1\r\n\r\n"
            "GET /api/search?q=%c0%af HTTP/1.1\r\n\r\n");
        const auto a = test_support::ReadAnswers(fd, 2, deadline);
        if (a.size() != 2 || a[0].status != 200 || a[0].body != expected ||
            a[1].status != 400)
          ++mismatches;
      }
      ::close(fd);
    });
  }
  for (auto& w : workers) w.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(status("/api/search?q=chana"), 200);
}

}  // namespace
}  // namespace gist::harness
