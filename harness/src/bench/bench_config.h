// The effective configuration of a `gist bench` run and the keys of its cached
// stages, resolved without running anything: `gist bench` builds its stages
// from it, `gist bench --print-config` prints it, and `gist sweep plan`
// validates every job's overrides with it (a typo fails at plan time, not in
// job 37) and groups the jobs that share a rendered capture.
//
//   ConfigRequest req{.preset = "ci-small", .overrides =
//   {"topology.turn_threshold_deg=45"}}; GIST_ASSIGN_OR_RETURN(BenchConfig c,
//   ResolveBenchConfig(req)); StageKeys keys = MakeStageKeys(c.doc, /*seed=*/1,
//   "0.1.0");
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/store_spec.h"

namespace gist::harness::bench {

// Bumped when a stage's output for equal parameters changes meaning (a new
// file layout), so old cache entries are not reused.
inline constexpr int kCacheVersion = 1;
// The map stage's own: bumped when what the stage writes changes for the same
// configuration (2: MAP/submission/, MAP/drift_walk/ and metrics.json
// "tasks" for gist tasks and gist score; 3: metrics.json "topology_aligned";
// 4: metrics.json "search" per split, "dev" and "test"). The map key also
// holds a hash of the compiled-in query sets (scenes/data/queries/), which
// the stage scores, so an edited query set is scored afresh.
inline constexpr int kMapCacheVersion = 4;

// What the configuration is made of, as on bench's command line.
struct ConfigRequest {
  std::string preset = "paper-grocery";
  std::string config;                  // --config FILE ("" = none)
  std::vector<std::string> overrides;  // --set key=value, in order
  int frames = 0;                      // --frames (0 = all)
  int every = 0;    // --every (0 = the preset's: 60 for ci-small, else 6)
  int threads = 0;  // --threads (0 = the defaults)
};

// {"generate": spec, "render": options, "map": map options + simulated
// sensors}, from the preset, --config, --set and the shorthand flags,
// validated by the strict readers of each stage.
struct BenchConfig {
  nlohmann::json doc;
  generators::StoreSpec spec;
  generators::RenderOptions render;
};

// Errors name the file or the --set key and what is wrong (an unknown preset,
// an unknown key, a value out of range).
Result<BenchConfig> ResolveBenchConfig(const ConfigRequest& request);

// The cache keys of the three cached stages; each includes the hash of the
// stage before it, so equal keys mean equal outputs.
struct StageKeys {
  nlohmann::json generate, render, map;
};
StageKeys MakeStageKeys(const nlohmann::json& doc,
                        uint64_t seed,
                        const std::string& gist_version);

}  // namespace gist::harness::bench
