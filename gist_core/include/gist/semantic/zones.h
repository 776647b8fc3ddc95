// Zone classification (paper §4.1): every mapped (sharp) product has a zone
// from its category (ontology.h's ZoneAssigner); every free cell of the
// occupancy grid votes its k = 5 nearest products (KD-tree), weighted by
// inverse squared distance, and takes the heaviest zone. Contiguous regions
// of one zone are clusters; the spatial median of a zone's largest cluster is
// its fallback target (where search sends a shopper when the product itself
// is not on the map).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"

namespace gist::semantic {

struct ZoneOptions {
  int k = 5;             // nearest products voting per cell (paper: 5), [1, 64]
  double power = 2.0;    // weight = 1 / max(d, min_distance_m)^power, [0, 8]
  double min_distance_m = 0.05;  // (0, 1]
  // Cells farther than this from every product get no zone. Metres, (0, 100].
  double max_distance_m = 8.0;
  int threads = 0;       // 0 = hardware concurrency, [0, 256]
  Status Validate() const;
};
nlohmann::json ToJson(const ZoneOptions& o);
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
  Eigen::Vector2d median_m = Eigen::Vector2d::Zero();  // spatial median
};

struct ZoneSummary {
  std::string id;  // the zone id ("lentils_beans_pulses")
  int cells = 0;
  double area_m2 = 0;
  int voters = 0;  // products of this zone
  std::vector<ZoneCluster> clusters;  // largest first
  // The spatial median of the largest cluster, snapped to a free cell of it.
  bool has_fallback = false;
  Eigen::Vector2d fallback_m = Eigen::Vector2d::Zero();
};

struct ZoneMap {
  std::vector<std::string> zone_ids;  // index → id
  // CV_16SC1 in grid layout (row 0 = smallest y): zone index per free cell,
  // −1 for occupied, unknown and unreached cells.
  cv::Mat labels;
  std::vector<ZoneSummary> zones;  // parallel to zone_ids
  double seconds = 0;              // build wall time (not in JSON)

  // Zone index at a map point, −1 when none / outside.
  int ZoneAt(const map::OccupancyGrid& grid, const Eigen::Vector2d& p_m) const;
  const ZoneSummary* Find(std::string_view zone_id) const;
};

Result<ZoneMap> BuildZoneMap(const map::OccupancyGrid& grid,
                             const std::vector<std::string>& zone_ids,
                             const std::vector<ZoneVoter>& voters,
                             const ZoneOptions& options);

// map.json's "zones": ids, per-zone area, clusters, fallback targets. The
// raster goes to zones.png (colour) and zones_index.png (uint16 index + 1).
nlohmann::json ToJson(const ZoneMap& zones);

}  // namespace gist::semantic
