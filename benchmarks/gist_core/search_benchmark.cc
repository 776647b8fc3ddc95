// Intent-aware search queries (paper §4.2) over a synthetic product map:
//   gist_core_benchmark --benchmark_filter=Search --benchmark_repetitions=5
//
// The map holds N products (100, 300, 1000) drawn with a fixed seed from the
// shipped ontology: a random category, one of its product types, one of ten
// brands, the category's display name as the label's category text, random
// positions in a 20 × 17 m store. Each query kind is timed on its own:
// exact name, misspelt name, brand only, category only, attribute intent
// ("vegan protein"), dish decomposition ("biryani ingredients", ten
// sub-searches), and a query nothing matches (the full fuzzy ladder).
// Target: < 5 ms per query at 300 products. Construction (per-product
// canonicalisation) is timed separately.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "gist/common/random.h"
#include "gist/semantic/search.h"

namespace gist::semantic {
namespace {

const Ontology& Shipped() {
  static const Ontology* o = [] {
    auto loaded = Ontology::Load(Ontology::DefaultPath());
    if (!loaded) std::abort();
    return new Ontology(std::move(*loaded));
  }();
  return *o;
}

std::vector<Product> SyntheticProducts(int n) {
  static const char* kBrands[] = {"Laxmi",
                                  "Swad",
                                  "Deep",
                                  "Haldiram's",
                                  "MDH",
                                  "Everest",
                                  "Parle",
                                  "Britannia",
                                  "Tata",
                                  "Amul"};
  const Ontology& o = Shipped();
  Rng rng(42);
  std::vector<Product> out;
  for (int i = 0; i < n; ++i) {
    const auto& c =
        o.categories()[rng.UniformInt(0, o.categories().size() - 1)];
    Product p;
    p.id = i;
    p.label.brand = kBrands[rng.UniformInt(0, 9)];
    const std::string type =
        c.product_types.empty()
            ? c.name
            : c.product_types[rng.UniformInt(0, c.product_types.size() - 1)]
                  .name;
    p.label.name = p.label.brand + " " + type;
    p.label.category = c.name;
    p.position_m = {rng.Uniform(0, 20), rng.Uniform(0, 17)};
    p.access_m = p.position_m;
    p.sharp = true;
    out.push_back(std::move(p));
  }
  // The products the exact-name queries look for.
  out[0].label.name = "Laxmi Basmati Rice";
  out[0].label.category = "Rice";
  return out;
}

const char* kQueries[] = {"Laxmi Basmati Rice",
                          "basmtai rice",
                          "haldirams",
                          "dal",
                          "vegan protein",
                          "biryani ingredients",
                          "xqzvbnm wqrtp"};
const char* kNames[] = {
    "exact", "misspelt", "brand", "category", "attribute", "dish", "nothing"};

void BM_Search(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int q = static_cast<int>(state.range(1));
  ProductSearch search(Shipped(), SyntheticProducts(n));
  size_t hits = 0;
  for (auto _ : state) {
    auto a = search.Search(kQueries[q]);
    hits = a->hits.size();
    benchmark::DoNotOptimize(a);
  }
  state.SetLabel(std::string(kNames[q]) + " '" + kQueries[q] + "'");
  state.counters["hits"] = static_cast<double>(hits);
}
BENCHMARK(BM_Search)
    ->ArgsProduct({{100, 300, 1000}, {0, 1, 2, 3, 4, 5, 6}})
    ->Unit(benchmark::kMicrosecond);

void BM_SearchBuild(benchmark::State& state) {
  const std::vector<Product> products =
      SyntheticProducts(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    ProductSearch search(Shipped(), products);
    benchmark::DoNotOptimize(search);
  }
}
BENCHMARK(BM_SearchBuild)->Arg(300)->Unit(benchmark::kMicrosecond);

void BM_OntologyLoad(benchmark::State& state) {
  for (auto _ : state) {
    auto o = Ontology::Load(Ontology::DefaultPath());
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_OntologyLoad)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gist::semantic
