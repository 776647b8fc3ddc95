// The search query parser and matcher (semantic::ProductSearch::Search)
// over the shipped ontology and a small store of labels spelt as a VLM might.
// The input's first byte picks the options (result count, query length
// read, related hits); the rest is the query.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "gist/semantic/search.h"

namespace {

using gist::semantic::Product;

Product MakeProduct(int id,
                    const char* name,
                    const char* brand,
                    const char* category,
                    double x,
                    double y,
                    bool sharp = true) {
  Product p;
  p.id = id;
  p.label.name = name;
  p.label.brand = brand;
  p.label.category = category;
  p.position_m = {x, y};
  p.access_m = {x, y - 0.5};
  p.sharp = sharp;
  p.count = 1;
  return p;
}

const gist::semantic::ProductSearch& Search() {
  static const gist::semantic::ProductSearch* search = [] {
    auto ontology =
        gist::semantic::Ontology::Load(gist::semantic::Ontology::DefaultPath());
    if (!ontology) {
      std::fprintf(stderr, "%s\n", ontology.error().message.c_str());
      std::abort();
    }
    auto* o = new gist::semantic::Ontology(std::move(*ontology));
    std::vector<Product> products = {
        MakeProduct(0, "Laxmi Basmati Rice", "Laxmi", "Rice", 1, 1),
        MakeProduct(1, "Laxmi Chana Dal", "Laxmi", "Lentils & Pulses", 2, 1),
        MakeProduct(2, "Swad Toor Dal", "Swad", "dal", 3, 1),
        MakeProduct(3, "Deep Kabuli Chana", "Deep", "Beans", 4, 1),
        MakeProduct(4, "MDH Garam Masala", "MDH", "masala", 5, 3),
        MakeProduct(5, "Everest Chilli Powder", "Everest", "SPICES", 6, 3),
        MakeProduct(6, "Haldiram's Aloo Bhujia", "Haldiram's", "Namkeen", 7, 5),
        MakeProduct(7, "Britannia Good Day", "Britannia", "Biscuits", 9, 7),
        MakeProduct(8, "Amul Paneer", "Amul", "Dairy", 11, 9),
        MakeProduct(9, "Fortune Mustard Oil", "Fortune", "Cooking oils", 13, 3),
        MakeProduct(10, "Maggi Masala Noodles", "Maggi", "Noodles", 14, 5),
        MakeProduct(11, "Blurry Thing", "", "Rice", 15, 5, /*sharp=*/false),
    };
    return new gist::semantic::ProductSearch(*o, std::move(products));
  }();
  return *search;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  gist::semantic::SearchOptions options;
  options.max_results = 1 + (data[0] & 0x0f);
  options.max_query_chars = (data[0] & 0x10) ? 4096 : 256;
  options.include_related = (data[0] & 0x20) == 0;
  options.max_hits_per_ingredient = 1 + ((data[0] >> 6) & 0x03);
  auto answer =
      Search().Search(gist::fuzz::AsText(data + 1, size - 1), options);
  if (!answer) {
    // Only invalid options are errors, and these are valid.
    std::fprintf(stderr, "Search failed: %s\n", answer.error().message.c_str());
    std::abort();
  }
  (void)gist::semantic::ToJson(*answer).dump();
  return 0;
}
