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
  std::string target_zone;  // ground-truth zone at the target ("" none)
};

struct QueryScore {
  std::string id, type, text;
  std::string status;  // the search's SearchStatus name
  bool success = false;
  std::string outcome;  // the target's; a dish: "dish" + counts below
  std::vector<TargetScore> targets;
  int targets_met = 0;
  std::optional<double> route_m;
};

struct TypeSummary {
  std::string type;
  int queries = 0, success = 0, exact_hit = 0, fallback_correct = 0;
  int unmapped = 0;  // queries some target of which is not mapped
  std::vector<std::pair<std::string, int>> failures;  // outcome → count
};

struct SearchScore {
  int queries = 0, success = 0, exact_hit = 0, fallback_correct = 0;
  int targets = 0, targets_met = 0;  // every target, ingredients included
  int unmapped = 0, unmapped_success = 0;
  int routed = 0;
  double mean_route_m = 0;
  std::vector<TypeSummary> by_type;                   // QueryTypes() order
  std::vector<std::pair<std::string, int>> failures;  // outcome → count
  std::vector<QueryScore> rows;
};

SearchScore ScoreSearch(const std::vector<QueryRun>& runs,
                        const SearchTruth& truth);
nlohmann::json ToJson(const SearchScore& s);

}  // namespace gist::metrics
