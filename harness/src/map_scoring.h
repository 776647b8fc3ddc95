// Scoring of a map built from a simulated capture against the capture's
// ground truth (harness side: gist_core never sees ground truth).
#pragma once

#include <filesystem>
#include <string>

#include "gist/bundle/map_bundle.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/topology_builder.h"

namespace gist::harness {

// Regenerates the store from the scene's own spec and seed (checking that it
// reproduces scene.json), scores occupancy, topology and the scenarios, and
// writes `dir`/metrics.json and `dir`/routes.png. Returns a one-line summary.
Result<std::string> ScoreMapAgainstTruth(
    const std::filesystem::path& dir,
    const std::filesystem::path& scene_json,
    const bundle::MapParameters& params,
    const map::OccupancyGrid& built,
    const topology::Topology& topology);

}  // namespace gist::harness
