// The one-shot semantic localizer's speed (paper §4.3):
//   BM_PoseMapBuild      the pose map of paper-grocery seed 1: its ground-truth
//                        occupancy (0.05 m) and one product per placement
//                        (brand + category from the catalogue); rays, texts,
//                        TF-IDF fit and encoding. Counter poses.
//   BM_QueryLatency      one query excluding perception on that pose map:
//                        encode the labels, score every pose, top-5;
//                        arg = threads (1, 2).
//   BM_TopK10k           the reference: brute-force 10k × 768 cosine
//                        top-5 (random unit rows); arg = threads.
//   BM_Scan1M            warehouse scale: 1M poses × 768 floats (3.1 GB) top-5
//                        on 2 threads; counters GB/s, and bandwidth_ratio =
//                        scan bytes/s ÷ the bytes/s of a plain 2-thread
//                        streaming read (sum) of the same matrix measured in
//                        the same run (target ≥ 0.8).
//   gist_core_benchmark --benchmark_filter='PoseMap|Query|TopK|Scan1M'
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "common/cached_store.h"
#include "gist/common/random.h"
#include "gist/localize/localizer.h"
#include "gist/localize/pose_map.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace gist::localize {
namespace {

std::vector<semantic::Product> StoreProducts() {
  const auto& store = test_support::CachedStore("paper-grocery");
  std::vector<semantic::Product> out;
  for (const auto& p : store.scene.placements) {
    const scenes::Sku* sku = store.catalogue.Find(p.sku_id);
    if (!sku) continue;
    semantic::Product q;
    q.id = static_cast<int>(out.size());
    q.label.brand = sku->brand;
    q.label.category = sku->category;
    q.position_m = p.position_m.head<2>();
    q.sharp = true;
    out.push_back(q);
  }
  return out;
}

struct PaperPoseMap {
  HashedTfIdfEncoder encoder;
  PoseMap map;
};
const PaperPoseMap& Paper() {
  static const PaperPoseMap* p = [] {
    auto* pm = new PaperPoseMap;
    auto built =
        BuildPoseMap(test_support::CachedStore("paper-grocery").occupancy,
                     StoreProducts(),
                     pm->encoder,
                     LocalizerOptions{});
    GIST_CHECK(built.has_value(), built ? "" : built.error().message);
    pm->map = *std::move(built);
    return pm;
  }();
  return *p;
}

void BM_PoseMapBuild(benchmark::State& state) {
  const auto& grid = test_support::CachedStore("paper-grocery").occupancy;
  const auto products = StoreProducts();
  LocalizerOptions o;
  o.threads = static_cast<int>(state.range(0));
  int poses = 0;
  for (auto _ : state) {
    HashedTfIdfEncoder enc;
    auto pm = BuildPoseMap(grid, products, enc, o);
    poses = pm->size();
    benchmark::DoNotOptimize(pm->embeddings.data());
  }
  state.counters["poses"] = poses;
}
BENCHMARK(BM_PoseMapBuild)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_QueryLatency(benchmark::State& state) {
  const PaperPoseMap& p = Paper();
  PoseMap map = p.map;  // a copy whose thread count we set
  map.options.threads = static_cast<int>(state.range(0));
  Localizer loc(map, p.encoder);
  // A query document: the labels one pose of the map expects, plus noise.
  int probe = map.size() / 3;
  while (map.Text(probe).empty()) ++probe;
  const std::string doc = map.Text(probe) + ", tata salt";
  for (auto _ : state) {
    QueryResult q = loc.QueryText(doc, 5);
    benchmark::DoNotOptimize(q.top.data());
  }
  state.counters["poses"] = map.size();
  state.counters["bytes"] = static_cast<double>(map.embeddings.size() * 4);
}
BENCHMARK(BM_QueryLatency)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

std::vector<float> RandomRows(int64_t rows, int dim, uint64_t seed) {
  std::vector<float> m(static_cast<size_t>(rows) * dim);
  const int threads = 2;
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&, t] {
      Rng rng = Rng(seed).Fork(static_cast<uint64_t>(t));
      for (int64_t r = rows * t / threads; r < rows * (t + 1) / threads; ++r) {
        float* row = m.data() + r * dim;
        double n = 0;
        for (int i = 0; i < dim; ++i) {
          row[i] = static_cast<float>(static_cast<int64_t>(rng.Next() >> 40) -
                                      (1 << 23));
          n += double(row[i]) * row[i];
        }
        const float inv = static_cast<float>(1.0 / std::sqrt(n));
        for (int i = 0; i < dim; ++i) row[i] *= inv;
      }
    });
  }
  for (auto& w : workers) w.join();
  return m;
}

void BM_TopK10k(benchmark::State& state) {
  const int rows = 10000, dim = 768;
  static const std::vector<float> m = RandomRows(rows, dim, 3);
  const std::vector<float> q(m.begin() + 5 * dim, m.begin() + 6 * dim);
  for (auto _ : state) {
    auto top = TopKRows(
        m.data(), rows, dim, q.data(), 5, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(top.data());
  }
}
BENCHMARK(BM_TopK10k)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

#if defined(__x86_64__)
__attribute__((target("avx2"))) float SumRange(const float* p, int64_t n) {
  __m256 a0 = _mm256_setzero_ps(), a1 = _mm256_setzero_ps(),
         a2 = _mm256_setzero_ps(), a3 = _mm256_setzero_ps();
  int64_t i = 0;
  for (; i + 32 <= n; i += 32) {
    a0 = _mm256_add_ps(a0, _mm256_loadu_ps(p + i));
    a1 = _mm256_add_ps(a1, _mm256_loadu_ps(p + i + 8));
    a2 = _mm256_add_ps(a2, _mm256_loadu_ps(p + i + 16));
    a3 = _mm256_add_ps(a3, _mm256_loadu_ps(p + i + 24));
  }
  alignas(32) float s[8];
  _mm256_store_ps(s,
                  _mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
  float t = s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7];
  for (; i < n; ++i) t += p[i];
  return t;
}
#else
float SumRange(const float* p, int64_t n) {
  float t = 0;
  for (int64_t i = 0; i < n; ++i) t += p[i];
  return t;
}
#endif

// Seconds for a plain 2-thread streaming read of n floats (best of 3).
double StreamSeconds(const float* p, int64_t n) {
  double best = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    float sums[2];
    const auto t0 = std::chrono::steady_clock::now();
    std::thread a([&] { sums[0] = SumRange(p, n / 2); });
    sums[1] = SumRange(p + n / 2, n - n / 2);
    a.join();
    benchmark::DoNotOptimize(sums);
    best = std::min(
        best,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count());
  }
  return best;
}

void BM_Scan1M(benchmark::State& state) {
  const int64_t rows = 1 << 20;
  const int dim = 768;
  static const std::vector<float> m = RandomRows(rows, dim, 4);
  const std::vector<float> q(m.begin(), m.begin() + dim);
  const double bytes = static_cast<double>(m.size()) * sizeof(float);
  const double stream_s =
      StreamSeconds(m.data(), static_cast<int64_t>(m.size()));
  for (auto _ : state) {
    auto top = TopKRows(m.data(), rows, dim, q.data(), 5, 2);
    benchmark::DoNotOptimize(top.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * state.iterations());
  state.counters["stream_GBps"] = bytes / stream_s / 1e9;
  // A rate counter divides by the total (real) time of the iterations:
  // iterations × stream_s / total = stream_s / scan_s per iteration, i.e.
  // the scan's bytes/s over the streaming read's.
  state.counters["bandwidth_ratio"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * stream_s,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Scan1M)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

}  // namespace
}  // namespace gist::localize
