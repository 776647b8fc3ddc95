// Search queries with ground-truth answers (scenes/data/queries/<kind>.json),
// the contract between the query set and metrics/search_metrics.h.
//
// An answer is a predicate over the store's SKUs, not a SKU id: the same query
// set serves every store drawn from one catalogue source, whatever it stocks.
//
// Every query belongs to one split (issue 23): "dev", which search changes
// may be tuned on and cite, or "test", held out. The split is written into
// the file, by a rule that looks at ids, types and texts only, never at
// results, applied in file order (tests/scenes/queries_test.cc checks it for
// the shipped set):
//   - a query whose text, compared case-insensitively, repeats an earlier
//     query's takes that query's split, so one text is never in both;
//   - otherwise a "shopper" query is dev when fewer than 10 shopper queries
//     of new text precede it (worked examples), test after that;
//   - otherwise a query is dev when the number of queries of its type with
//     new text before it is even, test when it is odd, so each type is split
//     in half, within one.
//
//   GIST_ASSIGN_OR_RETURN(QuerySet set, EmbeddedQuerySet("grocery"));
//   for (const auto& q : set.queries) q.targets[0].answers[0].Matches(sku);
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"

namespace gist::scenes {

inline constexpr int kQuerySetFormatVersion = 1;

// Every field that is set must match (text compared exactly, as the
// catalogue spells it).
struct SkuPredicate {
  std::optional<std::string> brand;
  std::optional<std::string> product_type;
  std::optional<std::string> variant;
  std::optional<std::string> category;  // catalogue category id
  std::optional<bool> organic;

  bool Matches(const Sku& sku) const;
  // "brand=Laxmi product_type=Chana Dal".
  std::string ToString() const;
};

// Something a query asks for: the query itself, or one ingredient of a dish.
struct QueryTarget {
  std::string label;                  // the query text, or the ingredient
  std::vector<SkuPredicate> answers;  // any one matching makes a SKU correct
  // Ground-truth zone ids where correct products belong (the catalogue
  // source's zones of their categories); empty when the answers span no
  // category (a brand query).
  std::vector<std::string> zones;
};

struct SearchQuery {
  std::string id;      // "q001"
  std::string type;    // exact, misspelling, ..., dish, unstocked, shopper
  std::string split;   // "dev" or "test" (see the file comment)
  std::string text;    // what the shopper types
  std::string source;  // "scenario s01", "probe", "" (documentation only)
  // One target, or one per ingredient for type "dish".
  std::vector<QueryTarget> targets;
};

struct QuerySet {
  int format_version = kQuerySetFormatVersion;
  std::vector<SearchQuery> queries;
};

// The query types a set may use, in report order.
const std::vector<std::string>& QueryTypes();
// The splits a query may belong to, in report order: "dev", "test".
const std::vector<std::string>& QuerySplits();

// Strict: unknown keys, unknown types, a missing or unknown split, duplicate
// ids, empty answers and predicates with no field are errors naming the
// query ("queries[3] (q004): ...").
Result<QuerySet> QuerySetFromJson(const nlohmann::json& j,
                                  std::string_view source);
Result<QuerySet> ReadQuerySet(const std::filesystem::path& path);
// scenes/data/queries/<kind>.json, compiled in; NotFound when there is none
// for that kind of store.
Result<QuerySet> EmbeddedQuerySet(std::string_view kind);

}  // namespace gist::scenes
