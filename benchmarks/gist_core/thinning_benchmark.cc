// Zhang–Suen thinning of a store's free-space mask (paper §3.4), ours against
// OpenCV's, on the seed-1 masks of paper-grocery and warehouse:
//   BM_ThinningOpenCv  cv::ximgproc::thinning(THINNING_ZHANGSUEN)
//   BM_ThinningOurs    topology::ThinZhangSuen (pixel-identical; checked once
//                      before timing, the benchmark errors out otherwise)
// The ratio of the two is the speed-up; run both in one process, e.g.
//   gist_core_benchmark --benchmark_filter=Thinning --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cstdint>
#include <map>
#include <opencv2/ximgproc.hpp>
#include <string>

#include "common/cached_store.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/thinning.h"

namespace gist::topology {
namespace {

// 255 on free cells, 0 elsewhere; generated once per preset.
const cv::Mat& FreeSpaceMask(const std::string& preset) {
  static std::map<std::string, cv::Mat> masks;
  cv::Mat& mask = masks[preset];
  if (mask.empty()) {
    const map::OccupancyGrid& grid =
        test_support::CachedStore(preset, 1).occupancy;
    mask = cv::Mat(grid.height(), grid.width(), CV_8UC1, cv::Scalar(0));
    for (int row = 0; row < grid.height(); ++row) {
      uint8_t* out = mask.ptr<uint8_t>(grid.height() - 1 - row);
      for (int col = 0; col < grid.width(); ++col) {
        if (grid.at(col, row) == map::Cell::kFree) out[col] = 255;
      }
    }
  }
  return mask;
}

void SetCounters(benchmark::State& state, const cv::Mat& mask) {
  state.counters["pixels"] = static_cast<double>(mask.total());
  state.counters["free"] = static_cast<double>(cv::countNonZero(mask));
}

void BM_ThinningOpenCv(benchmark::State& state, const char* preset) {
  const cv::Mat& mask = FreeSpaceMask(preset);
  cv::Mat skeleton;
  for (auto _ : state) {
    cv::ximgproc::thinning(mask, skeleton, cv::ximgproc::THINNING_ZHANGSUEN);
    benchmark::DoNotOptimize(skeleton.data);
  }
  SetCounters(state, mask);
}

void BM_ThinningOurs(benchmark::State& state, const char* preset) {
  const cv::Mat& mask = FreeSpaceMask(preset);
  {
    Result<cv::Mat> ours = ThinZhangSuen(mask);
    if (!ours) {
      state.SkipWithError(ours.error().message.c_str());
      return;
    }
    cv::Mat reference;
    cv::ximgproc::thinning(mask, reference, cv::ximgproc::THINNING_ZHANGSUEN);
    if (cv::countNonZero(*ours != reference) != 0) {
      state.SkipWithError("ThinZhangSuen differs from OpenCV's thinning");
      return;
    }
  }
  for (auto _ : state) {
    Result<cv::Mat> skeleton = ThinZhangSuen(mask);
    benchmark::DoNotOptimize(skeleton->data);
  }
  SetCounters(state, mask);
}

BENCHMARK_CAPTURE(BM_ThinningOpenCv, paper - grocery, "paper-grocery")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ThinningOurs, paper - grocery, "paper-grocery")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ThinningOpenCv, warehouse, "warehouse")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ThinningOurs, warehouse, "warehouse")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gist::topology
