// Ablation sweeps: a spec (a grid and optional random samples of `gist bench`
// --set values, × presets × seeds) expanded into independent jobs, each one
// `gist bench` run with its overrides. The jobs of a sweep share one stage
// cache, and the jobs that need the same rendered capture (same preset, seed
// and store/render parameters) name one "prepare" job that renders it once,
// so mapping parameters sweep without re-rendering.
//
//   GIST_ASSIGN_OR_RETURN(SweepSpec spec,
//   ReadSweepSpec("sweeps/ci-small.json")); GIST_ASSIGN_OR_RETURN(SweepPlan
//   plan, PlanSweep(spec, "sweeps/ci-small.json", "0.1.0"));
//   plan.jobs[3].bench_args  // {"--preset", "ci-small", "--seed", "1",
//   "--set", ...}
//
// Spec (format_version 1; unknown keys are errors):
//   {"format_version": 1, "name": "ci-small-2x2", "description": "...",
//    "presets": ["ci-small"], "seeds": [1],
//    "every": 60, "frames": 0,                     // bench --every / --frames
//    "series": "pose_refinement.enabled",          // lines kept apart in plots
//    "set": {"semantic.zones.k": 5},               // the same for every job
//    "grid": {"topology.turn_threshold_deg": [30, 60], ...},
//    "random": {"samples": 8, "seed": 1, "parameters": {
//        "simulated_labeler.accuracy": {"min": 0.6, "max": 1.0},
//        "semantic.zones.k": {"min": 1, "max": 9, "integer": true},
//        "topology.merge_radius_m": {"values": [0.3, 0.5, 0.8]}}}}
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"

namespace gist::harness::sweep {

inline constexpr int kSweepSpecFormatVersion = 1;
inline constexpr int kSweepPlanFormatVersion = 1;

// One swept parameter of the grid: a bench --set key and its values.
struct GridParameter {
  std::string key;
  std::vector<nlohmann::json> values;  // numbers, booleans or strings
};

// One randomly sampled parameter: uniform in [min, max] (an integer when
// `integer`; log-uniform when `log`, min > 0), or one of `values`.
struct RandomParameter {
  std::string key;
  double min = 0.0;
  double max = 0.0;
  bool integer = false;
  bool log = false;
  std::vector<nlohmann::json> values;  // when not empty: a uniform choice
};

struct SweepSpec {
  std::string name;         // [A-Za-z0-9._-]+; names the Slurm jobs
  std::string description;  // free text for summary.md
  std::vector<std::string> presets;
  std::vector<uint64_t> seeds;
  int every = 0;   // bench --every (0: bench's default)
  int frames = 0;  // bench --frames (0: all)
  // A swept parameter whose values stay apart as lines in every figure of
  // the merge (e.g. pose_refinement.enabled: raw against refined), also when
  // the other parameters are too many to draw one line each; "" none.
  std::string series;
  // Overrides every job gets, as (key, value) in key order.
  std::vector<std::pair<std::string, nlohmann::json>> set;
  // The grid, parameters in key order; the last key varies fastest.
  std::vector<GridParameter> grid;
  // Random samples: `samples` draws of every random parameter, from a
  // Mersenne Twister seeded with `random_seed` (the draws are the same on
  // every platform), each crossed with every grid point.
  int samples = 0;
  uint64_t random_seed = 1;
  std::vector<RandomParameter> random;
};

// Strict reading; errors name the file and the field.
Result<SweepSpec> SweepSpecFromJson(const nlohmann::json& j,
                                    const std::string& source);
Result<SweepSpec> ReadSweepSpec(const std::string& path);

struct SweepJob {
  int id = 0;
  std::string preset;
  uint64_t seed = 1;
  // Each swept parameter's value, in SweepPlan::parameters order.
  std::vector<nlohmann::json> values;
  // `gist bench` arguments but --out and --cache.
  std::vector<std::string> bench_args;
  int prepare = 0;  // the prepare job that renders its capture
};

// Renders one capture (bench --stop-after render) for the jobs naming it.
struct PrepareJob {
  int id = 0;
  std::string preset;
  uint64_t seed = 1;
  std::string render_hash;  // the bench render stage's hash
  std::vector<std::string> bench_args;
  int jobs = 0;  // how many jobs use it
};

struct SweepPlan {
  SweepSpec spec;
  nlohmann::json spec_json;             // as read
  std::vector<std::string> parameters;  // grid keys, then random keys
  std::vector<SweepJob> jobs;           // presets × seeds × points
  std::vector<PrepareJob> prepare;
};

// Expands the spec into jobs and validates every job's overrides as
// `gist bench` would (ResolveBenchConfig): an unknown key or a value out of
// range fails here, naming the job and the key. `gist_version` enters the
// render hashes that group the jobs into prepare jobs.
Result<SweepPlan> PlanSweep(const SweepSpec& spec,
                            const nlohmann::json& spec_json,
                            const std::string& source,
                            const std::string& gist_version);

// A job's folder name under DIR/jobs/: its id, zero-padded to 4 digits.
std::string JobFolderName(int id);

// jobs.json: the plan (format_version 1), and back. `cache` is the stage
// cache folder the jobs share, relative to the sweep folder or absolute.
nlohmann::json PlanToJson(const SweepPlan& plan, const std::string& cache);
struct StoredPlan {
  SweepPlan plan;
  std::string cache;
};
Result<StoredPlan> PlanFromJson(const nlohmann::json& j,
                                const std::string& source);

// The value as it appears in a --set, the CSV and file names: JSON text for
// numbers and booleans, the bare text of a string.
std::string ValueText(const nlohmann::json& value);

}  // namespace gist::harness::sweep
