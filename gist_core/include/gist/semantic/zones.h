// Zone classification (paper §4.1): every mapped (sharp) product has a zone
// from its category (ontology.h's ZoneAssigner); every free cell of the
// occupancy grid votes its k = 5 nearest products (KD-tree), weighted by
// inverse squared distance, and takes the heaviest zone. Contiguous regions
// of one zone are clusters; the spatial median of a zone's largest cluster is
// its fallback target (where search sends a shopper when the product itself
// is not on the map).
//
//   std::vector<ZoneVoter> voters = ...;  // product position + zone index
//   GIST_ASSIGN_OR_RETURN(ZoneMap zones,
//                         BuildZoneMap(grid, zone_ids, voters, ZoneOptions{}));
//   int z = zones.ZoneAt(grid, p_m);               // −1: no zone there
//   const ZoneSummary* lentils = zones.Find("lentils_beans_pulses");
//   if (lentils && lentils->has_fallback) Route(lentils->fallback_m);
//
// Voting: a free cell (map::Cell::kFree) takes the k voters nearest to its
// centre among those within max_distance_m; voter i adds
// 1 / max(d_i, min_distance_m)^power to its zone; the cell takes the zone of
// the largest sum, ties to the lower zone index. Sums run in (distance, voter
// index) order, so the result is the same bit for bit on any thread count. A
// free cell with no voter within max_distance_m gets no zone (−1); occupied
// and unknown cells never get one.
//
// Clusters are 8-connected regions of one zone. A cluster's median is the
// coordinate-wise median of its cell centres (the lower median, so it is a
// cell centre's coordinate); it can fall outside an L- or U-shaped cluster,
// so its target is the cluster's cell nearest to the median (ties: lower row,
// then lower column), which is free and in the zone by construction. A zone's
// fallback is the target of its largest cluster.
//
// Complexity: O(n log n) for the tree over n voters. Cells are voted in
// 16×16-cell tiles: one tree query per tile returns a candidate set that
// provably holds each of its cells' k nearest (triangle inequality from the
// tile centre's k-th distance), and each free cell scans those candidates;
// the result is the same as a tree query per cell. Tile rows are split into
// strips over `threads` workers. Clustering is O(cells) plus one pass per
// zone over its bounding box. Paper-size map (380×340 cells, 600 voters):
// see benchmarks/gist_core/zones_benchmark.cc.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"

namespace gist::semantic {

struct ZoneOptions {
  // Nearest voters per cell (paper: 5). Range [1, 64].
  int k = 5;
  // Weight = 1 / max(d, min_distance_m)^power (paper: inverse squared
  // distance, 2). power 0 is a plain majority of the k. Range [0, 8].
  double power = 2.0;
  // Floor of the distance in the weight, so a voter on a cell centre does not
  // weigh infinitely. Metres, range (0, 1].
  double min_distance_m = 0.05;
  // Only voters within this distance of a cell vote; a cell with none gets no
  // zone. Metres, range (0, 100].
  double max_distance_m = 8.0;
  // Worker threads over row strips; 0 = hardware concurrency. Range [0, 256].
  int threads = 0;

  // InvalidArgument naming the field, e.g. "ZoneOptions.k = 0: must be in
  // [1, 64]".
  Status Validate() const;
};
nlohmann::json ToJson(const ZoneOptions& o);
// Strict: unknown keys and out-of-range values are errors naming
// "<source>.<field>".
Result<ZoneOptions> ZoneOptionsFromJson(const nlohmann::json& j,
                                        std::string_view source);

// One voter: a product position and its zone (index into zone ids).
struct ZoneVoter {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  int zone = 0;
};

struct ZoneCluster {
  int cells = 0;
  double area_m2 = 0;
  // Coordinate-wise median of the cluster's cell centres (may lie outside
  // the cluster).
  Eigen::Vector2d median_m = Eigen::Vector2d::Zero();
  // The centre of the cluster's cell nearest to median_m: walkable and in the
  // zone.
  Eigen::Vector2d target_m = Eigen::Vector2d::Zero();
};

struct ZoneSummary {
  std::string id;  // the zone id ("lentils_beans_pulses")
  int cells = 0;
  double area_m2 = 0;
  int voters = 0;                     // products of this zone
  std::vector<ZoneCluster> clusters;  // largest first (ties: raster order)
  // The target of the largest cluster (a free cell of the zone); false when
  // the zone won no cell.
  bool has_fallback = false;
  Eigen::Vector2d fallback_m = Eigen::Vector2d::Zero();
};

struct ZoneMap {
  std::vector<std::string> zone_ids;  // index → id
  // CV_16SC1 in grid layout (row 0 = smallest y), the grid's size: zone index
  // per free cell, −1 for occupied, unknown and unreached cells.
  cv::Mat labels;
  double resolution_m = 0;         // of the grid the labels are on
  std::vector<ZoneSummary> zones;  // parallel to zone_ids
  double seconds = 0;              // build wall time (not in JSON)

  // Zone index at a map point, −1 when none / outside. `grid` must be the
  // grid the map was built on (its origin and resolution place the point).
  int ZoneAt(const map::OccupancyGrid& grid, const Eigen::Vector2d& p_m) const;
  const ZoneSummary* Find(std::string_view zone_id) const;
};

// Errors (InvalidArgument): invalid options; a voter with a non-finite
// position or a zone outside [0, zone_ids.size()) (naming "voters[i]");
// duplicate or empty zone ids; more than 32767 zones. No voters is not an
// error: every cell is −1.
Result<ZoneMap> BuildZoneMap(const map::OccupancyGrid& grid,
                             const std::vector<std::string>& zone_ids,
                             const std::vector<ZoneVoter>& voters,
                             const ZoneOptions& options);

// map.json's "zones": the raster's size and resolution, and per zone its id,
// cells, area, voters, clusters and fallback target. The raster itself goes
// to zones_index.png (below); a colour figure is reports' DrawZoneFigure.
nlohmann::json ToJson(const ZoneMap& zones);

// The inverse of ToJson given the raster (`labels` as ZoneMap::labels, e.g.
// from ReadZoneIndexPng). Strict: unknown keys, a raster whose size differs
// from the JSON's, labels outside [−1, zones) or per-zone cell counts that
// disagree with the raster are errors naming `source`.
Result<ZoneMap> ZoneMapFromJson(const nlohmann::json& j,
                                const cv::Mat& labels,
                                std::string_view source);

// The raster as a 16-bit single-channel image, top row first (the PGM's
// orientation): zone index + 1, 0 = none.
cv::Mat ZoneIndexImage(const ZoneMap& zones);
// Writes ZoneIndexImage to `path` (a .png), atomically.
Status WriteZoneIndexPng(const ZoneMap& zones,
                         const std::filesystem::path& path);
// Reads a zones_index.png back into ZoneMap::labels form (CV_16SC1, grid
// layout). Errors: missing/unreadable file (NotFound / Parse), not a
// single-channel 8- or 16-bit image, a value above num_zones (Parse, naming
// the pixel as image x, y, top row 0).
Result<cv::Mat> ReadZoneIndexPng(const std::filesystem::path& path,
                                 int num_zones);

}  // namespace gist::semantic
