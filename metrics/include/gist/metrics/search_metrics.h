// Scores of product search on a built map against the store's ground truth
// (issue "Zones and intent-aware product search"), over a query set of
// scenes/data/queries/.
//
// For each thing a query asks for (the query, or each ingredient of a dish):
//   correct SKUs  the store's SKUs matching one of its answers that are on a
//                 shelf; their placements are the ground-truth instances;
//   mapped        some sharp map entry lies within `radius_m` of an instance
//                 of a correct SKU and its label names it — exactly when the
//                 answer names a product type, the brand at least when it
//                 names a brand, anything but a wrong label when it names a
//                 category (metrics::MatchLabel);
//   outcome       exact_hit: a target the search returned is a product within
//                 radius_m of an instance; fallback_correct: not mapped, and a
//                 target lies in a correct ground-truth zone (the zones of the
//                 correct SKUs, or the query's own zones when the store stocks
//                 none); otherwise a failure: missed_mapped (a zone estimate
//                 although the map has the product), wrong_product (a product
//                 target, neither near an instance nor, when unmapped, in a
//                 correct zone), wrong_zone (a zone estimate in another
//                 zone), no_target.
// A query succeeds when its target does (a dish: when every ingredient does;
// ingredient-level rates are reported too). Only the search's first target is
// scored for a product query, every target for a dish (an ingredient is met
// by any of them).
//
// A target's zone is the ground-truth zone at its point, or, when that cell
// has none (products sit on shelves), the nearest zone cell within
// zone_search_m.
//
// That reading is lenient (a target within 2 m straight-line of a correct
// instance, perhaps across a gondola, hits whatever its label says; a wrong
// product standing in a correct zone is a fallback). The strict reading, the
// headline of ToJson, asks:
//   exact_hit         a product target whose label names a correct product
//                     (MatchLabel, as for "mapped") and whose walking
//                     distance on the store's free space to an instance of
//                     it is at most strict_walk_m: from the free cell nearest
//                     the target to the free cell nearest the instance (each
//                     within access_search_m), 8-connected; the far side of
//                     a gondola is a walk around it;
//   fallback_correct  not mapped, and a zone target (not a product) in a
//                     correct zone.
// Both are reported: the strict counts in SearchScore::strict, the lenient
// in the plain fields.
//
// Each query belongs to a split (scenes/queries.h: "dev", which search
// changes may cite, or "test", held out); the overall figures count every
// query, by_split the same figures over each split's queries (and per type
// within it).
//
//   std::vector<QueryRun> runs = ...;  // answer + route length per query
//   SearchScore s = ScoreSearch(runs, truth);
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gist/map/occupancy_grid.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/queries.h"
#include "gist/scenes/scene.h"
#include "gist/semantic/product_map.h"
#include "gist/semantic/search.h"

namespace gist::metrics {

struct SearchTruth {
  const scenes::Scene* scene = nullptr;
  const scenes::Catalogue* catalogue = nullptr;
  // The store's static occupancy and its zone raster (zone index + 1 per
  // free cell, 0 = none, indices into scene->zones; GeneratedStore).
  const map::OccupancyGrid* grid = nullptr;
  const cv::Mat* zone_raster = nullptr;
  // The map's entries (for "mapped").
  const std::vector<semantic::Product>* products = nullptr;
  double radius_m = 2.0;
  double zone_search_m = 1.0;
  double strict_walk_m = 1.5;
  double access_search_m = 0.5;
};

// One query as the harness ran it.
struct QueryRun {
  const scenes::SearchQuery* query = nullptr;
  semantic::SearchAnswer answer;
  // Walk from the start to the target (a dish: the multi-stop walk), when
  // routed.
  std::optional<double> route_m;
};

struct TargetScore {
  std::string label;
  int correct_skus = 0;  // stocked SKUs matching the answers
  bool mapped = false;
  std::string outcome;  // exact_hit, fallback_correct, missed_mapped, ...
  // Nearest instance of a correct SKU from the scored target (NaN: none).
  double instance_distance_m = 0;
  std::string target_zone;     // ground-truth zone at the target ("" none)
  std::string strict_outcome;  // the strict reading (see above)
  // Walk from the best product target to an instance its label names (NaN:
  // none within reach).
  double strict_walk_m = 0;
};

struct QueryScore {
  std::string id, type, split, text;
  std::string status;    // the search's SearchStatus name
  bool success = false;  // lenient
  std::string outcome;   // the target's; a dish: "dish" + counts below
  std::vector<TargetScore> targets;
  int targets_met = 0;
  bool strict_success = false;
  std::string strict_outcome;
  int strict_targets_met = 0;
  std::optional<double> route_m;
};

// The strict reading's counts.
struct StrictTally {
  int success = 0, exact_hit = 0, fallback_correct = 0;
  int targets_met = 0, unmapped_success = 0;
  std::vector<std::pair<std::string, int>> failures;  // outcome → count
};

struct TypeSummary {
  std::string type;
  int queries = 0, success = 0, exact_hit = 0, fallback_correct = 0;
  int unmapped = 0;          // queries some target of which is not mapped
  int unmapped_success = 0;  // of them, answered (lenient)
  std::vector<std::pair<std::string, int>> failures;  // outcome → count
  StrictTally strict;
};

// One split's queries: the figures of TypeSummary over all of them (total,
// type "all") and per type.
struct SplitSummary {
  std::string split;                 // "dev", "test"
  TypeSummary total;                 // total.type == "all"
  std::vector<TypeSummary> by_type;  // QueryTypes() order, only those present
};

struct SearchScore {
  int queries = 0, success = 0, exact_hit = 0, fallback_correct = 0;
  int targets = 0, targets_met = 0;  // every target, ingredients included
  int unmapped = 0, unmapped_success = 0;
  int routed = 0;
  double mean_route_m = 0;
  std::vector<TypeSummary> by_type;    // QueryTypes() order
  std::vector<SplitSummary> by_split;  // QuerySplits() order, those present
  std::vector<std::pair<std::string, int>> failures;  // outcome → count
  std::vector<QueryScore> rows;
  StrictTally strict;
  double radius_m = 0, strict_walk_m = 0;  // the truth's, for the report
};

SearchScore ScoreSearch(const std::vector<QueryRun>& runs,
                        const SearchTruth& truth);
// The strict figures at the top ("success_rate", "exact_hit_rate", ...,
// "failures"; rows' "outcome" and "success"), the lenient ones under
// "lenient" (and rows' "lenient_outcome", "lenient_success"); each split's
// under its name ("dev": {"queries", "success_rate", ..., "lenient",
// "by_type"}), and "splits" lists the names present.
nlohmann::json ToJson(const SearchScore& s);

}  // namespace gist::metrics
