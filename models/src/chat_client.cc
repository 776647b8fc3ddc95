#include "gist/models/chat_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"

namespace gist::models {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Status ValidateFields(std::string_view source, const ChatOptions& o) {
  auto field = [&](std::string_view key) {
    return std::string(source) + "." + std::string(key);
  };
  if (o.endpoint.empty() && !o.cache_only)
    return InvalidArgument(field("endpoint") +
                           " is empty: give the server's base URL "
                           "(--llm-endpoint http://host:port)");
  if (!o.endpoint.empty() && !o.endpoint.starts_with("http://") &&
      !o.endpoint.starts_with("https://"))
    return InvalidArgument(field("endpoint") + " = " + o.endpoint +
                           ": must start with http:// or https://");
  if (o.model.empty())
    return InvalidArgument(field("model") +
                           " is empty: give the model name (--llm-model)");
  if (!(o.temperature >= 0 && o.temperature <= 2))
    return InvalidArgument(StrFormat("%s = %g: must be in [0, 2]",
                                     field("temperature").c_str(),
                                     o.temperature));
  if (o.seed < 0 || o.seed >= (int64_t{1} << 31))
    return InvalidArgument(StrFormat("%s = %lld: must be in [0, 2^31)",
                                     field("seed").c_str(),
                                     static_cast<long long>(o.seed)));
  if (o.max_tokens < 1 || o.max_tokens > 65536)
    return InvalidArgument(StrFormat("%s = %d: must be in [1, 65536]",
                                     field("max_tokens").c_str(),
                                     o.max_tokens));
  if (!(o.timeout_s > 0 && o.timeout_s <= 3600))
    return InvalidArgument(StrFormat("%s = %g: must be in (0, 3600]",
                                     field("timeout_s").c_str(),
                                     o.timeout_s));
  if (o.max_retries < 0 || o.max_retries > 20)
    return InvalidArgument(StrFormat("%s = %d: must be in [0, 20]",
                                     field("max_retries").c_str(),
                                     o.max_retries));
  if (!(o.backoff_initial_s >= 0 && o.backoff_initial_s <= 600))
    return InvalidArgument(StrFormat("%s = %g: must be in [0, 600]",
                                     field("backoff_initial_s").c_str(),
                                     o.backoff_initial_s));
  if (!(o.backoff_max_s >= 0 && o.backoff_max_s <= 3600))
    return InvalidArgument(StrFormat("%s = %g: must be in [0, 3600]",
                                     field("backoff_max_s").c_str(),
                                     o.backoff_max_s));
  if (!(o.requests_per_second >= 0 && o.requests_per_second <= 1000))
    return InvalidArgument(StrFormat("%s = %g: must be in [0, 1000]",
                                     field("requests_per_second").c_str(),
                                     o.requests_per_second));
  if (o.cache_only && o.cache_dir.empty())
    return InvalidArgument(field("cache_only") +
                           " is set but cache_dir is empty: name the cache "
                           "folder (--llm-cache DIR)");
  return Ok();
}

void GlobalInit() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

struct HttpResult {
  CURLcode curl = CURLE_OK;
  long status = 0;
  std::string body;
  double retry_after_s = -1;  // < 0: not given
};

size_t WriteBody(char* data, size_t size, size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

size_t ReadHeader(char* data, size_t size, size_t n, void* user) {
  std::string_view line(data, size * n);
  constexpr std::string_view kName = "retry-after:";
  if (line.size() > kName.size()) {
    std::string head(line.substr(0, kName.size()));
    std::transform(head.begin(), head.end(), head.begin(), [](unsigned char c) {
      return static_cast<char>(std::tolower(c));
    });
    if (head == kName) {
      // Seconds only; an HTTP date is ignored (the backoff applies).
      std::string value(line.substr(kName.size()));
      char* end = nullptr;
      const double s = std::strtod(value.c_str(), &end);
      if (end != value.c_str() && std::isfinite(s) && s >= 0)
        static_cast<HttpResult*>(user)->retry_after_s = s;
    }
  }
  return size * n;
}

HttpResult Post(const std::string& url,
                const std::string& body,
                const std::string& api_key,
                double timeout_s) {
  GlobalInit();
  HttpResult r;
  CURL* curl = curl_easy_init();
  if (curl == nullptr) {
    r.curl = CURLE_FAILED_INIT;
    return r;
  }
  curl_slist* headers = nullptr;
  headers = curl_slist_append(headers, "Content-Type: application/json");
  headers = curl_slist_append(headers, "Expect:");
  std::string auth;
  if (!api_key.empty()) {
    auth = "Authorization: Bearer " + api_key;
    headers = curl_slist_append(headers, auth.c_str());
  }
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  curl_easy_setopt(curl, CURLOPT_POST, 1L);
  curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.data());
  curl_easy_setopt(
      curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  curl_easy_setopt(
      curl, CURLOPT_TIMEOUT_MS, static_cast<long>(std::ceil(timeout_s * 1e3)));
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, WriteBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &r.body);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, ReadHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &r);
  r.curl = curl_easy_perform(curl);
  if (r.curl == CURLE_OK)
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &r.status);
  curl_slist_free_all(headers);
  // The header list held the key; the buffer is cleared before it is freed.
  std::fill(auth.begin(), auth.end(), '\0');
  curl_easy_cleanup(curl);
  return r;
}

bool Transient(const HttpResult& r) {
  if (r.curl != CURLE_OK) {
    return r.curl == CURLE_OPERATION_TIMEDOUT ||
           r.curl == CURLE_COULDNT_CONNECT || r.curl == CURLE_RECV_ERROR ||
           r.curl == CURLE_SEND_ERROR || r.curl == CURLE_GOT_NOTHING ||
           r.curl == CURLE_PARTIAL_FILE;
  }
  return r.status == 429 || (r.status >= 500 && r.status < 600);
}

// The start of a reply body for an error message, on one line.
std::string Snippet(const std::string& body) {
  std::string s = body.substr(0, 200);
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  if (body.size() > 200) s += "...";
  return s;
}

std::string Describe(const HttpResult& r, double timeout_s) {
  if (r.curl == CURLE_OPERATION_TIMEDOUT)
    return StrFormat("timed out after %g s", timeout_s);
  if (r.curl != CURLE_OK) return curl_easy_strerror(r.curl);
  return StrFormat("HTTP %ld: %s", r.status, Snippet(r.body).c_str());
}

// choices[0].message.content of a chat completion.
Result<std::string> ContentOf(const std::string& body) {
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) return ParseError("the reply is not JSON");
  if (!j.is_object() || !j.contains("choices") || !j["choices"].is_array() ||
      j["choices"].empty())
    return ParseError("the reply has no choices[]");
  const json& c = j["choices"][0];
  if (!c.is_object() || !c.contains("message") || !c["message"].is_object() ||
      !c["message"].contains("content") || !c["message"]["content"].is_string())
    return ParseError("the reply's choices[0].message.content is not a string");
  return c["message"]["content"].get<std::string>();
}

fs::path CachePath(const std::string& dir, const std::string& key) {
  return fs::path(dir) / key.substr(0, 2) / (key + ".json");
}

// The text parts of a request, for a person reading the cache.
json PromptText(const ChatRequest& request) {
  json out = json::array();
  for (const ChatMessage& m : request.messages) {
    std::string text;
    int images = 0;
    for (const ContentPart& p : m.parts) {
      if (p.kind == ContentPart::Kind::kText) {
        text += p.data;
      } else {
        ++images;
      }
    }
    out.push_back({{"role", m.role}, {"text", text}, {"images", images}});
  }
  return out;
}

}  // namespace

Status ChatOptions::Validate() const { return ValidateFields("llm", *this); }

json ToJson(const ChatOptions& o) {
  return {{"endpoint", o.endpoint},
          {"model", o.model},
          {"api_key_env", o.api_key_env},
          {"temperature", o.temperature},
          {"seed", o.seed},
          {"max_tokens", o.max_tokens},
          {"json_mode", o.json_mode},
          {"timeout_s", o.timeout_s},
          {"max_retries", o.max_retries},
          {"backoff_initial_s", o.backoff_initial_s},
          {"backoff_max_s", o.backoff_max_s},
          {"requests_per_second", o.requests_per_second},
          {"cache_dir", o.cache_dir},
          {"cache_only", o.cache_only}};
}

Result<ChatOptions> ChatOptionsFromJson(const json& j,
                                        std::string_view source) {
  ChatOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("endpoint", o.endpoint);
  r.Optional("model", o.model);
  r.Optional("api_key_env", o.api_key_env);
  r.Optional("temperature", o.temperature);
  r.Optional("seed", o.seed);
  r.Optional("max_tokens", o.max_tokens);
  r.Optional("json_mode", o.json_mode);
  r.Optional("timeout_s", o.timeout_s);
  r.Optional("max_retries", o.max_retries);
  r.Optional("backoff_initial_s", o.backoff_initial_s);
  r.Optional("backoff_max_s", o.backoff_max_s);
  r.Optional("requests_per_second", o.requests_per_second);
  r.Optional("cache_dir", o.cache_dir);
  r.Optional("cache_only", o.cache_only);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

json ToJson(const ChatStats& s) {
  return {{"calls", s.calls},
          {"cache_hits", s.cache_hits},
          {"requests", s.requests},
          {"retries", s.retries},
          {"failures", s.failures}};
}

ContentPart Text(std::string text) {
  return {ContentPart::Kind::kText, std::move(text)};
}
ContentPart Png(std::string png_bytes) {
  return {ContentPart::Kind::kPng, std::move(png_bytes)};
}

std::string Fnv1a128Hex(std::string_view bytes) {
  // FNV-1a 128: offset basis 0x6c62272e07bb014262b821756295c58d, prime
  // 2^88 + 2^8 + 0x3b.
  __extension__ typedef unsigned __int128 u128;
  u128 h =
      (static_cast<u128>(0x6c62272e07bb0142ull) << 64) | 0x62b821756295c58dull;
  const u128 prime = (static_cast<u128>(1) << 88) | 0x13b;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= prime;
  }
  return StrFormat("%016llx%016llx",
                   static_cast<unsigned long long>(h >> 64),
                   static_cast<unsigned long long>(h));
}

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8) |
                       static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

ChatClient::ChatClient(ChatOptions options)
    : options_(std::move(options)),
      next_request_(std::chrono::steady_clock::now()) {}

ChatClient::~ChatClient() = default;

Result<std::unique_ptr<ChatClient>> ChatClient::Create(ChatOptions options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (!options.cache_dir.empty() && !options.cache_only) {
    std::error_code ec;
    fs::create_directories(options.cache_dir, ec);
    if (ec)
      return IoError(options.cache_dir +
                     ": cannot create the LLM cache folder: " + ec.message());
  }
  return std::unique_ptr<ChatClient>(new ChatClient(std::move(options)));
}

std::string ChatClient::Url() const {
  std::string base = options_.endpoint;
  while (base.ends_with("/")) base.pop_back();
  return base.ends_with("/v1") ? base + "/chat/completions"
                               : base + "/v1/chat/completions";
}

json ChatClient::RequestBody(const ChatRequest& request) const {
  json messages = json::array();
  for (const ChatMessage& m : request.messages) {
    json content = json::array();
    for (const ContentPart& p : m.parts) {
      if (p.kind == ContentPart::Kind::kText) {
        content.push_back({{"type", "text"}, {"text", p.data}});
      } else {
        content.push_back(
            {{"type", "image_url"},
             {"image_url",
              {{"url", "data:image/png;base64," + Base64(p.data)}}}});
      }
    }
    // A system message of plain text goes as a string: some servers accept
    // content parts in user messages only.
    if (m.role == "system" && m.parts.size() == 1 &&
        m.parts[0].kind == ContentPart::Kind::kText) {
      messages.push_back({{"role", m.role}, {"content", m.parts[0].data}});
    } else {
      messages.push_back({{"role", m.role}, {"content", content}});
    }
  }
  json body = {{"model", options_.model},
               {"messages", messages},
               {"temperature", options_.temperature},
               {"seed", options_.seed},
               {"max_tokens", options_.max_tokens}};
  if (options_.json_mode) body["response_format"] = {{"type", "json_object"}};
  return body;
}

std::string ChatClient::CacheKey(const ChatRequest& request) const {
  return Fnv1a128Hex(RequestBody(request).dump());
}

ChatStats ChatClient::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void ChatClient::WaitForRateLimit() {
  if (options_.requests_per_second <= 0) return;
  std::chrono::steady_clock::time_point start;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    start = std::max(now, next_request_);
    next_request_ =
        start +
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / options_.requests_per_second));
  }
  std::this_thread::sleep_until(start);
}

Result<ChatReply> ChatClient::Complete(const ChatRequest& request) {
  const json body_json = RequestBody(request);
  const std::string body = body_json.dump();
  const std::string key = Fnv1a128Hex(body);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.calls;
  }
  auto fail = [&](Error e) -> Result<ChatReply> {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.failures;
    return std::unexpected<Error>(std::move(e));
  };

  if (!options_.cache_dir.empty()) {
    const fs::path path = CachePath(options_.cache_dir, key);
    std::error_code exists_ec;
    if (fs::exists(path, exists_ec)) {
      auto text = io::ReadFileBounded(path, 64 << 20, "a cached reply");
      if (!text) return fail(text.error());
      const json cached = json::parse(*text, nullptr, false);
      if (cached.is_discarded() || !cached.is_object() ||
          !cached.contains("content") || !cached["content"].is_string())
        return fail(Error{ErrorCode::kParse,
                          path.string() +
                              ": not an LLM cache entry (expected an object "
                              "with a string \"content\"); delete it"});
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.cache_hits;
      return ChatReply{cached["content"].get<std::string>(), true, 0};
    }
    if (options_.cache_only)
      return fail(Error{ErrorCode::kFailedPrecondition,
                        options_.cache_dir + ": no cached reply " + key +
                            " (model " + options_.model +
                            ") and the cache is read-only (--llm-cache-only)"});
  }

  const std::string url = Url();
  std::string api_key;
  if (!options_.api_key_env.empty()) {
    if (const char* v = std::getenv(options_.api_key_env.c_str())) api_key = v;
  }
  HttpResult last;
  int attempt = 0;
  for (;; ++attempt) {
    WaitForRateLimit();
    last = Post(url, body, api_key, options_.timeout_s);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.requests;
      if (attempt > 0) ++stats_.retries;
    }
    if (last.curl == CURLE_OK && last.status >= 200 && last.status < 300) break;
    if (!Transient(last) || attempt >= options_.max_retries) {
      std::fill(api_key.begin(), api_key.end(), '\0');
      return fail(Error{
          Transient(last) ? ErrorCode::kIo : ErrorCode::kFailedPrecondition,
          StrFormat("POST %s: %s (%d attempt%s)",
                    url.c_str(),
                    Describe(last, options_.timeout_s).c_str(),
                    attempt + 1,
                    attempt == 0 ? "" : "s")});
    }
    double wait_s = options_.backoff_initial_s * std::pow(2.0, attempt);
    if (last.retry_after_s >= 0) wait_s = last.retry_after_s;
    wait_s = std::min(wait_s, options_.backoff_max_s);
    std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  }
  std::fill(api_key.begin(), api_key.end(), '\0');
  auto content = ContentOf(last.body);
  if (!content)
    return fail(Error{ErrorCode::kParse,
                      StrFormat("POST %s: %s: %s",
                                url.c_str(),
                                content.error().message.c_str(),
                                Snippet(last.body).c_str())});
  if (!options_.cache_dir.empty()) {
    const fs::path path = CachePath(options_.cache_dir, key);
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec)
      return fail(Error{
          ErrorCode::kIo,
          path.parent_path().string() + ": cannot create: " + ec.message()});
    const json entry = {{"format_version", 1},
                        {"key", key},
                        {"model", options_.model},
                        {"prompt", PromptText(request)},
                        {"content", *content}};
    if (auto s = io::WriteFileAtomic(path, entry.dump(1) + "\n"); !s)
      return fail(s.error());
  }
  return ChatReply{*std::move(content), false, attempt + 1};
}

}  // namespace gist::models
