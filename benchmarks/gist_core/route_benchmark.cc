// Route queries (Router with virtual nodes, paper §3.4/§4.4) on store graphs:
//   gist_core_benchmark --benchmark_filter=Route --benchmark_repetitions=5
//
// Three graphs, each with 512 fixed-seed queries cycled through:
//  * Lattice/<spacing>: a synthetic store of the paper-grocery's size (19 ×
//    17 m): nine vertical aisles 2.1 m apart, three cross aisles, nodes every
//    1 m (167 nodes) or 0.5 m (351), 5 cm of skeleton jitter; shelves
//    between the aisles are occupied in the grid. Goals are products on the
//    shelf faces (0.7 m off an aisle's centre line), starts are shoppers in
//    the aisles.
//  * PaperGrocery: topology::BuildTopology on the seed-1 paper-grocery
//    ground-truth occupancy; goals are its product placements, starts points
//    of its aisle graph (free floor). Queries the route rejects (a start the
//    map marks occupied) are dropped before timing.
// The time column is the mean per query; p50_us and p90_us are the per-query
// median and 90th percentile from timing each query separately.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <utility>
#include <vector>

#include "common/cached_store.h"
#include "gist/common/random.h"
#include "gist/routing/route.h"
#include "gist/topology/topology_builder.h"

namespace gist::routing {
namespace {

using Eigen::Vector2d;

constexpr double kWidthM = 19.0;
constexpr double kHeightM = 17.0;
constexpr int kAisles = 9;
constexpr double kAisleX0M = 1.1;
constexpr double kAislePitchM = 2.1;
constexpr double kCrossYM[] = {1.0, 8.5, 16.0};
constexpr double kJitterM = 0.05;
constexpr double kShelfDepthM = 1.0;  // aisles are pitch − depth = 1.1 m wide
constexpr double kProductOffsetM = 0.7;

struct Query {
  Vector2d from_m;
  Vector2d to_m;
};

struct Store {
  topology::Graph graph;
  map::OccupancyGrid grid;
  std::vector<Query> queries;
};

std::vector<Query> LatticeQueries(int count) {
  Rng rng(7);
  std::vector<Query> out;
  const auto aisle_point = [&](double lateral_m) {
    const int aisle = static_cast<int>(rng.UniformInt(0, kAisles - 1));
    return Vector2d(kAisleX0M + aisle * kAislePitchM + lateral_m,
                    rng.Uniform(kCrossYM[0], kCrossYM[2]));
  };
  for (int i = 0; i < count; ++i) {
    const double side = rng.Bernoulli(0.5) ? 1.0 : -1.0;
    out.push_back({aisle_point(rng.Uniform(-0.3, 0.3)),
                   aisle_point(side * kProductOffsetM)});
  }
  return out;
}

Store Lattice(double node_spacing_m) {
  Rng rng(20240601);
  Store s;
  s.grid = map::OccupancyGrid(static_cast<int>(kWidthM / 0.05),
                              static_cast<int>(kHeightM / 0.05),
                              0.05,
                              {0.0, 0.0},
                              map::Cell::kFree);
  // Shelves between neighbouring aisles, broken by the cross aisles.
  for (int i = 0; i + 1 < kAisles; ++i) {
    const double cx = kAisleX0M + (i + 0.5) * kAislePitchM;
    s.grid.FillBox({cx - kShelfDepthM / 2, kCrossYM[0] + 0.8},
                   {cx + kShelfDepthM / 2, kCrossYM[1] - 0.8},
                   map::Cell::kOccupied);
    s.grid.FillBox({cx - kShelfDepthM / 2, kCrossYM[1] + 0.8},
                   {cx + kShelfDepthM / 2, kCrossYM[2] - 0.8},
                   map::Cell::kOccupied);
  }
  topology::Graph& g = s.graph;
  const auto jitter = [&] {
    return Vector2d(rng.Uniform(-kJitterM, kJitterM),
                    rng.Uniform(-kJitterM, kJitterM));
  };
  // Junctions where each aisle meets each cross aisle.
  std::vector<std::vector<int>> junction(kAisles);
  for (int i = 0; i < kAisles; ++i) {
    for (double y : kCrossYM) {
      junction[i].push_back(g.AddNode(
          Vector2d(kAisleX0M + i * kAislePitchM, y) + jitter(),
          i == 0 || i + 1 == kAisles ? topology::NodeKind::kTurn
                                     : topology::NodeKind::kJunction));
    }
  }
  // A chain of nodes ~node_spacing_m apart between two nodes.
  const auto chain = [&](int a, int b) {
    const Vector2d pa = g.node(a).position_m;
    const Vector2d pb = g.node(b).position_m;
    const int pieces =
        std::max(1, static_cast<int>((pb - pa).norm() / node_spacing_m + 0.5));
    int prev = a;
    for (int k = 1; k < pieces; ++k) {
      const int id = g.AddNode(pa + (pb - pa) * k / pieces + jitter(),
                               topology::NodeKind::kTurn);
      g.AddEdge(prev, id);
      prev = id;
    }
    g.AddEdge(prev, b);
  };
  for (int i = 0; i < kAisles; ++i) {
    for (size_t c = 0; c + 1 < std::size(kCrossYM); ++c) {
      chain(junction[i][c], junction[i][c + 1]);
    }
  }
  for (size_t c = 0; c < std::size(kCrossYM); ++c) {
    for (int i = 0; i + 1 < kAisles; ++i) {
      chain(junction[i][c], junction[i + 1][c]);
    }
  }
  s.queries = LatticeQueries(512);
  return s;
}

// The paper-grocery's own graph, from its ground-truth occupancy (generated
// once, seconds); an error skips its benchmarks.
Result<Store> PaperGrocery() {
  const auto& gen = test_support::CachedStore("paper-grocery", 1);
  GIST_ASSIGN_OR_RETURN(topology::Topology topo,
                        topology::BuildTopology(gen.occupancy, {}));
  Store s;
  s.graph = std::move(topo.graph);
  s.grid = gen.occupancy;
  const auto& aisles = gen.scene.aisle_graph;
  const auto& placements = gen.scene.placements;
  if (aisles.edges.empty() || placements.empty()) {
    return FailedPrecondition("paper-grocery has no aisle graph or products");
  }
  Rng rng(7);
  Router router;
  for (int tries = 0; tries < 4096 && s.queries.size() < 512; ++tries) {
    const auto& e = aisles.edges[rng.UniformInt(0, aisles.edges.size() - 1)];
    const double t = rng.Uniform();
    const Vector2d from =
        (1 - t) * aisles.nodes[e.a].p_m + t * aisles.nodes[e.b].p_m;
    const Vector2d to = placements[rng.UniformInt(0, placements.size() - 1)]
                            .position_m.head<2>();
    auto r = router.Route(s.graph, s.grid, from, to);
    if (r && r->ok()) s.queries.push_back({from, to});
  }
  if (s.queries.empty()) return FailedPrecondition("no routable query");
  return s;
}

void ReportPercentiles(benchmark::State& state, std::vector<double> us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p90_us"] = us[us.size() * 9 / 10];
}

void BM_Route(benchmark::State& state,
              const Store& store,
              bool use_virtual_nodes) {
  const std::vector<Query>& queries = store.queries;
  RouteOptions options;
  options.use_virtual_nodes = use_virtual_nodes;
  Router router;
  std::vector<double> us;
  us.reserve(1 << 20);
  size_t i = 0;
  double turns = 0;
  double reach_m = 0;
  int64_t routed = 0;
  for (auto _ : state) {
    const Query& q = queries[i++ % queries.size()];
    const auto t0 = std::chrono::steady_clock::now();
    auto r = router.Route(store.graph, store.grid, q.from_m, q.to_m, options);
    const auto t1 = std::chrono::steady_clock::now();
    if (!r || !r->ok()) {
      state.SkipWithError(r ? r->message.c_str() : r.error().message.c_str());
      return;
    }
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    turns += r->turn_count;
    reach_m += r->reach_distance_m;
    ++routed;
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = store.graph.num_nodes();
  state.counters["edges"] = store.graph.num_edges();
  state.counters["queries"] = static_cast<double>(queries.size());
  state.counters["mean_turns"] = turns / static_cast<double>(routed);
  state.counters["mean_reach_m"] = reach_m / static_cast<double>(routed);
  ReportPercentiles(state, std::move(us));
}

// The free function: a fresh Router (its scratch allocated) per query.
void BM_RouteFreeFunction(benchmark::State& state, const Store& store) {
  size_t i = 0;
  for (auto _ : state) {
    const Query& q = store.queries[i++ % store.queries.size()];
    auto r = Route(store.graph, store.grid, q.from_m, q.to_m);
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = store.graph.num_nodes();
}

void BM_BindToGraph(benchmark::State& state, const Store& store) {
  size_t i = 0;
  for (auto _ : state) {
    auto b = BindToGraph(store.graph,
                         store.queries[i++ % store.queries.size()].to_m);
    benchmark::DoNotOptimize(b);
  }
  state.counters["edges"] = store.graph.num_edges();
}

const Store& LatticeStore(double node_spacing_m) {
  static const Store one_m = Lattice(1.0);
  static const Store half_m = Lattice(0.5);
  return node_spacing_m == 1.0 ? one_m : half_m;
}

// Registers the benchmarks of one graph; the paper-grocery store is
// generated (seconds) only when one of its benchmarks runs.
template <typename GetStore>
void RegisterFor(const std::string& name, GetStore get) {
  const auto with = [get](auto bench, auto... args) {
    return [get, bench, args...](benchmark::State& state) {
      Result<const Store*> store = get();
      if (!store) {
        state.SkipWithError(store.error().message.c_str());
        return;
      }
      bench(state, **store, args...);
    };
  };
  benchmark::RegisterBenchmark(("BM_Route/VirtualNodes/" + name).c_str(),
                               with(BM_Route, true))
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("BM_Route/SnapToNodes/" + name).c_str(),
                               with(BM_Route, false))
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("BM_RouteFreeFunction/" + name).c_str(),
                               with(BM_RouteFreeFunction))
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark(("BM_BindToGraph/" + name).c_str(),
                               with(BM_BindToGraph))
      ->Unit(benchmark::kMicrosecond);
}

const bool kRegistered = [] {
  RegisterFor("Lattice/1m",
              []() -> Result<const Store*> { return &LatticeStore(1.0); });
  RegisterFor("Lattice/0.5m",
              []() -> Result<const Store*> { return &LatticeStore(0.5); });
  RegisterFor("PaperGrocery", []() -> Result<const Store*> {
    static const Result<Store> store = PaperGrocery();
    if (!store) return std::unexpected(store.error());
    return &*store;
  });
  return true;
}();

}  // namespace
}  // namespace gist::routing
