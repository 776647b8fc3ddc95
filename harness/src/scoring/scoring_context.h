// What every ground-truth evaluator of `gist map` sees: the map just built,
// the capture it came from and the regenerated store (harness side only).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/generators/store_generator.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/semantic_map.h"
#include "gist/topology/topology_builder.h"

namespace gist::models {
class ChatClient;
}

namespace gist::harness {

namespace tasks {
struct Submission;
}

// The model back ends the instruction scoring adds (gist map --instructions
// llm, --judge llm); a null client: none.
struct LlmScoring {
  models::ChatClient* client = nullptr;
  bool instructions = false;  // the llm writer and its visual ablation
  bool judge = false;         // the llm judge beside the rubric judge
};

struct ScoringContext {
  std::filesystem::path out_dir;      // the map bundle being written
  std::filesystem::path capture_dir;  // its capture (with ground_truth/)
  std::filesystem::path scene_json;   // capture_dir/ground_truth/scene.json
  const generators::GeneratedStore* store = nullptr;  // regenerated truth
  const bundle::MapParameters* params = nullptr;
  const map::OccupancyGrid* built = nullptr;
  const topology::Topology* topology = nullptr;
  // Null for a geometry-only map (no detector / labeller).
  const semantic::SemanticBuild* semantic = nullptr;
  const semantic::Ontology* ontology = nullptr;
  const capture::Capture* capture = nullptr;
  double floor_height_m = 0.0;
  // Simulated sensor options (`simulated_detector`, `simulated_labeler`) and
  // their seed, as the map used them.
  nlohmann::json sensors = nlohmann::json::object();
  uint64_t sensor_seed = 1;
  Progress* progress = &NullProgress();
  // Wall-clock figures an evaluator measured ("search": latency, ...), written
  // to timings.json beside metrics.json: they differ from run to run, so they
  // stay out of metrics.json, which is byte-identical for the same inputs.
  nlohmann::json* timings = nullptr;
  LlmScoring llm;
  // GIST's answers to the task pack's tasks (tasks/submission.h), filled by
  // the evaluators that produce them (search, localization); null: none.
  tasks::Submission* answers = nullptr;
};

}  // namespace gist::harness
