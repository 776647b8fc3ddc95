#include "web_server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "harness/http_test_client.h"
#include "harness/tiny_web_map.h"
#include "web_app.h"

// Over real sockets on loopback: the server's answers to slow, many,
// pipelined and malformed clients. Clients are raw sockets, so that each byte
// and its timing is the test's. Waits are bounded (a test that would hang
// fails instead) but nothing asserts how long anything took.
namespace gist::harness {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::Connect;
using test_support::ReadAnswers;
using test_support::ReadSome;
using test_support::ReadUntilClosed;
using test_support::RunningServer;
using test_support::SendAll;

class WebServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("gist_web_server_test_" + std::to_string(::getpid())));
    test_support::WriteTinyWebMap(*dir_);
    auto app = WebApp::Create(*dir_ / "map", {});
    GIST_CHECK(app.has_value(), app ? "" : app.error().message);
    app_ = app->release();
  }
  static void TearDownTestSuite() {
    delete app_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  static ServerLimits SmallLimits() {
    ServerLimits limits;
    limits.threads = 4;
    limits.max_body_bytes = 64 * 1024;
    return limits;
  }

  static fs::path* dir_;
  static WebApp* app_;
};
fs::path* WebServerTest::dir_ = nullptr;
WebApp* WebServerTest::app_ = nullptr;

TEST(ServerLimits, DefaultsValidateAndErrorsNameTheField) {
  EXPECT_TRUE(ServerLimits{}.Validate());
  ServerLimits limits;
  limits.header_timeout_s = 0;
  ASSERT_FALSE(limits.Validate());
  EXPECT_EQ(limits.Validate().error().message,
            "serve.header_timeout_s = 0: must be in (0, 3600]");
  limits = {};
  limits.body_timeout_s = std::nan("");
  ASSERT_FALSE(limits.Validate());
  EXPECT_NE(limits.Validate().error().message.find("serve.body_timeout_s"),
            std::string::npos);
  limits = {};
  limits.idle_timeout_s = -1;
  EXPECT_FALSE(limits.Validate());
  limits = {};
  limits.max_connections_per_address = 0;
  ASSERT_FALSE(limits.Validate());
  EXPECT_EQ(limits.Validate().error().message,
            "serve.max_connections_per_address = 0: must be in [1, 65536]");
  limits = {};
  limits.threads = 257;
  EXPECT_FALSE(limits.Validate());
}

TEST_F(WebServerTest, BindRefusesInvalidLimits) {
  ServerLimits limits;
  limits.write_timeout_s = 0;
  auto bound = WebServer::Bind(*app_, limits, "127.0.0.1", 0);
  ASSERT_FALSE(bound);
  EXPECT_EQ(bound.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bound.error().message.find("serve.write_timeout_s"),
            std::string::npos);
}

// 100 connections trickling their heads (more than three times the worker
// threads) do not keep 8 ordinary requests from being answered: the
// tricklers hold sockets, not threads.
TEST_F(WebServerTest, TricklersDoNotStarveOrdinaryRequests) {
  ServerLimits limits = SmallLimits();
  limits.header_timeout_s = 60;  // the tricklers stay for the whole test
  limits.max_connections_per_address = 1000;
  RunningServer server(*app_, limits);

  std::vector<int> tricklers;
  for (int i = 0; i < 100; ++i) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\nX-Slow: "));
    tricklers.push_back(fd);
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    while (!done.load()) {
      for (int fd : tricklers) SendAll(fd, "a");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });

  const auto deadline = Clock::now() + std::chrono::seconds(20);
  int answered = 0;
  for (int i = 0; i < 8; ++i) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\nHost: t\r\n\r\n"));
    const auto answers = ReadAnswers(fd, 1, deadline);
    if (answers.size() == 1 && answers[0].status == 200) ++answered;
    ::close(fd);
  }
  done.store(true);
  trickle.join();
  EXPECT_EQ(answered, 8);
  // The tricklers were held, not refused or cut.
  const ServerCounters counters = server.counters();
  EXPECT_EQ(counters.connections_accepted, 108);
  EXPECT_EQ(counters.header_timeouts, 0);
  for (int fd : tricklers) ::close(fd);
}

// However steadily its bytes come, a head not complete by the header
// deadline gets 408 and the connection closes.
TEST_F(WebServerTest, TricklerIsCutOffAtTheHeaderDeadline) {
  ServerLimits limits = SmallLimits();
  limits.header_timeout_s = 1;
  RunningServer server(*app_, limits);
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\nX-Slow: "));
  // One byte every 100 ms, ten times more often than an idle timeout of
  // 1 s would allow for, for at most 10 s.
  std::string got;
  bool open = true;
  for (int i = 0; i < 100 && open; ++i) {
    SendAll(fd, "a");
    open = ReadSome(fd, &got, 100);
  }
  EXPECT_FALSE(open) << "still open after 10 s of trickling";
  EXPECT_TRUE(got.starts_with("HTTP/1.1 408 ")) << got;
  EXPECT_NE(got.find("\"error\""), std::string::npos) << got;
  EXPECT_EQ(server.counters().header_timeouts, 1);
  ::close(fd);
}

TEST_F(WebServerTest, SlowBodyIsCutOffAtTheBodyDeadline) {
  ServerLimits limits = SmallLimits();
  limits.body_timeout_s = 1;
  RunningServer server(*app_, limits);
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd,
                      "POST /api/localize HTTP/1.1\r\nContent-Type: "
                      "application/json\r\nContent-Length: 1000\r\n\r\n{"));
  std::string got;
  bool open = true;
  for (int i = 0; i < 100 && open; ++i) {
    SendAll(fd, " ");
    open = ReadSome(fd, &got, 100);
  }
  EXPECT_FALSE(open);
  EXPECT_TRUE(got.starts_with("HTTP/1.1 408 ")) << got;
  EXPECT_EQ(server.counters().body_timeouts, 1);
  ::close(fd);
}

// Four requests in one write: four answers, in the order asked, each the
// app's own answer to that request.
TEST_F(WebServerTest, PipelinedRequestsAreAnsweredInOrder) {
  RunningServer server(*app_, SmallLimits());
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(
      fd,
      "GET /api/route?to=Laxmi%20Chana%20Dal HTTP/1.1\r\nHost: t\r\n\r\n"
      "GET /nowhere HTTP/1.1\r\nHost: t\r\n\r\n"
      "POST /api/search HTTP/1.1\r\nContent-Length: 5\r\n\r\nhello"
      "GET /api/search?q=basmati+rice HTTP/1.1\r\nHost: t\r\n\r\n"));
  const auto answers =
      ReadAnswers(fd, 4, Clock::now() + std::chrono::seconds(20));
  ASSERT_EQ(answers.size(), 4u);
  WebRequest route{.path = "/api/route", .params = {{"to", "Laxmi Chana Dal"}}};
  WebRequest nowhere{.path = "/nowhere"};
  WebRequest post{.method = "POST", .path = "/api/search", .body = "hello"};
  WebRequest search{.path = "/api/search", .params = {{"q", "basmati rice"}}};
  const std::vector<WebResponse> expected = {app_->Handle(route),
                                             app_->Handle(nowhere),
                                             app_->Handle(post),
                                             app_->Handle(search)};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(answers[i].status, expected[i].status) << i;
    EXPECT_EQ(answers[i].body, expected[i].body) << i;
  }
  EXPECT_EQ(answers[0].status, 200);
  EXPECT_EQ(answers[1].status, 404);
  EXPECT_EQ(answers[2].status, 405);
  EXPECT_EQ(answers[3].status, 200);
  ::close(fd);
}

TEST_F(WebServerTest, NegativeContentLengthIsABadRequest) {
  RunningServer server(*app_, SmallLimits());
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd,
                      "POST /api/localize HTTP/1.1\r\nContent-Length: "
                      "-5\r\n\r\nhello"));
  const auto answers =
      ReadAnswers(fd, 1, Clock::now() + std::chrono::seconds(10));
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_EQ(answers[0].status, 400);
  EXPECT_TRUE(answers[0].HasField("Connection: close"));
  EXPECT_TRUE(answers[0].HasField("Content-Type: application/json"));
  EXPECT_NE(answers[0].body.find("Content-Length"), std::string::npos);
  ::close(fd);
}

// 413 from the Content-Length alone: the body is never sent here.
TEST_F(WebServerTest, BodyOverTheLimitIsRefusedBeforeItIsRead) {
  RunningServer server(*app_, SmallLimits());
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd,
                      "POST /api/localize HTTP/1.1\r\nContent-Type: "
                      "image/jpeg\r\nContent-Length: 1000000\r\n\r\n"));
  const auto answers =
      ReadAnswers(fd, 1, Clock::now() + std::chrono::seconds(10));
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_EQ(answers[0].status, 413);
  EXPECT_NE(answers[0].body.find("\"error\""), std::string::npos);
  ::close(fd);
}

// The answer waits for the body only after "100 Continue" (as curl sends
// large bodies).
TEST_F(WebServerTest, ExpectContinueGetsOneHundredThenTheAnswer) {
  RunningServer server(*app_, SmallLimits());
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd,
                      "POST /api/search HTTP/1.1\r\nExpect: 100-continue\r\n"
                      "Content-Length: 5\r\n\r\n"));
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  std::string got;
  while (got.find("\r\n\r\n") == std::string::npos && Clock::now() < deadline)
    ASSERT_TRUE(ReadSome(fd, &got, 50));
  EXPECT_EQ(got, "HTTP/1.1 100 Continue\r\n\r\n");
  ASSERT_TRUE(SendAll(fd, "hello"));
  const auto answers = ReadAnswers(fd, 1, deadline);
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_EQ(answers[0].status, 405);
  ::close(fd);
}

// Keep-alive, HEAD, and the headers every answer carries.
TEST_F(WebServerTest, KeepAliveAnswersCarryTheSecurityHeaders) {
  RunningServer server(*app_, SmallLimits());
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\n\r\n"));
  auto a = ReadAnswers(fd, 1, deadline);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].status, 200);
  EXPECT_TRUE(a[0].HasField("X-Content-Type-Options: nosniff"));
  EXPECT_TRUE(a[0].HasField("Referrer-Policy: no-referrer"));
  EXPECT_TRUE(a[0].HasField(
      "Content-Security-Policy: default-src 'self'; img-src 'self' data:; "
      "frame-ancestors 'none'; base-uri 'none'; form-action 'self'"));
  EXPECT_TRUE(a[0].HasField("Cache-Control: no-store"));
  EXPECT_FALSE(a[0].HasField("Connection: close"));

  // The same connection: the page (not JSON: cacheable), then HEAD.
  ASSERT_TRUE(SendAll(fd, "GET / HTTP/1.1\r\n\r\n"));
  a = ReadAnswers(fd, 1, deadline);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].status, 200);
  EXPECT_NE(a[0].head.find("Content-Type: text/html"), std::string::npos);
  EXPECT_FALSE(a[0].HasField("Cache-Control: no-store"));
  const size_t page_bytes = a[0].body.size();
  ASSERT_GT(page_bytes, 0u);
  ASSERT_TRUE(SendAll(fd, "HEAD / HTTP/1.1\r\nConnection: close\r\n\r\n"));
  std::string rest = ReadUntilClosed(fd, deadline);
  const size_t end = rest.find("\r\n\r\n");
  ASSERT_NE(end, std::string::npos) << rest;
  EXPECT_TRUE(rest.starts_with("HTTP/1.1 200 "));
  EXPECT_NE(rest.find("Content-Length: " + std::to_string(page_bytes)),
            std::string::npos);
  EXPECT_EQ(rest.size(), end + 4);  // no body, then closed
  ::close(fd);
}

// One address holds at most max_connections_per_address connections; the
// next gets 429, other addresses are served, and a closed one frees its
// place. (127.0.0.2 is another client: all of 127/8 is loopback.)
TEST_F(WebServerTest, ConnectionsPerAddressAreCapped) {
  ServerLimits limits = SmallLimits();
  limits.max_connections_per_address = 4;
  limits.header_timeout_s = 60;
  RunningServer server(*app_, limits);
  std::vector<int> held;
  for (int i = 0; i < 4; ++i) {
    const int fd = Connect(server.port(), "127.0.0.2");
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\n"));  // and no more
    held.push_back(fd);
  }
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  const int extra = Connect(server.port(), "127.0.0.2");
  ASSERT_GE(extra, 0);
  const std::string refused = ReadUntilClosed(extra, deadline);
  EXPECT_TRUE(refused.starts_with("HTTP/1.1 429 ")) << refused;
  EXPECT_NE(refused.find("\"error\""), std::string::npos);
  ::close(extra);
  EXPECT_EQ(server.counters().refused_per_address, 1);

  const int other = Connect(server.port(), "127.0.0.1");
  ASSERT_GE(other, 0);
  ASSERT_TRUE(SendAll(other, "GET /api/map HTTP/1.1\r\n\r\n"));
  const auto answers = ReadAnswers(other, 1, deadline);
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_EQ(answers[0].status, 200);
  ::close(other);

  // Once one of the four closes, the address is served again (the server
  // sees the close on its next turn: retried within the deadline).
  ::close(held.back());
  held.pop_back();
  bool served = false;
  while (!served && Clock::now() < deadline) {
    const int again = Connect(server.port(), "127.0.0.2");
    ASSERT_GE(again, 0);
    SendAll(again, "GET /api/map HTTP/1.1\r\n\r\n");
    const auto a = ReadAnswers(again, 1, deadline);
    served = a.size() == 1 && a[0].status == 200;
    ::close(again);
  }
  EXPECT_TRUE(served);
  for (int fd : held) ::close(fd);
}

TEST_F(WebServerTest, ConnectionsBeyondTheCapGetServiceUnavailable) {
  ServerLimits limits = SmallLimits();
  limits.max_connections = 3;
  RunningServer server(*app_, limits);
  std::vector<int> held;
  for (int i = 0; i < 3; ++i) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /api/map HTTP/1.1\r\n"));
    held.push_back(fd);
  }
  // Accepted in the order they connected: the fourth is one too many.
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  const int extra = Connect(server.port());
  ASSERT_GE(extra, 0);
  const std::string refused = ReadUntilClosed(extra, deadline);
  EXPECT_TRUE(refused.starts_with("HTTP/1.1 503 ")) << refused;
  EXPECT_EQ(server.counters().refused_capacity, 1);
  ::close(extra);
  for (int fd : held) ::close(fd);
}

TEST_F(WebServerTest, MalformedAndOversizedHeadsGetJsonErrors) {
  RunningServer server(*app_, SmallLimits());
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  const std::vector<std::pair<std::string, int>> cases = {
      {"GARBAGE\r\n\r\n", 400},
      {"GET / HTTP/3.0\r\n\r\n", 505},
      {"GET /" + std::string(20000, 'x') + " HTTP/1.1\r\n\r\n", 414},
      {"GET / HTTP/1.1\r\nX: " + std::string(70000, 'x') + "\r\n\r\n", 431},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 501},
  };
  for (const auto& [request, status] : cases) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    SendAll(fd, request);
    const auto a = ReadAnswers(fd, 1, deadline);
    ASSERT_EQ(a.size(), 1u) << status;
    EXPECT_EQ(a[0].status, status);
    EXPECT_NE(a[0].body.find("\"error\""), std::string::npos);
    EXPECT_TRUE(a[0].HasField("X-Content-Type-Options: nosniff"));
    ::close(fd);
  }
}

TEST_F(WebServerTest, SecondServerCannotBindTheSamePort) {
  RunningServer server(*app_, SmallLimits());
  auto second =
      WebServer::Bind(*app_, SmallLimits(), "127.0.0.1", server.port());
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::kIo);
  EXPECT_NE(second.error().message.find("cannot bind"), std::string::npos);
}

}  // namespace
}  // namespace gist::harness
