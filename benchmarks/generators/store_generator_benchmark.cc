// Generation time per preset: `generators_benchmark --benchmark_filter=Preset`.
#include <benchmark/benchmark.h>

#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

void BM_GenerateStore(benchmark::State& state, const char* preset) {
  auto spec = LoadStoreSpec(preset);
  if (!spec) {
    state.SkipWithError(spec.error().message.c_str());
    return;
  }
  uint64_t seed = 1;
  size_t placements = 0;
  for (auto _ : state) {
    auto store = GenerateStore(*spec, seed);
    if (!store) {
      state.SkipWithError(store.error().message.c_str());
      return;
    }
    placements = store->scene.placements.size();
    benchmark::DoNotOptimize(store);
  }
  state.counters["placements"] = static_cast<double>(placements);
}

BENCHMARK_CAPTURE(BM_GenerateStore, Preset / ci - small, "ci-small")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GenerateStore, Preset / paper - grocery, "paper-grocery")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GenerateStore, Preset / warehouse, "warehouse")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace gist::generators
