// Zone classification (paper §4.1) on a paper-size map:
//   BM_BuildZoneMap   k = 5 inverse-square voting over every free cell of a
//                     synthetic 380×340-cell grid (0.05 m, shelves and
//                     aisles, ~60 % free) with 600 voters along the shelf
//                     faces, plus the clustering; arg = threads. Counter
//                     build_ms: BuildZoneMap's own wall time
//                     (ZoneMap::seconds).
//   BM_KdTreeKnn      one k = 5 query on the 600-voter tree
//   gist_core_benchmark --benchmark_filter='ZoneMap|KdTree'
#include <benchmark/benchmark.h>

#include "gist/common/kd_tree_2d.h"
#include "gist/common/random.h"
#include "gist/semantic/zones.h"

namespace gist::semantic {
namespace {

using Eigen::Vector2d;

struct PaperMap {
  map::OccupancyGrid grid;
  std::vector<std::string> ids;
  std::vector<ZoneVoter> voters;
};

// 19 m × 17 m: a wall, 12 shelf runs 0.6 m deep with 0.9 m aisles between,
// a front and back cross aisle; 18 zones in contiguous blocks of shelf face.
const PaperMap& Map() {
  static const PaperMap m = [] {
    PaperMap p{
        map::OccupancyGrid(380, 340, 0.05, Vector2d(0, 0), map::Cell::kFree),
        {},
        {}};
    for (int z = 0; z < 18; ++z) p.ids.push_back("zone_" + std::to_string(z));
    auto& g = p.grid;
    g.FillBox({0, 0}, {19, 0.1}, map::Cell::kOccupied);
    g.FillBox({0, 16.9}, {19, 17}, map::Cell::kOccupied);
    g.FillBox({0, 0}, {0.1, 17}, map::Cell::kOccupied);
    g.FillBox({18.9, 0}, {19, 17}, map::Cell::kOccupied);
    Rng rng(1);
    const int runs = 12;
    for (int s = 0; s < runs; ++s) {
      const double x0 = 1.0 + s * 1.5;
      g.FillBox({x0, 2.5}, {x0 + 0.6, 14.5}, map::Cell::kOccupied);
      for (int i = 0; i < 50; ++i) {
        const double y = 2.6 + 11.8 * (i + rng.Uniform()) / 50.0;
        const bool left = i % 2 == 0;
        const int zone = (s * 3 + static_cast<int>(y / 4.0)) % 18;
        p.voters.push_back({Vector2d(left ? x0 - 0.05 : x0 + 0.65, y), zone});
      }
    }
    return p;
  }();
  return m;
}

void BM_BuildZoneMap(benchmark::State& state) {
  const PaperMap& m = Map();
  ZoneOptions o;
  o.threads = static_cast<int>(state.range(0));
  double seconds = 0;
  for (auto _ : state) {
    auto zones = BuildZoneMap(m.grid, m.ids, m.voters, o);
    if (!zones) {
      state.SkipWithError(zones.error().message.c_str());
      return;
    }
    seconds += zones->seconds;
    benchmark::DoNotOptimize(zones->labels.data);
  }
  state.counters["free_cells"] =
      static_cast<double>(m.grid.Count(map::Cell::kFree));
  state.counters["voters"] = static_cast<double>(m.voters.size());
  state.counters["build_ms"] =
      1e3 * seconds / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BuildZoneMap)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_KdTreeKnn(benchmark::State& state) {
  const PaperMap& m = Map();
  std::vector<Vector2d> points;
  for (const auto& v : m.voters) points.push_back(v.p_m);
  const KdTree2d tree(points);
  Rng rng(2);
  std::vector<Vector2d> queries;
  for (int i = 0; i < 4096; ++i)
    queries.emplace_back(rng.Uniform(0, 19), rng.Uniform(0, 17));
  KdTree2d::Neighbor nn[5];
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tree.Knn(queries[i++ & 4095], 5, 64.0, nn));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KdTreeKnn)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace gist::semantic
