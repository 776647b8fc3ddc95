// Scores of a submission (tasks/submission.h) against a bench run's ground
// truth: one grader for GIST's own answers (metrics.json "tasks", written by
// `gist map` on a simulated capture) and for any other system's (`gist
// score`), so the two cannot drift apart. Each task is scored by the same
// metrics/ functions `gist bench` uses, on what the submission handed in
// only:
//
//   mapping       occupancy (metrics::ScoreOccupancy) and topology
//                 (ScoreTopology) against the store's raster and aisle graph;
//                 with both, the paper's scenarios routed on the submitted
//                 graph and grid by our router (ScoreScenarios)
//   products      position and label: a submitted entry names a stocked
//                 placement when it lies within kProductMatchRadiusM of it
//                 and its label names the product exactly
//                 (metrics::MatchLabel); placement and SKU recall, label
//                 precision, position error, recall by shelf level
//   search        metrics::ScoreSearch on the submitted targets, "mapped"
//                 read from the submitted product map (none: unmapped)
//   localization  the second walk's shelf-facing frames
//                 (metrics::ScoreQuery, SummariseOneShot), and the share
//                 of those frames localized within 1, 2 and 5 m at top-1 and
//                 top-5 (a frame without an answer is a miss); mirrored-aisle
//                 aliasing is GIST-internal (its pose map) and not scored
//   instructions  the rubric judge and the simulated follower
//                 (metrics::EvaluateInstruction) from the entrance, one
//                 follower stream per scenario shared by every system
//                 (common random numbers: systems are compared on the same
//                 draws)
//
// A submission in its capture's own frame is moved into the truth's by the
// capture's first frame: world_from_map = true pose ∘ reported pose⁻¹ of
// frame 0 on the floor (identity for our simulator, whose odometry starts at
// the truth).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/generators/store_generator.h"
#include "gist/localize/localizer.h"
#include "gist/metrics/localization_metrics.h"
#include "gist/routing/route.h"
#include "gist/scenes/scene.h"
#include "tasks/submission.h"

namespace gist::harness::tasks {

// Version of the graders' definitions (metrics.json "tasks.version").
inline constexpr int kTasksVersion = 1;
inline constexpr double kProductMatchRadiusM = 1.0;

// A rigid motion of the floor plane: p_world = R(yaw) p_map + t.
struct FloorTransform {
  double yaw_rad = 0.0;
  Eigen::Vector2d t_m = Eigen::Vector2d::Zero();
  bool identity() const;
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const;
  FloorTransform Inverse() const;
};

// `grid` moved by `t`: the same resolution, axis-aligned around the moved
// cells, each cell the value of the source cell its centre falls in
// (unknown outside). Exact for a translation by whole cells.
map::OccupancyGrid MoveGrid(const map::OccupancyGrid& grid,
                            const FloorTransform& t);

// What the graders compare against: the store and the second walk, read
// from a bench run's folders.
struct TaskTruth {
  generators::GeneratedStore store;
  scenes::Scene walk_scene;  // the drifted store of the second walk
  std::vector<localize::Pose2d> walk_poses;
  int walk_frames = 0;
  routing::RouteOptions route;  // the bench's router, for the scenarios
  metrics::LocalizationScoreOptions localization;
  int follower_trials = 100;
  FloorTransform world_from_map;
};

// The bench run's pieces: the capture (with ground_truth/), the map bundle
// it built (with drift_walk/ and metrics.json) and the route options.
Result<TaskTruth> LoadTaskTruth(const std::filesystem::path& capture_dir,
                                const std::filesystem::path& map_dir,
                                const routing::RouteOptions& route);

// The ids the pack asks for (search queries of the store's kind, the second
// walk's frames, the scenarios).
Result<TaskIds> IdsOf(const TaskTruth& truth);

// {"version", "submission": name, "covered": [...], "missing": [...],
//  "mapping": {...}, "products": {...}, "search": {...},
//  "localization": {...}, "instructions": {...}} (absent tasks: missing).
Result<nlohmann::json> GradeSubmission(const Submission& submission,
                                       const TaskTruth& truth);

}  // namespace gist::harness::tasks
