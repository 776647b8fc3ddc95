#include "bench/bench_config.h"

#include <cstring>

#include "bench/stage_cache.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/generators/simulated_navcomposer.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/generators/store_generator.h"
#include "gist/scenes/embedded_data.h"

namespace gist::harness::bench {
namespace {

using nlohmann::json;

// Which section an unprefixed --set key belongs to: map first (the pipeline
// parameters people tune), then render, then the store spec.
Result<std::string> SectionOf(const json& config, const std::string& key) {
  const std::string head = key.substr(0, key.find_first_of(".="));
  for (const char* section : {"map", "render", "generate"}) {
    if (config[section].contains(head)) return std::string(section);
  }
  return InvalidArgument("--set " + key + ": unknown key " + head +
                         " (not a generate, render or map option; prefix "
                         "generate., render. or map. to be explicit)");
}

// The render options a preset brings, merged over the defaults before
// --config, --set and --every. ci-small, CI's quarter-size store, walks the
// same 870 s as paper-grocery; it renders every 60th pose (1 frame/s, 871
// frames), as CI does: 34 s end to end on 2 cores, where the paper's 10 fps
// (--every 6, 8,701 frames) takes about 4 minutes, all of it rendering.
json PresetRenderDefaults(const std::string& preset) {
  if (preset == "ci-small") return {{"trajectory", {{"frame_every", 60}}}};
  return json::object();
}

}  // namespace

Result<BenchConfig> ResolveBenchConfig(const ConfigRequest& args) {
  BenchConfig c;
  GIST_ASSIGN_OR_RETURN(generators::StoreSpec preset,
                        generators::LoadStoreSpec(args.preset));
  json map = bundle::DefaultMapConfig();
  map["simulated_detector"] =
      generators::ToJson(generators::SimulatedDetectorOptions{});
  map["simulated_labeler"] =
      generators::ToJson(generators::SimulatedLabelerOptions{});
  map["simulated_navcomposer"] =
      generators::ToJson(generators::SimulatedDescriberOptions{});
  c.doc = {{"generate", generators::ToJson(preset)},
           {"render", generators::ToJson(generators::RenderOptions{})},
           {"map", std::move(map)}};
  c.doc["render"].merge_patch(PresetRenderDefaults(args.preset));
  if (!args.config.empty()) {
    GIST_ASSIGN_OR_RETURN(json file, ReadJsonFile(args.config));
    if (!file.is_object())
      return InvalidArgument(args.config + ": must be a JSON object");
    for (auto it = file.begin(); it != file.end(); ++it) {
      if (!c.doc.contains(it.key()))
        return InvalidArgument(
            args.config + ": " + it.key() +
            ": unknown key (expected generate, render, map)");
      if (!it.value().is_object())
        return InvalidArgument(args.config + ": " + it.key() +
                               ": must be an object");
      c.doc[it.key()].merge_patch(it.value());
    }
  }
  for (const std::string& o : args.overrides) {
    std::string section, rest;
    for (const char* s : {"generate.", "render.", "map."}) {
      if (o.starts_with(s)) {
        section = std::string(s, std::strlen(s) - 1);
        rest = o.substr(section.size() + 1);
      }
    }
    if (section.empty()) {
      GIST_ASSIGN_OR_RETURN(section, SectionOf(c.doc, o));
      rest = o;
    }
    if (auto s = ApplyOverride(c.doc[section], rest); !s)
      return std::unexpected(s.error().WithContext("--set " + o));
  }
  if (args.frames > 0) c.doc["render"]["max_frames"] = args.frames;
  if (args.every > 0) c.doc["render"]["trajectory"]["frame_every"] = args.every;
  if (args.threads > 0) {
    c.doc["render"]["threads"] = args.threads;
    c.doc["map"]["pose_refinement"]["threads"] = args.threads;
    c.doc["map"]["occupancy"]["threads"] = args.threads;
    c.doc["map"]["semantic"]["keyframes"]["threads"] = args.threads;
  }
  const std::string src = args.config.empty() ? "bench config" : args.config;
  GIST_ASSIGN_OR_RETURN(
      c.spec,
      generators::StoreSpecFromJson(c.doc["generate"], src + ": generate"));
  GIST_ASSIGN_OR_RETURN(
      c.render, generators::RenderOptionsFromJson(c.doc["render"], "render"));
  json core = c.doc["map"];
  const json detector = core["simulated_detector"];
  const json labeler = core["simulated_labeler"];
  const json navcomposer = core["simulated_navcomposer"];
  core.erase("simulated_detector");
  core.erase("simulated_labeler");
  core.erase("simulated_navcomposer");
  GIST_RETURN_IF_ERROR(bundle::MapParametersFromJson(core, "map options"));
  GIST_RETURN_IF_ERROR(generators::SimulatedDetectorOptionsFromJson(
      detector, "simulated_detector"));
  GIST_RETURN_IF_ERROR(generators::SimulatedLabelerOptionsFromJson(
      labeler, "simulated_labeler"));
  GIST_RETURN_IF_ERROR(generators::SimulatedDescriberOptionsFromJson(
      navcomposer, "simulated_navcomposer"));
  return c;
}

namespace {

// The compiled-in query sets' bytes, hashed: the map stage scores search on
// them (harness/src/scoring/search_scoring.cc).
std::string QuerySetsHash() {
  std::string bytes;
  for (const std::string& name : scenes::EmbeddedFiles()) {
    if (!name.starts_with("queries/")) continue;
    bytes += name;
    bytes += '\0';
    bytes += *scenes::EmbeddedFile(name);
  }
  return HashHex(bytes);
}

}  // namespace

StageKeys MakeStageKeys(const json& doc,
                        uint64_t seed,
                        const std::string& gist_version) {
  StageKeys k;
  k.generate = {{"stage", "generate"},
                {"cache_version", kCacheVersion},
                {"gist_version", gist_version},
                {"spec", doc["generate"]},
                {"seed", seed}};
  // The thread count does not change the capture.
  json render_params = doc["render"];
  render_params.erase("threads");
  k.render = {{"stage", "render"},
              {"cache_version", kCacheVersion},
              {"gist_version", gist_version},
              {"upstream", StageHash(k.generate)},
              {"options", render_params},
              {"seed", seed}};
  k.map = {{"stage", "map"},
           {"cache_version", kMapCacheVersion},
           {"gist_version", gist_version},
           {"upstream", StageHash(k.render)},
           {"config", doc["map"]},
           {"query_sets", QuerySetsHash()},
           {"sensor_seed", seed}};
  return k;
}

}  // namespace gist::harness::bench
