// Pose refinement's kernels: one local scan match (correlative search +
// Ceres refinement), one loop-closure search (branch and bound against the
// exhaustive search of the same window, the peer it must beat), and one
// pose-graph optimisation of a paper-sized walk.
//
//   build/release/bin/gist_core_benchmark --benchmark_filter='Scan|PoseGraph'
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "gist/map/pose_graph_2d.h"
#include "gist/map/scan_matching.h"

namespace gist::map {
namespace {

// Shelf faces of a 20 × 12 m store in the floor plane: aisle rows every
// 2.6 m, product fronts jittered by a few centimetres, every 2.5 cm.
std::vector<Eigen::Vector2f> StoreSlice() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.04f, 0.04f);
  std::vector<Eigen::Vector2f> pts;
  for (int row = 0; row < 5; ++row) {
    const float y0 = 1.5f + 2.6f * row;
    for (float x = 2; x <= 18; x += 0.025f) {
      pts.emplace_back(x, y0 + jitter(rng));
      pts.emplace_back(x, y0 + 0.9f + jitter(rng));
    }
  }
  for (float x = 0; x <= 20; x += 0.025f) {
    pts.emplace_back(x, 0);
    pts.emplace_back(x, 14);
  }
  return pts;
}

// What a node sees: the slice's points within 4 m of `pose`, in its frame.
std::vector<Eigen::Vector2f> Scan(const std::vector<Eigen::Vector2f>& world,
                                  const Pose2& pose) {
  std::vector<Eigen::Vector2f> out;
  const Pose2 inv = pose.Inverse();
  for (const auto& p : world)
    if ((p.cast<double>() - pose.translation()).norm() < 4.0)
      out.push_back((inv * p.cast<double>()).cast<float>());
  return VoxelFilter(out, 0.05);
}

void BM_LocalScanMatch(benchmark::State& state) {
  const auto world = StoreSlice();
  const LikelihoodField field = LikelihoodField::Build(world, {});
  const Pose2 truth{8.0, 2.85, 0.1};
  const auto scan = Scan(world, truth);
  const Pose2 predicted{8.04, 2.82, 0.11};
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        MatchScan(field, scan, predicted, {0.1, 0.026}, {}));
  }
  state.counters["points"] = static_cast<double>(scan.size());
}
BENCHMARK(BM_LocalScanMatch)->Unit(benchmark::kMillisecond);

void BM_LikelihoodField(benchmark::State& state) {
  const auto world = StoreSlice();
  for (auto _ : state)
    benchmark::DoNotOptimize(LikelihoodField::Build(world, {}));
  state.counters["points"] = static_cast<double>(world.size());
}
BENCHMARK(BM_LikelihoodField)->Unit(benchmark::kMillisecond);

// A loop-closure window: ±1.5 m, ±6°. Arg 0: branch and bound; 1: the
// exhaustive search of the same grid (the peer).
void BM_LoopClosureSearch(benchmark::State& state) {
  const auto world = StoreSlice();
  const LikelihoodField field = LikelihoodField::Build(world, {});
  const Pose2 truth{10.0, 5.45, -0.05};
  const auto scan = VoxelFilter(Scan(world, truth), 0.1);
  const Pose2 predicted{10.9, 5.0, 0.0};
  ScanMatchOptions o;
  o.refine = false;
  const CorrelativeWindow w{1.5, 6.0 * 3.14159265 / 180};
  for (auto _ : state) {
    benchmark::DoNotOptimize(state.range(0) == 0
                                 ? SearchScan(field, scan, predicted, w, o)
                                 : MatchScan(field, scan, predicted, w, o));
  }
  state.counters["points"] = static_cast<double>(scan.size());
}
BENCHMARK(BM_LoopClosureSearch)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("exhaustive")
    ->Unit(benchmark::kMillisecond);

// The paper walk's graph: 1,500 nodes, odometry with a yaw bias, a closure
// every 15 nodes back to a node 300 earlier.
void BM_PoseGraphOptimize(benchmark::State& state) {
  const int n = 1500;
  std::vector<Pose2> truth;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * 3.14159265 * i / 300;  // five laps of a circle
    truth.push_back(
        {15 * std::cos(a), 15 * std::sin(a), WrapAngle(a + 1.5708)});
  }
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph2d g;
    g.AddNode(truth[0]);
    for (int i = 1; i < n; ++i) {
      Pose2 rel = truth[i - 1].Inverse() * truth[i];
      rel.yaw += 0.002;
      g.AddNode(g.pose(i - 1) * rel);
      g.AddConstraint({i - 1, i, rel, 0.02, 0.003, false});
    }
    for (int i = 300; i < n; i += 15)
      g.AddConstraint(
          {i - 300, i, truth[i - 300].Inverse() * truth[i], 0.05, 0.01, true});
    state.ResumeTiming();
    benchmark::DoNotOptimize(g.Optimize({100, 3.0}));
  }
}
BENCHMARK(BM_PoseGraphOptimize)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gist::map
