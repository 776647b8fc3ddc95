// Occupancy grid build throughput (map::BuildOccupancy, paper §3.1) on a
// depth-only capture of the seed-1 ci-small store:
//   gist_core_benchmark --benchmark_filter=Occupancy --benchmark_repetitions=3
//
// The capture is rendered once per process into a temp folder (removed at
// exit): the scanning walk at its mean speed, a frame every 0.1 s (as the
// paper's 6× subsampling of 60 Hz), 256×192 depth and confidence from the
// Embree LiDAR model, default odometry drift, no RGB. Timed: the whole build
// (floor estimate, PNG decoding, carving, decision), default options but the
// thread count (the Arg). The frames_per_s counter is the throughput; the
// time column is per build.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <optional>
#include <thread>
#include <vector>

#include "common/cached_store.h"
#include "gist/capture/capture.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/trajectory.h"
#include "gist/map/occupancy_builder.h"

namespace gist::map {
namespace {
namespace fs = std::filesystem;

// Depth + confidence frames along the walk (true poses), odometry.csv from
// the drifting odometry: RenderCapture's depth half.
Status WriteDepthCapture(const generators::GeneratedStore& store,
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
  const int frames = static_cast<int>((walk.truth.size() + every - 1) / every);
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
  return writer.Finish(odometry, {});
}

struct SmallCapture {
  fs::path dir;
  std::optional<capture::Capture> capture;
  ~SmallCapture() { fs::remove_all(dir); }
};

const capture::Capture& Small() {
  static const SmallCapture small = [] {
    SmallCapture out;
    out.dir = fs::temp_directory_path() /
              ("gist_occupancy_benchmark_" + std::to_string(::getpid()));
    fs::remove_all(out.dir);
    generators::RenderOptions options;
    options.trajectory.target_duration_s = 0;  // walk at the mean speed
    const Status s = WriteDepthCapture(
        test_support::CachedStore("ci-small", 1), options, 1, out.dir);
    GIST_CHECK(s.has_value(), s.has_value() ? "" : s.error().message);
    auto capture = capture::Capture::Open(out.dir);
    GIST_CHECK(capture.has_value(),
               capture.has_value() ? "" : capture.error().message);
    out.capture = *std::move(capture);
    return out;
  }();
  return *small.capture;
}

void BM_OccupancyBuild(benchmark::State& state) {
  const capture::Capture& capture = Small();
  OccupancyOptions options;
  options.threads = static_cast<int>(state.range(0));
  int64_t frames = 0;
  for (auto _ : state) {
    auto build = BuildOccupancy(capture, options);
    if (!build) {
      state.SkipWithError(build.error().message.c_str());
      return;
    }
    frames += build->frames_used;
    benchmark::DoNotOptimize(build->grid.cells().data());
  }
  state.counters["frames"] = static_cast<double>(capture.size());
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OccupancyBuild)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace gist::map
