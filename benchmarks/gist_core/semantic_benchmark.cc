// The semantic map's per-frame costs (paper §3.2):
//   BM_ClassicalEmbed      the classical descriptor of one 960×720 frame
//                          (INTER_AREA to 128×96, histograms)
//   BM_SelectKeyframes     JPEG decode + embed + filter over a written
//                          capture of 960×720 frames, arg = threads; the
//                          frames_per_second counter is the throughput
//   BM_LaplacianVariance   the sharpness of a 200×200 crop
//   gist_core_benchmark --benchmark_filter='Embed|Keyframes|Laplacian'
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "gist/capture/capture.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/frame_embedder.h"
#include "gist/semantic/keyframes.h"

namespace gist::semantic {
namespace {
namespace fs = std::filesystem;

// Coloured boxes and lines on grey: JPEG-compresses like a shelf (edges,
// flat areas), which matters for the decode time.
cv::Mat ShelfLikeFrame(uint32_t seed, int width = 960, int height = 720) {
  std::mt19937 rng(seed);
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(120, 120, 120));
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1),
      side(10, 120), c(0, 255);
  for (int i = 0; i < 300; ++i) {
    cv::rectangle(img,
                  cv::Rect(x(rng), y(rng), side(rng), side(rng)),
                  cv::Scalar(c(rng), c(rng), c(rng)),
                  cv::FILLED);
  }
  cv::Mat noise(height, width, CV_8UC3);
  cv::randn(noise, cv::Scalar::all(0), cv::Scalar::all(6));
  img += noise;
  return img;
}

void BM_ClassicalEmbed(benchmark::State& state) {
  const cv::Mat frame = ShelfLikeFrame(1);
  auto embedder = MakeClassicalEmbedder({});
  for (auto _ : state) {
    auto e = embedder->Embed(frame);
    if (!e) {
      state.SkipWithError(e.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(e->data());
  }
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClassicalEmbed)->Unit(benchmark::kMicrosecond)->UseRealTime();

// A 120-frame capture of 960×720 JPEGs (quality 92, as the simulator
// writes), written once per process.
const capture::Capture& BenchCapture() {
  static const capture::Capture cap = [] {
    const fs::path dir =
        fs::temp_directory_path() /
        ("gist_semantic_benchmark_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const capture::Intrinsics k{700, 700, 480, 360, 960, 720};
    auto writer = capture::CaptureWriter::Create(dir, k, {});
    GIST_CHECK(writer.has_value(), "capture writer");
    const cv::Mat depth(capture::kDepthHeight,
                        capture::kDepthWidth,
                        CV_16UC1,
                        cv::Scalar(1500));
    std::vector<capture::Frame> frames;
    for (int i = 0; i < 120; ++i) {
      GIST_CHECK(writer->WriteFrame(i, ShelfLikeFrame(100 + i / 10), depth, {})
                     .has_value(),
                 "write frame");
      capture::Frame f;
      f.index = i;
      f.id = capture::FrameId(i);
      f.timestamp_s = i / 10.0;
      frames.push_back(f);
    }
    GIST_CHECK(writer->Finish(frames, {}).has_value(), "finish capture");
    auto c = capture::Capture::Open(dir);
    GIST_CHECK(c.has_value(), "open capture");
    return std::move(*c);
  }();
  return cap;
}

void BM_SelectKeyframes(benchmark::State& state) {
  const capture::Capture& cap = BenchCapture();
  auto embedder = MakeClassicalEmbedder({});
  KeyframeOptions o;
  o.threads = static_cast<int>(state.range(0));
  int64_t frames = 0;
  size_t kept = 0;
  for (auto _ : state) {
    auto r = SelectKeyframes(cap, *embedder, o, NullProgress());
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    frames += r->frames_considered;
    kept = r->keyframes.size();
  }
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["keyframes"] = static_cast<double>(kept);
}
BENCHMARK(BM_SelectKeyframes)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_LaplacianVariance(benchmark::State& state) {
  const cv::Mat crop = ShelfLikeFrame(3, 200, 200);
  for (auto _ : state) benchmark::DoNotOptimize(LaplacianVariance(crop));
}
BENCHMARK(BM_LaplacianVariance)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace gist::semantic
