#include "gist/metrics/occupancy_metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "common/cached_store.h"
#include "gist/capture/capture.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/trajectory.h"
#include "gist/map/occupancy_builder.h"

namespace gist::metrics {
namespace {
namespace fs = std::filesystem;
using map::Cell;
using map::OccupancyGrid;

// ---------------------------------------------------------------------------
// Exact cases on hand-made grids.

// A 10×8 truth at 0.05 m, origin (-0.1, -0.1): a wall ring one cell thick,
// free inside, one occupied cell in the middle, unknown nowhere.
OccupancyGrid Truth() {
  OccupancyGrid g(10, 8, 0.05, {-0.1, -0.1}, Cell::kOccupied);
  for (int r = 1; r < 7; ++r)
    for (int c = 1; c < 9; ++c) g.set(c, r, Cell::kFree);
  g.set(4, 4, Cell::kOccupied);
  return g;
}

TEST(ScoreOccupancy, IdenticalGridsScoreOne) {
  const OccupancyGrid t = Truth();
  const OccupancyScore s = ScoreOccupancy(t, t);
  EXPECT_EQ(s.occupied.iou, 1.0);
  EXPECT_EQ(s.occupied.precision, 1.0);
  EXPECT_EQ(s.occupied.recall, 1.0);
  EXPECT_EQ(s.free.iou, 1.0);
  EXPECT_EQ(s.free.precision, 1.0);
  EXPECT_EQ(s.free.recall, 1.0);
  EXPECT_EQ(s.coverage, 1.0);
  EXPECT_EQ(s.occupied_tolerant.precision, 1.0);
  EXPECT_EQ(s.occupied_tolerant.recall, 1.0);
  EXPECT_EQ(s.occupied_tolerant.f1, 1.0);
  EXPECT_EQ(s.built_known_off_map, 0);
  EXPECT_EQ(s.occupied.true_positive, 80 - 48 + 1);
  EXPECT_EQ(s.free.true_positive, 47);
  EXPECT_EQ(s.confusion[1][1] + s.confusion[2][2], 80);
}

TEST(ScoreOccupancy, UnknownBuildHasZeroRecallAndUndefinedPrecision) {
  const OccupancyGrid t = Truth();
  const OccupancyGrid b(10, 8, 0.05, {-0.1, -0.1}, Cell::kUnknown);
  const OccupancyScore s = ScoreOccupancy(b, t);
  EXPECT_EQ(s.occupied.recall, 0.0);
  EXPECT_EQ(s.occupied.iou, 0.0);
  EXPECT_TRUE(std::isnan(s.occupied.precision));
  EXPECT_EQ(s.free.recall, 0.0);
  EXPECT_EQ(s.coverage, 0.0);
  EXPECT_EQ(s.confusion[0][1], 47);
  EXPECT_EQ(s.confusion[0][2], 33);
  const nlohmann::json j = ToJson(s);
  EXPECT_TRUE(j["occupied"]["precision"].is_null());
  EXPECT_EQ(j["cells"]["built_unknown"]["truth_free"], 47);
}

TEST(ScoreOccupancy, CountsByHand) {
  const OccupancyGrid t = Truth();
  OccupancyGrid b = t;
  b.set(2, 2, Cell::kOccupied);  // FP occupied, FN free (2 cells off the ring)
  b.set(4, 4, Cell::kFree);      // FN occupied, FP free
  b.set(6, 5, Cell::kUnknown);   // FN free only
  b.set(0, 3, Cell::kUnknown);   // FN occupied only
  const OccupancyScore s = ScoreOccupancy(b, t);
  // Occupied: 33 truth, TP 31, FP 1, FN 2.
  EXPECT_EQ(s.occupied.true_positive, 31);
  EXPECT_EQ(s.occupied.false_positive, 1);
  EXPECT_EQ(s.occupied.false_negative, 2);
  EXPECT_DOUBLE_EQ(s.occupied.iou, 31.0 / 34.0);
  EXPECT_DOUBLE_EQ(s.occupied.precision, 31.0 / 32.0);
  EXPECT_DOUBLE_EQ(s.occupied.recall, 31.0 / 33.0);
  // Free: 47 truth, TP 45, FP 1, FN 2.
  EXPECT_DOUBLE_EQ(s.free.iou, 45.0 / 48.0);
  EXPECT_DOUBLE_EQ(s.free.precision, 45.0 / 46.0);
  EXPECT_DOUBLE_EQ(s.free.recall, 45.0 / 47.0);
  // Known: all truth free cells but (6, 5).
  EXPECT_DOUBLE_EQ(s.coverage, 46.0 / 47.0);
  // Within a cell: (2, 2) is two cells from the ring and misses; (4, 4) has
  // nothing built occupied beside it; (0, 3) has built ring cells beside it.
  EXPECT_DOUBLE_EQ(s.occupied_tolerant.precision, 31.0 / 32.0);
  EXPECT_DOUBLE_EQ(s.occupied_tolerant.recall, 32.0 / 33.0);
}

TEST(ScoreOccupancy, OneCellShiftIsWithinTolerance) {
  const OccupancyGrid t = Truth();
  // The same map one cell to the right: origin + 0.05 m.
  OccupancyGrid b(10, 8, 0.05, {-0.05, -0.1}, Cell::kUnknown);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 10; ++c) b.set(c, r, t.at(c, r));
  const OccupancyScore s = ScoreOccupancy(b, t);
  EXPECT_LT(s.occupied.iou, 0.6);
  EXPECT_EQ(s.occupied_tolerant.precision, 1.0);
  EXPECT_EQ(s.occupied_tolerant.recall, 1.0);
  // The shifted column beyond the truth's right edge is off the map.
  EXPECT_EQ(s.built_known_off_map, 8);
  OccupancyScoreOptions exact;
  exact.tolerance_cells = 0;
  const OccupancyScore e = ScoreOccupancy(b, t, exact);
  EXPECT_DOUBLE_EQ(e.occupied_tolerant.precision, e.occupied.precision);
  EXPECT_DOUBLE_EQ(e.occupied_tolerant.recall, e.occupied.recall);
}

TEST(ScoreOccupancy, ResamplesAFinerGridByCellCentres) {
  const OccupancyGrid t = Truth();
  OccupancyGrid b(20, 16, 0.025, {-0.1, -0.1}, Cell::kUnknown);
  for (int r = 0; r < 16; ++r)
    for (int c = 0; c < 20; ++c) b.set(c, r, t.at(c / 2, r / 2));
  const OccupancyScore s = ScoreOccupancy(b, t);
  EXPECT_EQ(s.occupied.iou, 1.0);
  EXPECT_EQ(s.free.iou, 1.0);
  EXPECT_EQ(s.resolution_m, 0.05);
}

TEST(ScoreOccupancy, BuiltCellsOffTheMapAreFalsePositives) {
  const OccupancyGrid t = Truth();
  // A build twice as wide, free beyond the truth's right edge.
  OccupancyGrid b(20, 8, 0.05, {-0.1, -0.1}, Cell::kFree);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 10; ++c) b.set(c, r, t.at(c, r));
  const OccupancyScore s = ScoreOccupancy(b, t);
  EXPECT_EQ(s.built_known_off_map, 80);
  EXPECT_EQ(s.confusion[1][0], 80);
  EXPECT_DOUBLE_EQ(s.free.precision, 47.0 / 127.0);
  EXPECT_EQ(s.free.recall, 1.0);
  EXPECT_EQ(s.occupied.iou, 1.0);
}

TEST(ScoreOccupancy, EmptyGridsScoreAsUnknown) {
  const OccupancyScore s = ScoreOccupancy(OccupancyGrid(), Truth());
  EXPECT_EQ(s.occupied.recall, 0.0);
  EXPECT_EQ(s.coverage, 0.0);
  const OccupancyScore none = ScoreOccupancy(OccupancyGrid(), OccupancyGrid());
  EXPECT_TRUE(std::isnan(none.free.iou));
  EXPECT_TRUE(ToJson(none)["free"]["iou"].is_null());
}

// ---------------------------------------------------------------------------
// A build from a simulated depth-only capture of a generated store.

// Renders a depth + confidence capture (no RGB) of `store` along the scanning
// walk, as RenderCapture does but without the colour renderer: depth from the
// true poses, the (drifting) odometry in odometry.csv.
Result<int> WriteDepthCapture(const generators::GeneratedStore& store,
                              const generators::RenderOptions& options,
                              uint64_t seed,
                              const fs::path& out_dir) {
  GIST_ASSIGN_OR_RETURN(const auto assets,
                        generators::AssetLibrary::LoadEmbedded());
  GIST_ASSIGN_OR_RETURN(
      const auto mesh,
      generators::BuildSceneMesh(store.scene, store.catalogue, assets));
  GIST_ASSIGN_OR_RETURN(
      const auto walk,
      generators::PlanScanWalk(store.scene, options.trajectory, seed));
  GIST_ASSIGN_OR_RETURN(auto depth,
                        generators::DepthRenderer::Create(mesh, options.lidar));
  const int every = options.trajectory.frame_every;
  int frames = static_cast<int>((walk.truth.size() + every - 1) / every);
  if (options.max_frames > 0) frames = std::min(frames, options.max_frames);
  const capture::Intrinsics rgb_k = generators::RgbIntrinsics(options);
  const capture::Intrinsics depth_k =
      rgb_k.Scaled(capture::kDepthWidth, capture::kDepthHeight);
  GIST_ASSIGN_OR_RETURN(auto writer,
                        capture::CaptureWriter::Create(out_dir, rgb_k, {}));
  std::vector<Status> status(2, Ok());
  std::vector<std::thread> pool;
  for (int t = 0; t < 2; ++t) {
    pool.emplace_back([&, t] {
      cv::Mat depth_mm, confidence;
      for (int k = t; k < frames; k += 2) {
        depth->Render(walk.truth[static_cast<size_t>(k) * every].world_T_camera,
                      depth_k,
                      seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(k),
                      &depth_mm,
                      &confidence);
        if (auto s = writer.WriteFrame(k, cv::Mat(), depth_mm, confidence);
            !s) {
          status[static_cast<size_t>(t)] = s;
          return;
        }
      }
    });
  }
  for (auto& th : pool) th.join();
  for (const Status& s : status) GIST_RETURN_IF_ERROR(s);
  std::vector<capture::Frame> odometry(static_cast<size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    const size_t pose = static_cast<size_t>(k) * every;
    capture::Frame& f = odometry[static_cast<size_t>(k)];
    f.index = k;
    f.id = capture::FrameId(k);
    f.timestamp_s = walk.truth[pose].timestamp_s;
    f.world_T_camera = walk.odometry[pose].world_T_camera;
  }
  GIST_RETURN_IF_ERROR(writer.Finish(odometry, {}));
  return frames;
}

// A depth-only capture of a generated store (seed 1), built with default
// options, the capture removed afterwards.
struct Built {
  int frames = 0;
  double render_s = 0;
  map::OccupancyBuild build;
};

Built BuildStore(const std::string& preset,
                 const generators::RenderOptions& options,
                 const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() /
      ("gist_occupancy_metrics_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  Built out;
  const auto t0 = std::chrono::steady_clock::now();
  auto frames =
      WriteDepthCapture(test_support::CachedStore(preset, 1), options, 1, dir);
  GIST_CHECK(frames.has_value(),
             frames.has_value() ? "" : frames.error().message);
  out.frames = *frames;
  out.render_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  auto capture = capture::Capture::Open(dir);
  GIST_CHECK(capture.has_value(),
             capture.has_value() ? "" : capture.error().message);
  auto build = map::BuildOccupancy(*capture, map::OccupancyOptions{});
  GIST_CHECK(build.has_value(), build.has_value() ? "" : build.error().message);
  out.build = *std::move(build);
  fs::remove_all(dir);
  return out;
}

generators::RenderOptions NoDrift(generators::RenderOptions o) {
  o.trajectory.drift_translation_fraction = 0;
  o.trajectory.drift_yaw_deg_per_min = 0;
  return o;
}

void Print(const char* what, const Built& b, const OccupancyScore& s) {
  std::printf(
      "%s: %d frames (rendered in %.1f s), built in %.2f s (%.0f frames/s); "
      "free IoU %.3f P %.3f R %.3f; occupied IoU %.3f P %.3f R %.3f; within "
      "1 cell P %.3f R %.3f F1 %.3f; coverage %.3f; floor %.3f m [%.3f, "
      "%.3f]\n",
      what,
      b.frames,
      b.render_s,
      b.build.seconds,
      b.build.frames_used / b.build.seconds,
      s.free.iou,
      s.free.precision,
      s.free.recall,
      s.occupied.iou,
      s.occupied.precision,
      s.occupied.recall,
      s.occupied_tolerant.precision,
      s.occupied_tolerant.recall,
      s.occupied_tolerant.f1,
      s.coverage,
      b.build.floor_height_m,
      b.build.floor_min_m,
      b.build.floor_max_m);
}

// ci-small seed 1: the walk at its mean speed with a frame every 0.5 s (235
// frames), perfect odometry, so that the score measures the builder rather
// than the simulated drift (which smears the map: with the default drift the
// same capture scores free IoU 0.71, occupied recall 0.57).
//
// Measured: free IoU 0.805 (P 0.893, R 0.891), occupied IoU 0.565 (P 0.827,
// R 0.640), within a cell P 0.959 R 0.838, coverage 0.965.
// Limits: free IoU and recall lose ~0.1 to the truth drawing fixtures solid
// where the sparse frames see into shelves and carve free cells, strict
// occupied precision loses ~0.15 to shelf faces on cell boundaries (their
// hits fall on both sides; the truth takes the inner cell) and to transient
// clutter (carts, crates, promo displays: real obstacles the truth omits).
// The thresholds keep ~0.05 of margin for renderer changes.
TEST(OccupancyBuild, ScoresWellOnASmallGeneratedStore) {
  generators::RenderOptions options;
  options.trajectory.target_duration_s = 0;
  options.trajectory.frame_every = 30;
  const Built b = BuildStore("ci-small", NoDrift(options), "small");
  const auto& truth = test_support::CachedStore("ci-small", 1).occupancy;
  const OccupancyScore s = ScoreOccupancy(b.build.grid, truth);
  Print("ci-small seed 1, no drift", b, s);
  EXPECT_LE(b.frames, 300);
  // The simulator's floor is at world y = 0, the phone 1.35 m above it.
  EXPECT_NEAR(b.build.floor_height_m, 0.0, 0.02);
  EXPECT_NEAR(b.build.camera_height_m, 1.35, 0.03);
  EXPECT_GE(s.free.iou, 0.75);
  EXPECT_GE(s.free.precision, 0.85);
  EXPECT_GE(s.coverage, 0.92);
  EXPECT_GE(s.occupied.recall, 0.58);
  EXPECT_GE(s.occupied_tolerant.precision, 0.9);
  EXPECT_GE(s.occupied_tolerant.recall, 0.78);
}

// The measurement of the issue (slow: renders 2 × 8700 depth frames, ~4 min
// on 2 cores):
//   metrics_tests --gtest_also_run_disabled_tests
//                 --gtest_filter='*PaperGroceryFullWalk*'
// paper-grocery seed 1, the default 14.5 min walk at 10 fps, with the default
// drift and with none.
TEST(OccupancyBuild, DISABLED_PaperGroceryFullWalk) {
  const auto& truth = test_support::CachedStore("paper-grocery", 1).occupancy;
  const generators::RenderOptions options;
  const Built drift = BuildStore("paper-grocery", options, "pg_drift");
  Print("paper-grocery seed 1, default drift",
        drift,
        ScoreOccupancy(drift.build.grid, truth));
  const Built exact = BuildStore("paper-grocery", NoDrift(options), "pg_exact");
  Print("paper-grocery seed 1, no drift",
        exact,
        ScoreOccupancy(exact.build.grid, truth));
}

}  // namespace
}  // namespace gist::metrics
