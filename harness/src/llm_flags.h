// The flags every command with a model back end shares: where the
// OpenAI-compatible endpoint is, which model, and the response cache.
//
//   gist map CAPTURE --out m --labeler llm --llm-endpoint http://127.0.0.1:8000
//       --llm-model qwen2.5-vl-7b            # cache: m.llm-cache/
//   gist map CAPTURE --out m --labeler llm --llm-model qwen2.5-vl-7b
//       --llm-cache-only                     # reproduce from a shipped cache
//
// Nothing here runs unless a back end asks for the client (a flag such as
// --labeler llm); with none asked, no client exists and no request is made.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "gist/common/status.h"
#include "gist/models/chat_client.h"

namespace gist::harness {

struct LlmArgs {
  std::string endpoint;
  std::string model;
  std::string config;                  // JSON file of models::ChatOptions
  std::vector<std::string> overrides;  // --llm-set key=value
  std::string cache;                   // "" = the default beside the results
  bool cache_only = false;
};

void AddLlmFlags(CLI::App* cmd, LlmArgs* args);

// The client for the back ends named in `wanted_by` ("--labeler llm"):
// options from --llm-config, then --llm-set, then the flags; the cache in
// --llm-cache or else `default_cache`. Errors name the missing flag.
Result<std::unique_ptr<models::ChatClient>> MakeChatClient(
    const LlmArgs& args,
    const std::filesystem::path& default_cache,
    const std::string& wanted_by);

// What results record of the client: the model and sampling parameters
// (no endpoint, key, cache or timing settings, so a run reproduced from the
// cache records the same).
nlohmann::json LlmRecord(const models::ChatOptions& o);

}  // namespace gist::harness
