// Intent-aware product search with category estimation (paper §4.2).
//
// A query is read against the ontology before it meets the map: dish cues
// ("biryani ingredients", "what do I need for pav bhaji") decompose a dish
// into its ingredients, each searched on its own; attribute words ("vegan
// protein", "something spicy") select products by the attribute tags of their
// category and product type; the rest is a product query, split into a brand
// (any brand seen on the map) and product words, matched word by word against
// the labels on the map with transliteration and edit-distance tolerance.
//
//   ProductSearch search(ontology, loaded.products, &zones);  // zones:
//   nullable GIST_ASSIGN_OR_RETURN(SearchAnswer a, search.Search("basmtai
//   rice", {})); a.hits[0].reason;       // "fuzzy match for 'basmtai'"
//   a.targets[0].position_m;  // where to walk (a product, or a zone)
//
// Hits are classed Exact (what was asked: the name, the brand, the category),
// Alternative (stands in for it: same product of another brand, same
// category, all the asked attributes) and Related (same brand or zone, some
// attributes). Each search target is the best Exact hit; failing that a
// same-product or all-attributes Alternative; failing that the *predicted
// zone* of the query's category and its fallback target (the zone map's
// spatial median of the zone's largest cluster; without a zone map, the mapped
// product of that zone nearest to the zone's products' median), so a shopper
// is sent to the right aisle when the product itself was not mapped.
//
// Error contract: Search returns an error only for invalid options. Every
// query — empty, 10 kB, control characters, non-ASCII — is an answer: at most
// SearchOptions::max_query_chars characters are read (the answer says when it
// truncated), control characters are blanks, non-ASCII letters are ignored; a
// query left with no letters is SearchStatus::kInvalidQuery with a reason.
// Cost: O(products × query words) plus the ontology's resolution, well under
// 1 ms for a few hundred products (benchmarks/gist_core/search_benchmark.cc).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/product_map.h"
#include "gist/semantic/zones.h"

namespace gist::semantic {

struct SearchOptions {
  // Hits returned, best first. Range [1, 1000].
  int max_results = 10;
  // Characters of the query read; the rest is ignored (and the answer says
  // so). Bounds the work on absurd input. Range [16, 4096].
  int max_query_chars = 256;
  // Dish queries: hits kept per ingredient. Range [1, 50].
  int max_hits_per_ingredient = 3;
  // Related hits (same brand or zone, some attributes) are listed too.
  bool include_related = true;

  // InvalidArgument naming the field, e.g.
  // "search.max_results = 0: must be in [1, 1000]".
  Status Validate() const;
};
nlohmann::json ToJson(const SearchOptions& o);
// Strict: unknown keys are errors; absent keys keep defaults; validated.
Result<SearchOptions> SearchOptionsFromJson(const nlohmann::json& j,
                                            std::string_view source);

enum class HitClass { kExact, kAlternative, kRelated };
std::string_view HitClassName(HitClass c);  // "exact", "alternative", ...

struct SearchHit {
  HitClass hit_class = HitClass::kRelated;
  int product = -1;     // index into ProductSearch::products()
  int product_id = -1;  // Product::id (the map's id)
  std::string name;
  std::string brand;
  std::string category;  // the ontology category id, "" when unresolved
  std::string zone;      // zone id, "" when unknown
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d access_m = Eigen::Vector2d::Zero();
  double score = 0.0;  // (0, 1], higher is better; ranks the hits
  std::string reason;  // "exact name match", "same brand, different product"
  std::string ingredient;  // dish queries: the ingredient it answers
};

enum class TargetKind {
  kProduct,  // a mapped product
  kZone,     // the fallback point of the predicted zone
  kNone,     // nothing to walk to: neither the product nor its zone is mapped
};
std::string_view TargetKindName(TargetKind k);  // "product", "zone", "none"

// Something to walk to: one per query, one per ingredient of a dish.
struct SearchTarget {
  std::string label;  // what is sought: the query, or the ingredient
  TargetKind kind = TargetKind::kNone;
  int hit = -1;      // index into SearchAnswer::hits (kProduct)
  std::string zone;  // predicted zone id ("" when unknown)
  std::string zone_name;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // kProduct, kZone
  // "exact name match", "not on the map; its zone Lentils, beans & pulses is
  // here", "not on the map, and its zone (Frozen) is not either".
  std::string reason;
};

enum class SearchStatus {
  kNotRun,        // a default-constructed answer
  kFound,         // every target is a product
  kZoneEstimate,  // some target is a zone estimate, none is kNone
  kPartial,       // dishes: some ingredients have a target, some none
  kNotFound,      // no target: nothing matches and no zone is known
  kInvalidQuery,  // nothing to search: empty, or no letters or digits
};
std::string_view SearchStatusName(SearchStatus s);  // "found", ...

enum class SearchIntent {
  kNone,
  kProduct,
  kBrand,
  kCategory,
  kAttribute,
  kDish
};
std::string_view SearchIntentName(SearchIntent i);  // "product", "dish", ...

struct SearchAnswer {
  SearchStatus status = SearchStatus::kNotRun;
  // A sentence: "3 hits; target: Laxmi Basmati Rice (exact name match)".
  std::string message = "Search was not called.";
  std::string query;  // as read: truncated, control characters blanked,
                      // non-ASCII bytes as '?'
  bool truncated = false;
  std::vector<std::string> notes;  // "query truncated to 256 characters"
  SearchIntent intent = SearchIntent::kNone;
  std::string dish;                     // dish id (kDish)
  std::vector<std::string> attributes;  // attribute ids asked for
  // The query's category and zone as the ontology predicts them ("" when
  // unknown; for dishes, empty: each target has its own).
  std::string category;
  std::string zone;
  std::string zone_name;
  std::vector<SearchHit> hits;  // best first (dishes: grouped by ingredient)
  std::vector<SearchTarget> targets;
};

// What `gist search --json` prints.
nlohmann::json ToJson(const SearchAnswer& a);

class ProductSearch {
 public:
  // `ontology` and `zones` (nullable) must outlive the search. Products that
  // are not sharp are searched only when no product is sharp (paper §3.3: the
  // sharp ones are the map's reliable entries). O(products) preparation.
  ProductSearch(const Ontology& ontology,
                std::vector<Product> products,
                const ZoneMap* zones = nullptr);

  // Error only for invalid options; see the file comment.
  Result<SearchAnswer> Search(std::string_view query,
                              const SearchOptions& options = {}) const;

  const std::vector<Product>& products() const { return products_; }
  // The zone id search assigns to products()[i] ("" when unknown).
  const std::string& ZoneOfProduct(int i) const { return entries_[i].zone_id; }

 private:
  struct Entry {
    std::vector<std::string> name_words;  // canonical
    std::vector<std::string> name_phonetic;
    std::vector<std::string> brand_words;
    std::string name_phrase;  // canonical name
    std::string type_phrase;  // canonical name without the brand
    int category = -1;
    int zone = -1;
    std::string zone_id;
    uint64_t attributes = 0;  // bit per ontology attribute (first 64)
  };
  struct Query;
  struct Scored {
    int product = -1;
    HitClass hit_class = HitClass::kRelated;
    double score = 0.0;
    std::string reason;
  };

  std::vector<Scored> Score(const Query& q, const SearchOptions& options) const;
  SearchTarget Target(const Query& q,
                      const std::vector<SearchHit>& hits,
                      int first_hit,
                      int end_hit) const;
  bool ZoneFallback(int zone, Eigen::Vector2d* p_m, std::string* how) const;
  SearchHit MakeHit(const Scored& s) const;

  const Ontology& ontology_;
  std::vector<Product> products_;
  const ZoneMap* zones_ = nullptr;
  std::vector<Entry> entries_;
  std::vector<std::vector<std::string>> brands_;  // canonical words, unique
  std::vector<std::string> vocabulary_;  // canonical product words, sorted
  std::vector<std::string> vocabulary_phonetic_;  // their phonetic keys
};

}  // namespace gist::semantic
