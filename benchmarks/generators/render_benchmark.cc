// Depth rendering throughput on paper-grocery (seed 1) at 256×192:
//   BM_EmbreeRawRays  plain primary rays, one thread (the reference)
//   BM_DepthFrame     the full LiDAR model, rows split over 2 threads
//   BM_BuildSceneMesh, BM_BuildBvh  one-off set-up costs
// Cameras walk the entrance aisle (poses cycled), 1.35 m high.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

const GeneratedStore& Paper() {
  static const GeneratedStore store = [] {
    auto spec = LoadStoreSpec("paper-grocery");
    GIST_CHECK(spec.has_value(), "preset");
    auto s = GenerateStore(*spec, 1);
    GIST_CHECK(s.has_value(), s.has_value() ? "" : s.error().message);
    return *std::move(s);
  }();
  return store;
}

const SceneMesh& PaperMesh() {
  static const SceneMesh mesh = [] {
    auto m = BuildSceneMesh(Paper().scene, Paper().catalogue, AssetLibrary());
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
  capture::Intrinsics K;
  K.width = capture::kDepthWidth;
  K.height = capture::kDepthHeight;
  K.fx = K.fy = 190.0;
  K.cx = 128.0;
  K.cy = 96.0;
  return K;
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
BENCHMARK(BM_EmbreeRawRays)->Unit(benchmark::kMillisecond)->UseRealTime();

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
