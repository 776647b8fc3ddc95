#include "gist/models/chat_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "models/loopback_server.h"

namespace gist::models {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ChatCompletion;
using testing::LoopbackServer;

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("gist_models_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

ChatOptions FastOptions(const std::string& url) {
  ChatOptions o;
  o.endpoint = url;
  o.model = "test-model";
  o.api_key_env = "GIST_TEST_API_KEY";
  o.timeout_s = 2.0;
  o.max_retries = 2;
  o.backoff_initial_s = 0.01;
  o.backoff_max_s = 0.5;
  return o;
}

ChatRequest Hello() {
  ChatRequest r;
  r.messages = {{"system", {Text("You answer in JSON.")}},
                {"user", {Text("Say hello."), Png(std::string("\x89PNG", 4))}}};
  return r;
}

TEST(ChatClient, SendsTheOpenAiRequestAndReturnsTheContent) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{200, ChatCompletion(R"({"hello": 1})")};
  });
  ::setenv("GIST_TEST_API_KEY", "sk-secret-123", 1);
  auto client = ChatClient::Create(FastOptions(server.url()));
  ASSERT_TRUE(client) << client.error().message;
  auto reply = (*client)->Complete(Hello());
  ::unsetenv("GIST_TEST_API_KEY");
  ASSERT_TRUE(reply) << reply.error().message;
  EXPECT_EQ(reply->content, R"({"hello": 1})");
  EXPECT_FALSE(reply->cached);
  EXPECT_EQ(reply->attempts, 1);
  ASSERT_EQ(server.requests(), 1);
  const auto r = server.received()[0];
  EXPECT_EQ(r.method, "POST");
  EXPECT_EQ(r.path, "/v1/chat/completions");
  bool auth = false;
  for (const auto& h : r.headers)
    auth |= h == "Authorization: Bearer sk-secret-123";
  EXPECT_TRUE(auth);
  const json body = json::parse(r.body);
  EXPECT_EQ(body["model"], "test-model");
  EXPECT_EQ(body["temperature"], 0.0);
  EXPECT_EQ(body["seed"], 1);
  EXPECT_EQ(body["response_format"]["type"], "json_object");
  EXPECT_EQ(body["messages"][0]["content"], "You answer in JSON.");
  EXPECT_EQ(body["messages"][1]["content"][1]["image_url"]["url"],
            "data:image/png;base64,iVBORw==");
  // The key never reaches the options dump or the stats.
  EXPECT_EQ(ToJson((*client)->options()).dump().find("sk-secret"),
            std::string::npos);
}

TEST(ChatClient, NoKeyHeaderWhenTheVariableIsUnset) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{200, ChatCompletion("{}")};
  });
  ::unsetenv("GIST_TEST_API_KEY");
  auto client = ChatClient::Create(FastOptions(server.url() + "/v1/"));
  ASSERT_TRUE(client);
  ASSERT_TRUE((*client)->Complete(Hello()));
  const auto r = server.received()[0];
  EXPECT_EQ(r.path, "/v1/chat/completions");
  for (const auto& h : r.headers)
    EXPECT_EQ(h.find("Authorization"), std::string::npos) << h;
}

TEST(ChatClient, MalformedRepliesAreParseErrorsWithoutRetry) {
  for (const std::string& bad :
       {std::string("not json"),
        std::string(R"({"choices": []})"),
        std::string(R"({"choices": [{"message": {"content": 3}}]})")}) {
    LoopbackServer server([&](const LoopbackServer::Request&) {
      return LoopbackServer::Reply{200, bad};
    });
    auto client = ChatClient::Create(FastOptions(server.url()));
    ASSERT_TRUE(client);
    auto reply = (*client)->Complete(Hello());
    ASSERT_FALSE(reply) << bad;
    EXPECT_EQ(reply.error().code, ErrorCode::kParse);
    EXPECT_NE(reply.error().message.find("/v1/chat/completions"),
              std::string::npos);
    EXPECT_EQ(server.requests(), 1) << bad;
    EXPECT_EQ((*client)->stats().failures, 1);
  }
}

TEST(ChatClient, RetriesA500ThenSucceeds) {
  LoopbackServer server([](const LoopbackServer::Request& r) {
    if (r.index < 2) return LoopbackServer::Reply{500, "overloaded"};
    return LoopbackServer::Reply{200, ChatCompletion("{\"ok\": true}")};
  });
  auto client = ChatClient::Create(FastOptions(server.url()));
  ASSERT_TRUE(client);
  auto reply = (*client)->Complete(Hello());
  ASSERT_TRUE(reply) << reply.error().message;
  EXPECT_EQ(reply->attempts, 3);
  EXPECT_EQ(server.requests(), 3);
  EXPECT_EQ((*client)->stats().retries, 2);
}

TEST(ChatClient, GivesUpAfterMaxRetriesNamingTheStatus) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{503, "{\"error\": \"down\"}"};
  });
  auto client = ChatClient::Create(FastOptions(server.url()));
  ASSERT_TRUE(client);
  auto reply = (*client)->Complete(Hello());
  ASSERT_FALSE(reply);
  EXPECT_NE(reply.error().message.find("HTTP 503"), std::string::npos)
      << reply.error().message;
  EXPECT_NE(reply.error().message.find("3 attempts"), std::string::npos);
  EXPECT_EQ(server.requests(), 3);
}

TEST(ChatClient, HonoursRetryAfterOn429) {
  LoopbackServer server([](const LoopbackServer::Request& r) {
    if (r.index == 0)
      return LoopbackServer::Reply{429, "slow down", {"Retry-After: 0.3"}};
    return LoopbackServer::Reply{200, ChatCompletion("{}")};
  });
  ChatOptions o = FastOptions(server.url());
  o.backoff_initial_s = 0.0;  // the wait can only come from Retry-After
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client);
  const auto t0 = std::chrono::steady_clock::now();
  auto reply = (*client)->Complete(Hello());
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  ASSERT_TRUE(reply) << reply.error().message;
  EXPECT_EQ(server.requests(), 2);
  EXPECT_GE(s, 0.29);  // Retry-After 0.3 s, timer slack 10 ms
}

TEST(ChatClient, OtherClientErrorsFailAtOnce) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{401, "{\"error\": \"bad key\"}"};
  });
  auto client = ChatClient::Create(FastOptions(server.url()));
  ASSERT_TRUE(client);
  auto reply = (*client)->Complete(Hello());
  ASSERT_FALSE(reply);
  EXPECT_NE(reply.error().message.find("HTTP 401"), std::string::npos);
  EXPECT_EQ(server.requests(), 1);
}

TEST(ChatClient, TimesOutAndRetries) {
  LoopbackServer server([](const LoopbackServer::Request& r) {
    if (r.index == 0)
      return LoopbackServer::Reply{200, ChatCompletion("{}"), {}, 1500};
    return LoopbackServer::Reply{200, ChatCompletion("{\"late\": 0}")};
  });
  ChatOptions o = FastOptions(server.url());
  o.timeout_s = 0.25;
  o.max_retries = 0;
  {
    auto client = ChatClient::Create(o);
    ASSERT_TRUE(client);
    auto reply = (*client)->Complete(Hello());
    ASSERT_FALSE(reply);
    EXPECT_NE(reply.error().message.find("timed out after 0.25 s"),
              std::string::npos)
        << reply.error().message;
  }
  // With a retry the second attempt (queued behind the slow one on the
  // one-connection server) is answered once the first is abandoned.
  o.max_retries = 1;
  o.timeout_s = 4.0;  // the first attempt waits ~1.25 s in the queue
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client);
  auto reply = (*client)->Complete(Hello());
  ASSERT_TRUE(reply) << reply.error().message;
  EXPECT_EQ(reply->content, "{\"late\": 0}");
}

TEST(ChatClient, ConnectionRefusedIsAnIoError) {
  int port = 0;
  {
    LoopbackServer server(
        [](const LoopbackServer::Request&) { return LoopbackServer::Reply{}; });
    port = std::stoi(server.url().substr(server.url().rfind(':') + 1));
  }
  ChatOptions o = FastOptions("http://127.0.0.1:" + std::to_string(port));
  o.max_retries = 1;
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client);
  auto reply = (*client)->Complete(Hello());
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error().code, ErrorCode::kIo);
  EXPECT_NE(reply.error().message.find("2 attempts"), std::string::npos);
}

TEST(ChatClient, CacheMakesTheSecondRunFree) {
  const fs::path cache = TempDir("cache");
  LoopbackServer server([](const LoopbackServer::Request& r) {
    return LoopbackServer::Reply{
        200, ChatCompletion("{\"n\": " + std::to_string(r.index) + "}")};
  });
  ChatOptions o = FastOptions(server.url());
  o.cache_dir = cache.string();
  std::string first;
  {
    auto client = ChatClient::Create(o);
    ASSERT_TRUE(client);
    auto reply = (*client)->Complete(Hello());
    ASSERT_TRUE(reply);
    first = reply->content;
    const std::string key = (*client)->CacheKey(Hello());
    EXPECT_EQ(key.size(), 32u);
    EXPECT_TRUE(fs::exists(cache / key.substr(0, 2) / (key + ".json")));
  }
  EXPECT_EQ(server.requests(), 1);
  {
    auto client = ChatClient::Create(o);
    ASSERT_TRUE(client);
    auto reply = (*client)->Complete(Hello());
    ASSERT_TRUE(reply);
    EXPECT_TRUE(reply->cached);
    EXPECT_EQ(reply->content, first);
    EXPECT_EQ((*client)->stats().requests, 0);
    EXPECT_EQ((*client)->stats().cache_hits, 1);
  }
  EXPECT_EQ(server.requests(), 1);  // the second run made no request
  // Another seed is another request.
  o.seed = 2;
  auto client = ChatClient::Create(o);
  ASSERT_TRUE((*client)->Complete(Hello()));
  EXPECT_EQ(server.requests(), 2);
  fs::remove_all(cache);
}

TEST(ChatClient, CacheOnlyFailsClearlyOnAMissAndNeverConnects) {
  const fs::path cache = TempDir("cache_only");
  fs::create_directories(cache);
  ChatOptions o;
  o.model = "test-model";
  o.cache_dir = cache.string();
  o.cache_only = true;  // no endpoint needed
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client) << client.error().message;
  auto reply = (*client)->Complete(Hello());
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error().code, ErrorCode::kFailedPrecondition);
  EXPECT_NE(reply.error().message.find("--llm-cache-only"), std::string::npos);
  EXPECT_NE(reply.error().message.find((*client)->CacheKey(Hello())),
            std::string::npos);
  fs::remove_all(cache);
}

TEST(ChatClient, CorruptCacheEntryIsAnErrorNamingTheFile) {
  const fs::path cache = TempDir("corrupt");
  ChatOptions o = FastOptions("http://127.0.0.1:9");
  o.cache_dir = cache.string();
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client);
  const std::string key = (*client)->CacheKey(Hello());
  fs::create_directories(cache / key.substr(0, 2));
  std::ofstream(cache / key.substr(0, 2) / (key + ".json")) << "{oops";
  auto reply = (*client)->Complete(Hello());
  ASSERT_FALSE(reply);
  EXPECT_NE(reply.error().message.find(key + ".json"), std::string::npos);
  fs::remove_all(cache);
}

TEST(ChatClient, RateLimitSpacesRequests) {
  LoopbackServer server([](const LoopbackServer::Request&) {
    return LoopbackServer::Reply{200, ChatCompletion("{}")};
  });
  ChatOptions o = FastOptions(server.url());
  o.requests_per_second = 10;  // 100 ms apart
  auto client = ChatClient::Create(o);
  ASSERT_TRUE(client);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 4; ++i) ASSERT_TRUE((*client)->Complete(Hello()));
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_GE(s, 0.29);  // 3 gaps of 100 ms, 10 ms timer slack
}

TEST(ChatOptions, JsonRoundTripUnknownKeysAndValidation) {
  ChatOptions o;
  o.endpoint = "http://localhost:8000";
  o.model = "m";
  auto back = ChatOptionsFromJson(ToJson(o), "llm");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  json j = ToJson(o);
  j["temprature"] = 0.5;
  auto bad = ChatOptionsFromJson(j, "llm");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("llm.temprature"), std::string::npos);
  o.timeout_s = 0;
  EXPECT_NE(o.Validate().error().message.find("llm.timeout_s = 0"),
            std::string::npos);
  ChatOptions empty;
  EXPECT_NE(empty.Validate().error().message.find("llm.endpoint"),
            std::string::npos);
}

TEST(Fnv1a128, KnownValues) {
  // The FNV-1a 128 offset basis for "", and the reference value for "a"
  // (from the FNV authors' test vectors).
  EXPECT_EQ(Fnv1a128Hex(""), "6c62272e07bb014262b821756295c58d");
  EXPECT_EQ(Fnv1a128Hex("a"), "d228cb696f1a8caf78912b704e4a8964");
}

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
}

}  // namespace
}  // namespace gist::models
