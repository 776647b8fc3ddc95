// A task pack: what a method may see of a bench run, and nothing it may not
// (`gist tasks export BENCH_OUT --out PACK`). The ground truth stays in the
// bench folder, which `gist score` reads.
//
//   PACK/tasks.json                 format_version, the store (preset, kind
//                                   and an opaque id, not its seed: the
//                                   generator is public, and a seed would
//                                   hand out the truth), the map frame,
//                                   each task with its
//                                   inputs and the submission files it
//                                   expects (tasks/submission.h)
//   PACK/capture/                   the mapping walk: RGB, depth,
//                                   confidence, camera matrix, odometry, IMU
//                                   (no ground_truth/)
//   PACK/localization/walk/         the second walk through the drifted
//                                   store: the localization queries, frames
//                                   0..n-1 (rgb/, depth/, confidence/,
//                                   camera_matrix.csv, frames.csv with each
//                                   frame's timestamp and intrinsics; no
//                                   pose, no IMU, no ground_truth/)
//   PACK/search/queries.json        [{"id", "text"}]: what a shopper types
//   PACK/instructions/scenarios.json
//                                   [{"id", "target", "start": {"position_m",
//                                   "yaw_deg"}}]: from where to which product
//
// Files are hard links into the bench folder where the file system allows
// (copies otherwise): a pack costs no disk, and a pack's files are never
// written to.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "gist/common/status.h"
#include "gist/routing/route.h"
#include "tasks/grading.h"
#include "tasks/submission.h"

namespace gist::harness::tasks {

inline constexpr int kTaskPackFormatVersion = 1;

// Where a finished `gist bench` run keeps its stages (OUT/stages.json: the
// stage cache may live elsewhere, --cache).
struct BenchRun {
  std::filesystem::path out;
  std::filesystem::path store_dir, capture_dir, map_dir;
  routing::RouteOptions route;  // the map's, from map.json
};

// Written by `gist bench` once its map stage is done.
Status WriteBenchStages(const std::filesystem::path& out,
                        const std::filesystem::path& store_dir,
                        const std::filesystem::path& capture_dir,
                        const std::filesystem::path& map_dir);
Result<BenchRun> OpenBenchRun(const std::filesystem::path& bench_out);

// The pack's name for the store behind `truth` (StoreId): a hash of its
// scene, so a pack names its store without giving its seed away.
std::string StoreId(const TaskTruth& truth);

struct TaskPack {
  std::filesystem::path dir;
  std::string preset;
  std::string store_id;
  TaskIds ids;
  std::vector<std::string> scenario_targets;  // parallel to ids.scenarios
  nlohmann::json doc;                         // tasks.json
};

// Writes the pack into `dir` (a fresh staging folder).
Status ExportTaskPack(const BenchRun& run,
                      const TaskTruth& truth,
                      const std::filesystem::path& dir);
Result<TaskPack> ReadTaskPack(const std::filesystem::path& dir);

// FailedPrecondition unless `pack` was exported from the bench run whose
// truth is `truth` (same store, same ids).
Status CheckPackMatches(const TaskPack& pack, const TaskTruth& truth);

}  // namespace gist::harness::tasks
