// Internal to generators/: the floor plan stage of GenerateStore.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "gist/common/random.h"
#include "gist/common/status.h"
#include "gist/generators/store_spec.h"
#include "gist/scenes/scene.h"

namespace gist::generators::internal {

// An aisle centreline, axis-aligned.
struct Corridor {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  double width_m = 1.0;
};

struct FloorPlan {
  double width_m = 0;
  double depth_m = 0;
  scenes::Pose2 entrance;
  std::vector<scenes::Fixture> fixtures;
  std::vector<Corridor> corridors;
  // Aisle width and gondola count chosen for this seed (reported, and used by
  // clutter).
  double aisle_width_m = 0;
  int gondolas = 0;
};

// Lays out walls, fixtures and corridors. Fails with a message naming the spec
// field when the store is too small for its fixtures.
Result<FloorPlan> BuildFloorPlan(const StoreSpec& spec, Rng& rng);

// Splits corridors at every crossing and endpoint into the aisle graph.
scenes::AisleGraph BuildAisleGraph(const std::vector<Corridor>& corridors,
                                   const Eigen::Vector2d& entrance_m);

}  // namespace gist::generators::internal
