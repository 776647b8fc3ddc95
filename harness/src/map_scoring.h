// Scoring of a map built from a simulated capture against the capture's
// ground truth (harness side: gist_core never sees ground truth).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "gist/bundle/map_bundle.h"
#include "gist/common/status.h"
#include "gist/generators/store_generator.h"
#include "gist/map/occupancy_grid.h"
#include "gist/map/pose_refinement.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/semantic_map.h"
#include "gist/topology/topology_builder.h"
#include "scoring/scoring_context.h"

namespace gist::harness {

// The simulated store behind `scene_json`, regenerated from the scene's own
// spec and seed; FailedPrecondition when it does not reproduce scene.json
// (made by another version of the generator).
Result<generators::GeneratedStore> RegenerateStore(
    const std::filesystem::path& scene_json);

// Regenerates the store from the scene's own spec and seed (checking that it
// reproduces scene.json), scores occupancy, topology and the scenarios, and
// writes `dir`/metrics.json and `dir`/routes.png. With a product map
// (`semantic` non-null) also scores it, and — when the labeller was the
// simulated one — reruns labelling and placement with the labeller's accuracy
// at 1.0, 0.9 and 0.7 (the "how good must the VLM be" sensitivity). Then runs
// the evaluators of scoring/evaluators.h (search, localization,
// instructions). With `refinement`, scores the odometry's and the refined
// trajectories against the true poses (ATE after rigid alignment, RPE, end
// error: "trajectory"). Returns a one-line summary.
Result<std::string> ScoreMapAgainstTruth(
    const std::filesystem::path& dir,
    const std::filesystem::path& scene_json,
    const bundle::MapParameters& params,
    const map::OccupancyGrid& built,
    const topology::Topology& topology,
    const semantic::SemanticBuild* semantic,
    const semantic::Ontology* ontology,
    const capture::Capture& capture,
    double floor_height_m,
    const std::filesystem::path& capture_dir,
    const nlohmann::json& sensors,
    uint64_t sensor_seed,
    const LlmScoring& llm = {},
    const map::PoseRefinement* refinement = nullptr);

}  // namespace gist::harness
