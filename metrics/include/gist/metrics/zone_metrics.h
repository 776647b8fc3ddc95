// Score of a zone map (paper §4.1, semantic::BuildZoneMap) against the
// generator's ground-truth zone raster (GeneratedStore::zone_raster: zone
// index + 1 per free cell, 0 = none, on GeneratedStore::occupancy's lattice,
// row 0 at the bottom; indices into scene.zones).
//
//   auto s = ScoreZones(zones, build.grid, store.occupancy, store.zone_raster,
//                       truth_ids);          // truth_ids[i] =
//                       scene.zones[i].id
//   s->accuracy, s->coverage, s->macro_f1, s->focus.recall
//
// Cells are compared on the truth's lattice: every truth cell with a zone
// takes the predicted zone of the built cell containing its centre (none
// outside the built grid), so grids of different origin, size or resolution
// line up through map coordinates. Zones are matched by id string; the
// prediction may use ids the truth lacks and vice versa. Only cells with a
// truth zone are scored (a predicted zone over a truth fixture is not
// counted):
//   coverage = cells with any prediction / cells with a truth zone
//   accuracy = cells predicted right / cells with a prediction
//   per zone z: TP = truth z and predicted z; precision = TP / predicted z;
//   recall = TP / truth z (an unpredicted cell is a miss); F1 their harmonic
//   mean; macro_f1 = the mean F1 over the zones with truth cells (a zone the
//   prediction never produced counts with F1 0).
// The focus zone ("organic" by default: a mixed region of organic variants of
// many categories, the hard case for category voting) is reported with what
// its truth cells were predicted as and what its predicted cells truly are.
// A ratio with a zero denominator is NaN (null in JSON).
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/zones.h"

namespace gist::metrics {

struct ZoneScoreOptions {
  // The zone reported in ZoneScore::focus.
  std::string focus_zone_id = "organic";
};

struct ZoneClassScore {
  std::string id;
  int64_t truth_cells = 0;      // lattice cells of the zone in the truth
  int64_t predicted_cells = 0;  // scored cells predicted as the zone
  int64_t true_positive = 0;
  double precision = 0;
  double recall = 0;
  double f1 = 0;
};

struct FocusZoneScore {
  std::string id;
  int64_t truth_cells = 0;
  int64_t predicted_cells = 0;
  int64_t true_positive = 0;
  // Share of truth-focus cells predicted as the focus zone (its recall) and
  // share of predicted-focus cells that are truth-focus (its precision).
  double truth_predicted_share = 0;
  double predicted_truth_share = 0;
  // Truth-focus cells by predicted id ("" = no prediction), and
  // predicted-focus cells by truth id.
  std::map<std::string, int64_t> truth_predicted_as;
  std::map<std::string, int64_t> predicted_truth_is;
};

struct ZoneScore {
  ZoneScoreOptions options;
  double resolution_m = 0;    // of the lattice (the truth's)
  int64_t truth_cells = 0;    // lattice cells with a truth zone
  int64_t scored_cells = 0;   // ... and a predicted zone
  int64_t correct_cells = 0;  // ... predicted right
  double accuracy = 0;
  double coverage = 0;
  // Truth zones in truth order, then predicted-only ids in prediction order.
  std::vector<ZoneClassScore> zones;
  double macro_f1 = 0;
  FocusZoneScore focus;
  // confusion[truth id][predicted id or ""] in lattice cells.
  std::map<std::string, std::map<std::string, int64_t>> confusion;
};

// Errors (InvalidArgument): the raster is not single-channel 8- or 16-bit,
// or not truth_grid's size; a raster value above truth_zone_ids.size(); the
// zone map's labels are not built's size.
Result<ZoneScore> ScoreZones(const semantic::ZoneMap& zones,
                             const map::OccupancyGrid& built,
                             const map::OccupancyGrid& truth_grid,
                             const cv::Mat& truth_zone_raster,
                             const std::vector<std::string>& truth_zone_ids,
                             const ZoneScoreOptions& options = {});

// For MAP/metrics.json: the scores (NaN as null), per-zone scores, the focus
// zone and the sparse confusion {"truth_id": {"predicted_id" | "none": n}}.
nlohmann::json ToJson(const ZoneScore& score);

}  // namespace gist::metrics
