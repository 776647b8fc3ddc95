#include "llm_flags.h"

#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"

namespace gist::harness {

void AddLlmFlags(CLI::App* cmd, LlmArgs* args) {
  cmd->add_option("--llm-endpoint",
                  args->endpoint,
                  "OpenAI-compatible server for the llm back ends, e.g. "
                  "http://127.0.0.1:8000 (POST /v1/chat/completions)");
  cmd->add_option(
      "--llm-model", args->model, "Model name for the llm back ends");
  cmd->add_option("--llm-config",
                  args->config,
                  "JSON file of client options (temperature, seed, "
                  "max_tokens, timeout_s, max_retries, requests_per_second, "
                  "api_key_env, ...)");
  cmd->add_option("--llm-set",
                  args->overrides,
                  "Override a client option, e.g. --llm-set timeout_s=30 "
                  "(repeatable)");
  cmd->add_option("--llm-cache",
                  args->cache,
                  "Response cache folder (default: beside the results, "
                  "<out or map>.llm-cache)");
  cmd->add_flag("--llm-cache-only",
                args->cache_only,
                "Answer every llm request from the cache; a miss is an error "
                "(reproduces a shipped run without the endpoint)");
}

Result<std::unique_ptr<models::ChatClient>> MakeChatClient(
    const LlmArgs& args,
    const std::filesystem::path& default_cache,
    const std::string& wanted_by) {
  nlohmann::json j = models::ToJson(models::ChatOptions{});
  if (!args.config.empty()) {
    GIST_ASSIGN_OR_RETURN(nlohmann::json file, ReadJsonFile(args.config));
    j.merge_patch(file);
  }
  for (const std::string& o : args.overrides)
    GIST_RETURN_IF_ERROR(ApplyOverride(j, o));
  if (!args.endpoint.empty()) j["endpoint"] = args.endpoint;
  if (!args.model.empty()) j["model"] = args.model;
  j["cache_dir"] = args.cache.empty() ? default_cache.string() : args.cache;
  if (args.cache_only) j["cache_only"] = true;
  if (j["model"].is_string() && j["model"].get<std::string>().empty())
    return InvalidArgument(wanted_by +
                           " needs --llm-model NAME (and --llm-endpoint URL, "
                           "or --llm-cache-only with a cache)");
  if (j["endpoint"].is_string() && j["endpoint"].get<std::string>().empty() &&
      !(j["cache_only"].is_boolean() && j["cache_only"].get<bool>()))
    return InvalidArgument(wanted_by +
                           " needs --llm-endpoint URL (or --llm-cache-only "
                           "with a cache)");
  GIST_ASSIGN_OR_RETURN(models::ChatOptions o,
                        models::ChatOptionsFromJson(
                            j, args.config.empty() ? "llm" : args.config));
  return models::ChatClient::Create(std::move(o));
}

nlohmann::json LlmRecord(const models::ChatOptions& o) {
  return {{"model", o.model},
          {"temperature", o.temperature},
          {"seed", o.seed},
          {"max_tokens", o.max_tokens},
          {"json_mode", o.json_mode}};
}

}  // namespace gist::harness
