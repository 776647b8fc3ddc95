// Rendering throughput on paper-grocery (seed 1), cameras walking the entrance
// aisle (poses cycled), 1.35 m high, with `gist render`'s intrinsics:
//   BM_EmbreeRawRays    plain Embree primary rays at 256×192 (the reference)
//   BM_DepthRows        depth + confidence with the LiDAR model, one frame per
//                       call, whole frames per thread as BM_EmbreeRawRays
//   BM_DepthOverRaw     both alternately in one loop, per-call thread CPU:
//                       raw_over_depth = raw CPU / depth CPU, the throughput
//                       ratio, robust to other load on the machine
//   BM_DepthFrame       depth + confidence, rows split over 2 threads inside
//                       one call
//   BM_ColorFrame       RGB 960×720 (motion blur) + instance ids, OSMesa
//   BM_WholeFrame       depth + RGB + ids: what one `gist render` worker does
//   BM_BuildSceneMesh, BM_BuildBvh  one-off set-up costs
// ->Threads(2) runs two workers at once, as `gist render` does on 2 cores;
// items_per_second is then frames/s over both. The colour benchmarks measure
// process CPU (llvmpipe's raster threads included): on an otherwise idle
// machine frames/s ≈ cores / CPU per frame, which is the figure to compare
// when others share the cores. The colour benchmarks' previous pose is the
// previous aisle pose (0.5 m and up to 40° away): far more motion than the
// 60 Hz step `gist render` blurs over, so the blur costs more here.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <vector>

#include "common/cached_store.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

const GeneratedStore& Paper() {
  return test_support::CachedStore("paper-grocery", 1);
}

const SceneMesh& PaperMesh() {
  static const SceneMesh mesh = [] {
    auto assets = AssetLibrary::LoadEmbedded();
    GIST_CHECK(assets.has_value(), "assets");
    auto m = BuildSceneMesh(Paper().scene, Paper().catalogue, *assets);
    GIST_CHECK(m.has_value(), m.has_value() ? "" : m.error().message);
    return *std::move(m);
  }();
  return mesh;
}

const DepthRenderer& PaperRenderer() {
  static const std::unique_ptr<DepthRenderer> renderer = [] {
    auto r = DepthRenderer::Create(PaperMesh(), LidarOptions());
    GIST_CHECK(r.has_value(), r.has_value() ? "" : r.error().message);
    return *std::move(r);
  }();
  return *renderer;
}

capture::Intrinsics DepthK() {
  return RgbIntrinsics(RenderOptions{})
      .Scaled(capture::kDepthWidth, capture::kDepthHeight);
}

// Along the entrance aisle every 0.5 m, looking ahead and ±40° to the sides.
std::vector<Eigen::Isometry3d> AislePoses() {
  const auto& e = Paper().scene.entrance;
  const Eigen::Vector2d fwd(std::cos(e.yaw_rad), std::sin(e.yaw_rad));
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector2d p = e.p_m + 0.5 * (i + 1) * fwd;
    const double yaw = e.yaw_rad + (i % 3 - 1) * 40.0 * M_PI / 180;
    const Eigen::Vector3d z_c = WorldFromPlan(std::cos(yaw), std::sin(yaw), 0);
    const Eigen::Vector3d y_c(0, -1, 0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = y_c.cross(z_c);
    T.linear().col(1) = y_c;
    T.linear().col(2) = z_c;
    T.translation() = WorldFromPlan(p.x(), p.y(), 1.35);
    poses.push_back(T);
  }
  return poses;
}

void BM_EmbreeRawRays(benchmark::State& state) {
  const DepthRenderer& r = PaperRenderer();
  const auto poses = AislePoses();
  const capture::Intrinsics K = DepthK();
  cv::Mat depth;
  size_t i = 0;
  for (auto _ : state) {
    r.RenderRaw(poses[i++ % poses.size()], K, &depth);
    benchmark::DoNotOptimize(depth.data);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * K.width * K.height,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EmbreeRawRays)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Threads(1)
    ->Threads(2);

void BM_DepthFrame(benchmark::State& state) {
  const DepthRenderer& r = PaperRenderer();
  const auto poses = AislePoses();
  const capture::Intrinsics K = DepthK();
  cv::Mat depth_mm, confidence;
  uint64_t frame = 0;
  for (auto _ : state) {
    r.Render(poses[frame % poses.size()], K, frame, &depth_mm, &confidence);
    ++frame;
    benchmark::DoNotOptimize(depth_mm.data);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * K.width * K.height,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DepthFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_DepthOverRaw(benchmark::State& state) {
  const DepthRenderer& r = PaperRenderer();
  const auto poses = AislePoses();
  const capture::Intrinsics K = DepthK();
  cv::Mat raw, depth_mm, confidence;
  double raw_s = 0, depth_s = 0;
  uint64_t frame = 0;
  for (auto _ : state) {
    const auto& pose = poses[frame % poses.size()];
    const double t0 = ThreadCpuSeconds();
    r.RenderRaw(pose, K, &raw);
    const double t1 = ThreadCpuSeconds();
    r.RenderRows(pose, K, frame, 0, K.height, &depth_mm, &confidence);
    const double t2 = ThreadCpuSeconds();
    raw_s += t1 - t0;
    depth_s += t2 - t1;
    ++frame;
    benchmark::DoNotOptimize(raw.data);
    benchmark::DoNotOptimize(depth_mm.data);
  }
  const double n = static_cast<double>(state.iterations());
  // Averaged over the threads (each thread's own loop).
  const auto avg = [](double v) {
    return benchmark::Counter(v, benchmark::Counter::kAvgThreads);
  };
  state.counters["raw_ms"] = avg(1e3 * raw_s / n);
  state.counters["depth_ms"] = avg(1e3 * depth_s / n);
  state.counters["raw_over_depth"] = avg(depth_s > 0 ? raw_s / depth_s : 0);
}
BENCHMARK(BM_DepthOverRaw)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Threads(1)
    ->Threads(2);

void BM_DepthRows(benchmark::State& state) {
  const DepthRenderer& r = PaperRenderer();
  const auto poses = AislePoses();
  const capture::Intrinsics K = DepthK();
  cv::Mat depth_mm, confidence;
  uint64_t frame = 0;
  for (auto _ : state) {
    r.RenderRows(poses[frame % poses.size()],
                 K,
                 frame,
                 0,
                 K.height,
                 &depth_mm,
                 &confidence);
    ++frame;
    benchmark::DoNotOptimize(depth_mm.data);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_DepthRows)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Threads(1)
    ->Threads(2);

// Each benchmark thread owns its OSMesa context, as each render worker does.
std::unique_ptr<ColorRenderer> MakeColor() {
  auto c = ColorRenderer::Create(
      PaperMesh(), RgbIntrinsics(RenderOptions{}), ColorOptions());
  GIST_CHECK(c.has_value(), c.has_value() ? "" : c.error().message);
  return *std::move(c);
}

void BM_ColorFrame(benchmark::State& state) {
  PaperMesh();  // built once, outside the timing, by whichever thread is first
  auto color = MakeColor();
  const auto poses = AislePoses();
  cv::Mat rgb, ids;
  size_t i = 0;
  for (auto _ : state) {
    const auto& pose = poses[i % poses.size()];
    const auto& prev = poses[(i + poses.size() - 1) % poses.size()];
    GIST_CHECK(color->Render(prev, pose, &rgb, &ids).has_value(), "render");
    ++i;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_ColorFrame)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Threads(1)
    ->Threads(2);

void BM_WholeFrame(benchmark::State& state) {
  const DepthRenderer& r = PaperRenderer();
  auto color = MakeColor();
  const auto poses = AislePoses();
  const capture::Intrinsics K = DepthK();
  cv::Mat rgb, ids, depth_mm, confidence;
  size_t i = 0;
  for (auto _ : state) {
    const auto& pose = poses[i % poses.size()];
    const auto& prev = poses[(i + poses.size() - 1) % poses.size()];
    r.RenderRows(pose, K, i, 0, K.height, &depth_mm, &confidence);
    GIST_CHECK(color->Render(prev, pose, &rgb, &ids).has_value(), "render");
    ++i;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_WholeFrame)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Threads(1)
    ->Threads(2);

void BM_BuildSceneMesh(benchmark::State& state) {
  const GeneratedStore& store = Paper();
  const AssetLibrary assets;
  size_t triangles = 0, textures = 0;
  for (auto _ : state) {
    auto m = BuildSceneMesh(store.scene, store.catalogue, assets);
    if (!m) {
      state.SkipWithError(m.error().message.c_str());
      return;
    }
    triangles = m->triangle_count();
    textures = m->textures.size();
    benchmark::DoNotOptimize(m);
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["textures"] = static_cast<double>(textures);
}
BENCHMARK(BM_BuildSceneMesh)->Unit(benchmark::kMillisecond);

void BM_BuildBvh(benchmark::State& state) {
  const SceneMesh& mesh = PaperMesh();
  for (auto _ : state) {
    auto r = DepthRenderer::Create(mesh, LidarOptions());
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(r);
  }
  state.counters["triangles"] = static_cast<double>(mesh.triangle_count());
}
BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace gist::generators
