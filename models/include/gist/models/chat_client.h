// One client for OpenAI-compatible chat-completions endpoints (vLLM,
// llama.cpp server, Ollama, hosted services): text and PNG images in, a JSON
// answer out, with a response cache so that reruns are free and
// byte-identical and a shipped cache reproduces a run without the endpoint.
//
//   ChatOptions o;
//   o.endpoint = "http://127.0.0.1:8000";  // POST
//   {endpoint}/v1/chat/completions o.model = "qwen2.5-vl-7b"; o.cache_dir =
//   "out/map.llm-cache"; GIST_ASSIGN_OR_RETURN(auto client,
//   ChatClient::Create(o)); ChatRequest r; r.messages = {{"system", {Text("You
//   label products.")}},
//                 {"user", {Text("Label the 25 cells."), Png(mosaic_png)}}};
//   GIST_ASSIGN_OR_RETURN(ChatReply reply, client->Complete(r));
//   reply.content;  // the assistant message's text (JSON in JSON mode)
//
// The request body: {"model", "messages" (content parts {"type": "text"} and
// {"type": "image_url", "image_url": {"url": "data:image/png;base64,..."}}),
// "temperature", "seed", "max_tokens", "response_format": {"type":
// "json_object"} when json_mode}. The answer is choices[0].message.content.
//
// Retries: a timeout, a failed connection, HTTP 429 and HTTP 5xx are retried
// up to max_retries times, waiting backoff_initial_s · 2^attempt (at most
// backoff_max_s), or the reply's Retry-After seconds when it gives them (also
// at most backoff_max_s). Any other HTTP status, and a 2xx whose body is not
// a chat completion, fail at once. Rate limit: requests start at least
// 1 / requests_per_second apart (a token bucket holding one token).
//
// API key: read from the environment variable named by api_key_env at each
// request and sent as "Authorization: Bearer ..."; absent or empty, no
// header is sent (local servers need none). The key is never part of an
// error message, the cache, ToJson or the cache key.
//
// Cache: the key is the FNV-1a 128-bit hash of the request body as sent
// (model, messages with their images, temperature, seed, max_tokens,
// response format; nlohmann's dump, keys sorted), hex; the reply is stored
// as cache_dir/<first 2 hex>/<32 hex>.json, written atomically, after a
// successful request. A hit makes no request. cache_only: a miss is a
// FailedPrecondition naming the key, and no request is ever made.
//
// Thread-safe: Complete may be called from several threads.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"

namespace gist::models {

struct ChatOptions {
  // Base URL of the server: "http://host:port" or ".../v1"; the request goes
  // to {endpoint}/v1/chat/completions (or {endpoint}/chat/completions when it
  // already ends in /v1). Required.
  std::string endpoint;
  // Model name as the server knows it. Required.
  std::string model;
  // Name of the environment variable holding the API key (its value is never
  // stored). "" = send no key.
  std::string api_key_env = "OPENAI_API_KEY";
  // Sampling temperature; 0 for reproducible answers. Range [0, 2].
  double temperature = 0.0;
  // Sampling seed sent with every request (servers that honour it answer
  // the same way twice). Range [0, 2^31).
  int64_t seed = 1;
  // Answer length limit in tokens. Range [1, 65536].
  int max_tokens = 2048;
  // Ask for a JSON object answer (response_format json_object).
  bool json_mode = true;
  // Whole-request timeout, seconds. Range (0, 3600].
  double timeout_s = 120.0;
  // Retries after the first attempt (timeouts, connection errors, 429,
  // 5xx). Range [0, 20].
  int max_retries = 4;
  // First backoff wait and its cap, seconds. Ranges [0, 600], [0, 3600].
  double backoff_initial_s = 1.0;
  double backoff_max_s = 60.0;
  // Request rate limit; 0 = unlimited. Range [0, 1000].
  double requests_per_second = 0.0;
  // Response cache folder; "" = no cache.
  std::string cache_dir;
  // Answer from the cache only; a miss is an error (needs cache_dir).
  bool cache_only = false;

  // InvalidArgument naming the field, e.g.
  // "llm.timeout_s = 0: must be in (0, 3600]".
  Status Validate() const;
};
nlohmann::json ToJson(const ChatOptions& o);
// Strict: unknown keys are errors naming "<source>.<key>"; validated.
Result<ChatOptions> ChatOptionsFromJson(const nlohmann::json& j,
                                        std::string_view source);

struct ContentPart {
  enum class Kind { kText, kPng };
  Kind kind = Kind::kText;
  std::string data;  // the text, or the PNG file's bytes
};
ContentPart Text(std::string text);
ContentPart Png(std::string png_bytes);

struct ChatMessage {
  std::string role;  // "system", "user", "assistant"
  std::vector<ContentPart> parts;
};

struct ChatRequest {
  std::vector<ChatMessage> messages;
};

struct ChatReply {
  std::string content;  // choices[0].message.content
  bool cached = false;  // answered from the cache
  int attempts = 0;     // HTTP attempts made (0 on a hit)
};

struct ChatStats {
  int calls = 0;       // Complete calls
  int cache_hits = 0;  // answered from the cache
  int requests = 0;    // HTTP attempts, retries included
  int retries = 0;     // attempts after the first of a call
  int failures = 0;    // calls that returned an error
};
nlohmann::json ToJson(const ChatStats& s);

class ChatClient {
 public:
  // Validates the options; creates cache_dir when set (not in cache_only).
  static Result<std::unique_ptr<ChatClient>> Create(ChatOptions options);
  ~ChatClient();

  // One chat completion: the cache first, then the endpoint (see the file
  // comment). Errors name the URL and what failed (HTTP status and the
  // start of the reply, a timeout, a malformed reply, a cache miss in
  // cache_only mode).
  Result<ChatReply> Complete(const ChatRequest& request);

  // The JSON body Complete sends for `request`.
  nlohmann::json RequestBody(const ChatRequest& request) const;
  // Its cache key: 32 lower-case hex digits.
  std::string CacheKey(const ChatRequest& request) const;
  // {endpoint}/v1/chat/completions.
  std::string Url() const;

  const ChatOptions& options() const { return options_; }
  ChatStats stats() const;

 private:
  explicit ChatClient(ChatOptions options);
  void WaitForRateLimit();

  ChatOptions options_;
  mutable std::mutex mutex_;
  ChatStats stats_;
  std::chrono::steady_clock::time_point next_request_;
};

// 128-bit FNV-1a of `bytes`, 32 lower-case hex digits.
std::string Fnv1a128Hex(std::string_view bytes);
// RFC 4648 base64 with padding.
std::string Base64(std::string_view bytes);

}  // namespace gist::models
