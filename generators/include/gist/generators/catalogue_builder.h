// Builds a store's long-tail catalogue from structured source data
// (scenes/data/catalogue/<source>.json: categories × brands × product types ×
// variants × sizes), deterministically from a seed.
//
//   CatalogueBuilder::Options opts;            // paper-grocery defaults
//   auto catalogue = BuildCatalogue(opts, pinned, seed);
//
// Every pinned product (a scenario or probe target) is in the result with
// exactly its name; all other SKUs are drawn from the source combinations.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"

namespace gist::generators {

struct CatalogueOptions {
  // Catalogue source: the name of an embedded file
  // (scenes/data/catalogue/<source>.json) or a path to a JSON file of the same
  // schema.
  std::string source = "grocery";

  // Distinct SKUs to generate (pinned products included). Range [50, 100000].
  int sku_count = 3200;

  // Facings per SKU follow a Zipf law over a random popularity rank r of N:
  // facings = clamp(round(0.5 · (r/N)^-facings_zipf_s), 1, max_facings). With
  // the defaults, ~63% of SKUs have one facing and ~10% the maximum. Range (0,
  // 4].
  double facings_zipf_s = 1.1;

  // Facings of the most popular SKU. Range [1, 20].
  int max_facings = 6;

  // InvalidArgument naming the field, e.g. "catalogue.sku_count = 3: must be in
  // [50, 100000]".
  Status Validate() const;
};

nlohmann::json ToJson(const CatalogueOptions& o);
// Strict: unknown keys and out-of-range values are errors naming
// "<path>.<key>".
Result<CatalogueOptions> CatalogueOptionsFromJson(const nlohmann::json& j,
                                                  const std::string& path);

// A product that must exist with this exact name (scenario and probe targets).
struct PinnedProduct {
  std::string name;          // "Laxmi Chana Dal"; becomes Sku::name
  std::string brand;         // may be ""
  std::string product_type;  // "Chana Dal"
  std::string variant;       // "" or e.g. "Organic"
  std::string category;      // a category id of the source
  bool organic = false;
};

// Fails (naming the file and the entry) when the source is malformed, a pinned
// product names an unknown category, or the source cannot yield sku_count
// distinct SKUs.
Result<scenes::Catalogue> BuildCatalogue(
    const CatalogueOptions& options,
    const std::vector<PinnedProduct>& pinned,
    uint64_t seed);

}  // namespace gist::generators
