#include "gist/semantic/zones.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"
#include "gist/common/kd_tree_2d.h"
#include "gist/common/option_checks.h"
#include "gist/common/parallel.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using internal::SecondsSince;

using Eigen::Vector2d;

constexpr int kMaxZones = 32767;  // int16 labels

Status ValidateFields(std::string_view prefix, const ZoneOptions& o) {
  auto range =
      [&](const char* name, double v, double lo, double hi, bool open_lo) {
        return CheckOptionRange(prefix, name, v, lo, hi, open_lo);
      };
  GIST_RETURN_IF_ERROR(range("k", o.k, 1, KdTree2d::kMaxK, false));
  GIST_RETURN_IF_ERROR(range("power", o.power, 0, 8, false));
  GIST_RETURN_IF_ERROR(range("min_distance_m", o.min_distance_m, 0, 1, true));
  GIST_RETURN_IF_ERROR(range("max_distance_m", o.max_distance_m, 0, 100, true));
  GIST_RETURN_IF_ERROR(range("threads", o.threads, 0, 256, false));
  return Ok();
}

// Cells are voted tile by tile: the tree is asked once per tile for a
// candidate set that provably holds every cell's k nearest, and the cells
// scan only those (neighbouring cells share their neighbours, so this is
// several times cheaper than one tree query per cell).
constexpr int kTileCells = 16;

// The k best so far for one cell, sorted by (distance², voter index): the
// same order as KdTree2d::Knn, so the result equals a tree query.
struct CellHeap {
  int k = 0;
  int n = 0;
  double bound_sq = 0;
  // Plain storage: a default-initialised Neighbor array would be cleared
  // for every cell.
  struct Item {
    int index;
    double distance_sq;
  };
  Item items[KdTree2d::kMaxK];

  // True when the bound tightened.
  bool Offer(double d, int index) {
    if (d > bound_sq) return false;
    auto better = [&](const Item& than) {
      return d < than.distance_sq ||
             (d == than.distance_sq && index < than.index);
    };
    if (n == k && !better(items[n - 1])) return false;
    int i = n == k ? n - 1 : n++;
    while (i > 0 && better(items[i - 1])) {
      items[i] = items[i - 1];
      --i;
    }
    items[i] = {index, d};
    if (n < k) return false;
    bound_sq = items[n - 1].distance_sq;
    return true;
  }
};

// Votes the tile rows [tile_row0, tile_row1) of the grid into `labels`.
void VoteTileRows(const map::OccupancyGrid& grid,
                  const KdTree2d& tree,
                  const std::vector<ZoneVoter>& voters,
                  int num_zones,
                  const ZoneOptions& o,
                  int tile_row0,
                  int tile_row1,
                  cv::Mat& labels) {
  const double max_sq = o.max_distance_m * o.max_distance_m;
  const double min_sq = o.min_distance_m * o.min_distance_m;
  const bool inverse_square = o.power == 2.0;
  const double half_power = 0.5 * o.power;
  std::vector<double> weight(static_cast<size_t>(num_zones), 0.0);
  int touched[KdTree2d::kMaxK];
  KdTree2d::Neighbor nn[KdTree2d::kMaxK];
  std::vector<int> ids;
  struct Cand {
    double dc;  // distance from the tile centre
    double x, y;
    int index;
  };
  std::vector<Cand> cands;
  CellHeap heap;
  heap.k = o.k;
  const Vector2d origin = grid.origin_m();
  const double res = grid.resolution_m();
  const int width = grid.width(), height = grid.height();
  for (int tr = tile_row0; tr < tile_row1; ++tr) {
    const int r0 = tr * kTileCells, r1 = std::min(r0 + kTileCells, height);
    for (int c0 = 0; c0 < width; c0 += kTileCells) {
      const int c1 = std::min(c0 + kTileCells, width);
      bool any_free = false;
      for (int r = r0; r < r1 && !any_free; ++r)
        for (int c = c0; c < c1 && !any_free; ++c)
          any_free = grid.at(c, r) == map::Cell::kFree;
      if (!any_free) continue;
      // Every cell centre q of the tile is within `half` of `centre`. With
      // d_k the centre's k-th nearest distance, q's k nearest lie within
      // d_k + half of q, hence within d_k + 2·half of the centre; voters
      // beyond max_distance_m + half of the centre are out of every cell's
      // range. The slack covers rounding.
      const Vector2d centre =
          origin + res * Vector2d(0.5 * (c0 + c1), 0.5 * (r0 + r1));
      const double half = 0.5 * res * std::hypot(c1 - c0 - 1.0, r1 - r0 - 1.0);
      const int n = tree.Knn(centre, o.k, nn);
      double radius = o.max_distance_m + half;
      if (n == o.k)
        radius = std::min(radius, std::sqrt(nn[n - 1].distance_sq) + 2 * half);
      radius = radius * (1 + 1e-9) + 1e-9;
      ids.clear();
      tree.Radius(centre, radius * radius, &ids);
      if (ids.empty()) continue;
      // Candidates by distance from the tile centre: a cell q stops scanning
      // once |p − centre| − |q − centre| (a lower bound of |p − q|) exceeds
      // its current k-th distance.
      cands.resize(ids.size());
      for (size_t i = 0; i < ids.size(); ++i) {
        const Vector2d& p = voters[ids[i]].p_m;
        cands[i] = {(p - centre).norm(), p.x(), p.y(), ids[i]};
      }
      std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
        return a.dc < b.dc || (a.dc == b.dc && a.index < b.index);
      });
      const double max_d = o.max_distance_m;
      for (int row = r0; row < r1; ++row) {
        int16_t* out = labels.ptr<int16_t>(row);
        const double qy = origin.y() + (row + 0.5) * res;
        for (int col = c0; col < c1; ++col) {
          if (grid.at(col, row) != map::Cell::kFree) continue;
          const double qx = origin.x() + (col + 0.5) * res;
          const double ex = qx - centre.x(), ey = qy - centre.y();
          const double e = std::sqrt(ex * ex + ey * ey) * (1 + 1e-12) + 1e-9;
          heap.n = 0;
          heap.bound_sq = max_sq;
          double reach = e + max_d * (1 + 1e-12) + 1e-9;
          for (const Cand& cand : cands) {
            if (cand.dc > reach) break;
            const double dx = cand.x - qx, dy = cand.y - qy;
            if (heap.Offer(dx * dx + dy * dy, cand.index))
              reach = e + std::sqrt(heap.bound_sq) * (1 + 1e-12) + 1e-9;
          }
          if (heap.n == 0) continue;
          int m = 0;
          for (int i = 0; i < heap.n; ++i) {
            const int z = voters[heap.items[i].index].zone;
            const double d_sq = std::max(heap.items[i].distance_sq, min_sq);
            const double w =
                inverse_square ? 1.0 / d_sq : std::pow(d_sq, -half_power);
            if (weight[z] == 0.0) touched[m++] = z;
            weight[z] += w;
          }
          int best = touched[0];
          for (int i = 1; i < m; ++i) {
            const int z = touched[i];
            if (weight[z] > weight[best] ||
                (weight[z] == weight[best] && z < best))
              best = z;
          }
          for (int i = 0; i < m; ++i) weight[touched[i]] = 0.0;
          out[col] = static_cast<int16_t>(best);
        }
      }
    }
  }
}

// Union-find over provisional labels, with path halving.
int Find(std::vector<int>& parent, int a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

// Clusters of every zone, into `zones` (cells, areas, clusters, fallbacks):
// one two-pass 8-connected labelling of all zones at once, then the cells of
// each cluster in raster order.
void Summarise(const cv::Mat& labels,
               const Vector2d& origin_m,
               double res,
               std::vector<ZoneSummary>& zones) {
  const int rows = labels.rows, cols = labels.cols;
  const double cell_area = res * res;
  for (ZoneSummary& s : zones) {
    s.cells = 0;
    s.clusters.clear();
    s.has_fallback = false;
    s.fallback_m = Vector2d::Zero();
  }
  // Pass 1: provisional labels, merged with the already-visited neighbours
  // (W, NW, N, NE in scan order) of the same zone.
  std::vector<int> provisional(static_cast<size_t>(rows) * cols, -1);
  std::vector<int> parent;
  for (int r = 0; r < rows; ++r) {
    const int16_t* in = labels.ptr<int16_t>(r);
    const int16_t* above = r > 0 ? labels.ptr<int16_t>(r - 1) : nullptr;
    int* p = provisional.data() + static_cast<size_t>(r) * cols;
    const int* pa = r > 0 ? p - cols : nullptr;
    for (int c = 0; c < cols; ++c) {
      const int z = in[c];
      if (z < 0) continue;
      ++zones[z].cells;
      int label = -1;
      auto join = [&](int other) {
        if (label < 0) {
          label = other;
          return;
        }
        const int a = Find(parent, label), b = Find(parent, other);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      };
      if (c > 0 && in[c - 1] == z) join(p[c - 1]);
      if (above) {
        if (c > 0 && above[c - 1] == z) join(pa[c - 1]);
        if (above[c] == z) join(pa[c]);
        if (c + 1 < cols && above[c + 1] == z) join(pa[c + 1]);
      }
      if (label < 0) {
        label = static_cast<int>(parent.size());
        parent.push_back(label);
      }
      p[c] = label;
    }
  }
  // Pass 2: final cluster ids in raster order of each cluster's first cell.
  std::vector<int> cluster_of_root(parent.size(), -1);
  std::vector<int> cluster_zone, cluster_cells;
  std::vector<int> cell_cluster(provisional.size(), -1);
  for (size_t i = 0; i < provisional.size(); ++i) {
    if (provisional[i] < 0) continue;
    const int root = Find(parent, provisional[i]);
    if (cluster_of_root[root] < 0) {
      cluster_of_root[root] = static_cast<int>(cluster_zone.size());
      cluster_zone.push_back(labels.at<int16_t>(static_cast<int>(i) / cols,
                                                static_cast<int>(i) % cols));
      cluster_cells.push_back(0);
    }
    cell_cluster[i] = cluster_of_root[root];
    ++cluster_cells[cell_cluster[i]];
  }
  const int n = static_cast<int>(cluster_zone.size());
  // The cells of each cluster, contiguous and in raster order.
  std::vector<int> offset(static_cast<size_t>(n) + 1, 0);
  for (int k = 0; k < n; ++k) offset[k + 1] = offset[k] + cluster_cells[k];
  std::vector<int> cells(static_cast<size_t>(offset[n]));
  {
    std::vector<int> fill(offset.begin(), offset.end() - 1);
    for (size_t i = 0; i < cell_cluster.size(); ++i)
      if (cell_cluster[i] >= 0)
        cells[fill[cell_cluster[i]]++] = static_cast<int>(i);
  }
  std::vector<int> xs, ys;
  std::vector<std::vector<int>> of_zone(zones.size());
  std::vector<ZoneCluster> clusters(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const int count = cluster_cells[k];
    xs.resize(count);
    ys.resize(count);
    for (int i = 0; i < count; ++i) {
      xs[i] = cells[offset[k] + i] % cols;
      ys[i] = cells[offset[k] + i] / cols;
    }
    // The lower median of each coordinate.
    const int mid = (count - 1) / 2;
    std::nth_element(xs.begin(), xs.begin() + mid, xs.end());
    std::nth_element(ys.begin(), ys.begin() + mid, ys.end());
    const int mc = xs[mid], mr = ys[mid];
    // The nearest cell to it; a strict comparison in raster order resolves
    // ties to the lower row, then column.
    int best = cells[offset[k]];
    int64_t best_d = std::numeric_limits<int64_t>::max();
    for (int i = offset[k]; i < offset[k + 1]; ++i) {
      const int64_t dc = cells[i] % cols - mc, dr = cells[i] / cols - mr;
      const int64_t d = dc * dc + dr * dr;
      if (d < best_d) {
        best_d = d;
        best = cells[i];
      }
    }
    ZoneCluster& cl = clusters[k];
    cl.cells = count;
    cl.area_m2 = count * cell_area;
    cl.median_m = origin_m + res * Vector2d(mc + 0.5, mr + 0.5);
    cl.target_m =
        origin_m + res * Vector2d(best % cols + 0.5, best / cols + 0.5);
    of_zone[cluster_zone[k]].push_back(k);
  }
  for (size_t z = 0; z < zones.size(); ++z) {
    ZoneSummary& s = zones[z];
    s.area_m2 = s.cells * cell_area;
    // Cluster ids follow raster order, so a stable sort by size keeps ties
    // deterministic.
    std::vector<int>& ks = of_zone[z];
    std::stable_sort(ks.begin(), ks.end(), [&](int a, int b) {
      return cluster_cells[a] > cluster_cells[b];
    });
    for (int k : ks) s.clusters.push_back(clusters[k]);
    if (!s.clusters.empty()) {
      s.has_fallback = true;
      s.fallback_m = s.clusters.front().target_m;
    }
  }
}

Status CheckZoneIds(const std::vector<std::string>& ids,
                    std::string_view where) {
  if (ids.size() > static_cast<size_t>(kMaxZones)) {
    return InvalidArgument(StrFormat("%.*s: %zu zones, at most %d supported",
                                     static_cast<int>(where.size()),
                                     where.data(),
                                     ids.size(),
                                     kMaxZones));
  }
  std::set<std::string_view> seen;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i].empty()) {
      return InvalidArgument(StrFormat("%.*s[%zu]: zone id is empty",
                                       static_cast<int>(where.size()),
                                       where.data(),
                                       i));
    }
    if (!seen.insert(ids[i]).second) {
      return InvalidArgument(StrFormat("%.*s[%zu]: duplicate zone id '%s'",
                                       static_cast<int>(where.size()),
                                       where.data(),
                                       i,
                                       ids[i].c_str()));
    }
  }
  return Ok();
}

}  // namespace

Status ZoneOptions::Validate() const {
  return ValidateFields("ZoneOptions", *this);
}

nlohmann::json ToJson(const ZoneOptions& o) {
  return {{"k", o.k},
          {"power", o.power},
          {"min_distance_m", o.min_distance_m},
          {"max_distance_m", o.max_distance_m},
          {"threads", o.threads}};
}

Result<ZoneOptions> ZoneOptionsFromJson(const nlohmann::json& j,
                                        std::string_view source) {
  ZoneOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("k", o.k);
  r.Optional("power", o.power);
  r.Optional("min_distance_m", o.min_distance_m);
  r.Optional("max_distance_m", o.max_distance_m);
  r.Optional("threads", o.threads);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

int ZoneMap::ZoneAt(const map::OccupancyGrid& grid, const Vector2d& p_m) const {
  const Eigen::Vector2i c = grid.CellOf(p_m);
  if (c.x() < 0 || c.y() < 0 || c.x() >= labels.cols || c.y() >= labels.rows)
    return -1;
  return labels.at<int16_t>(c.y(), c.x());
}

const ZoneSummary* ZoneMap::Find(std::string_view zone_id) const {
  for (const ZoneSummary& z : zones) {
    if (z.id == zone_id) return &z;
  }
  return nullptr;
}

Result<ZoneMap> BuildZoneMap(const map::OccupancyGrid& grid,
                             const std::vector<std::string>& zone_ids,
                             const std::vector<ZoneVoter>& voters,
                             const ZoneOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  GIST_RETURN_IF_ERROR(ValidateFields("ZoneOptions", options));
  GIST_RETURN_IF_ERROR(CheckZoneIds(zone_ids, "zone_ids"));
  const int nz = static_cast<int>(zone_ids.size());
  std::vector<Vector2d> points;
  points.reserve(voters.size());
  ZoneMap out;
  out.zone_ids = zone_ids;
  out.resolution_m = grid.resolution_m();
  out.zones.resize(static_cast<size_t>(nz));
  for (int z = 0; z < nz; ++z) out.zones[z].id = zone_ids[z];
  for (size_t i = 0; i < voters.size(); ++i) {
    const ZoneVoter& v = voters[i];
    if (!v.p_m.allFinite()) {
      return InvalidArgument(
          StrFormat("voters[%zu]: position is not finite", i));
    }
    if (v.zone < 0 || v.zone >= nz) {
      return InvalidArgument(
          StrFormat("voters[%zu]: zone %d is outside [0, %d)", i, v.zone, nz));
    }
    points.push_back(v.p_m);
    ++out.zones[v.zone].voters;
  }
  out.labels = cv::Mat(grid.height(), grid.width(), CV_16SC1, cv::Scalar(-1));
  if (grid.width() > 0 && grid.height() > 0 && !points.empty()) {
    const KdTree2d tree(points);
    const int tile_rows = (grid.height() + kTileCells - 1) / kTileCells;
    const int threads = std::min(ThreadCount(options.threads), tile_rows);
    if (threads <= 1) {
      VoteTileRows(grid, tree, voters, nz, options, 0, tile_rows, out.labels);
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t) {
        const int r0 = tile_rows * t / threads;
        const int r1 = tile_rows * (t + 1) / threads;
        pool.emplace_back([&, r0, r1] {
          VoteTileRows(grid, tree, voters, nz, options, r0, r1, out.labels);
        });
      }
      for (std::thread& t : pool) t.join();
    }
  }
  Summarise(out.labels, grid.origin_m(), grid.resolution_m(), out.zones);
  out.seconds = SecondsSince(t0);
  return out;
}

nlohmann::json ToJson(const ZoneMap& zones) {
  nlohmann::json list = nlohmann::json::array();
  for (const ZoneSummary& z : zones.zones) {
    nlohmann::json clusters = nlohmann::json::array();
    for (const ZoneCluster& c : z.clusters) {
      clusters.push_back({{"cells", c.cells},
                          {"area_m2", c.area_m2},
                          {"median_m", c.median_m},
                          {"target_m", c.target_m}});
    }
    nlohmann::json entry = {{"id", z.id},
                            {"cells", z.cells},
                            {"area_m2", z.area_m2},
                            {"voters", z.voters},
                            {"clusters", std::move(clusters)}};
    entry["fallback_m"] =
        z.has_fallback ? nlohmann::json(z.fallback_m) : nlohmann::json(nullptr);
    list.push_back(std::move(entry));
  }
  return {{"width", zones.labels.cols},
          {"height", zones.labels.rows},
          {"resolution_m", zones.resolution_m},
          {"zones", std::move(list)}};
}

Result<ZoneMap> ZoneMapFromJson(const nlohmann::json& j,
                                const cv::Mat& labels,
                                std::string_view source) {
  const std::string src(source);
  ZoneMap out;
  int width = 0, height = 0;
  nlohmann::json list;
  {
    JsonReader r(j, src);
    r.Required("width", width);
    r.Required("height", height);
    r.Required("resolution_m", out.resolution_m);
    r.Required("zones", list);
    if (r.ok() && !list.is_array()) r.Fail("zones", "must be an array");
    if (r.ok() && !(out.resolution_m > 0))
      r.Fail("resolution_m", "must be > 0");
    GIST_RETURN_IF_ERROR(r.Finish());
  }
  if (labels.type() != CV_16SC1 || labels.cols != width ||
      labels.rows != height) {
    return ParseError(StrFormat(
        "%s: the zone raster is %dx%d (type %d) but the JSON says %dx%d "
        "(CV_16SC1)",
        src.c_str(),
        labels.cols,
        labels.rows,
        labels.type(),
        width,
        height));
  }
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = StrFormat("%s.zones[%zu]", src.c_str(), i);
    JsonReader r(list[i], where);
    ZoneSummary z;
    nlohmann::json clusters, fallback;
    r.Required("id", z.id);
    r.Required("cells", z.cells);
    r.Required("area_m2", z.area_m2);
    r.Required("voters", z.voters);
    r.Required("clusters", clusters);
    r.Required("fallback_m", fallback);
    if (r.ok() && !clusters.is_array()) r.Fail("clusters", "must be an array");
    if (r.ok() && !fallback.is_null()) {
      try {
        z.fallback_m = fallback.get<Vector2d>();
        z.has_fallback = z.fallback_m.allFinite();
      } catch (const nlohmann::json::exception&) {
      }
      if (!z.has_fallback)
        r.Fail("fallback_m", "must be null or an array of 2 numbers");
    }
    GIST_RETURN_IF_ERROR(r.Finish());
    for (size_t c = 0; c < clusters.size(); ++c) {
      JsonReader rc(clusters[c],
                    StrFormat("%s.clusters[%zu]", where.c_str(), c));
      ZoneCluster cl;
      rc.Required("cells", cl.cells);
      rc.Required("area_m2", cl.area_m2);
      rc.Required("median_m", cl.median_m);
      rc.Required("target_m", cl.target_m);
      GIST_RETURN_IF_ERROR(rc.Finish());
      z.clusters.push_back(cl);
    }
    out.zone_ids.push_back(z.id);
    out.zones.push_back(std::move(z));
  }
  GIST_RETURN_IF_ERROR(CheckZoneIds(out.zone_ids, src + ".zones"));
  const int nz = static_cast<int>(out.zones.size());
  std::vector<int> counts(static_cast<size_t>(nz), 0);
  for (int r = 0; r < labels.rows; ++r) {
    const int16_t* in = labels.ptr<int16_t>(r);
    for (int c = 0; c < labels.cols; ++c) {
      if (in[c] < -1 || in[c] >= nz) {
        return ParseError(StrFormat(
            "%s: the zone raster holds zone %d at cell (%d, %d); %d zones",
            src.c_str(),
            in[c],
            c,
            r,
            nz));
      }
      if (in[c] >= 0) ++counts[in[c]];
    }
  }
  for (int z = 0; z < nz; ++z) {
    if (counts[z] != out.zones[z].cells) {
      return ParseError(StrFormat(
          "%s.zones[%d].cells = %d but the zone raster has %d cells of '%s'",
          src.c_str(),
          z,
          out.zones[z].cells,
          counts[z],
          out.zones[z].id.c_str()));
    }
  }
  out.labels = labels.clone();
  return out;
}

cv::Mat ZoneIndexImage(const ZoneMap& zones) {
  const cv::Mat& l = zones.labels;
  cv::Mat image(l.rows, l.cols, CV_16UC1);
  for (int r = 0; r < l.rows; ++r) {
    const int16_t* in = l.ptr<int16_t>(r);
    uint16_t* out = image.ptr<uint16_t>(l.rows - 1 - r);
    for (int c = 0; c < l.cols; ++c)
      out[c] = static_cast<uint16_t>(in[c] < 0 ? 0 : in[c] + 1);
  }
  return image;
}

Status WriteZoneIndexPng(const ZoneMap& zones,
                         const std::filesystem::path& path) {
  return io::WriteImageAtomic(path, ZoneIndexImage(zones));
}

Result<cv::Mat> ReadZoneIndexPng(const std::filesystem::path& path,
                                 int num_zones) {
  GIST_RETURN_IF_ERROR(io::CheckRegularFile(path));
  // The raster has the occupancy grid's size; its header is checked before
  // the image is decoded (a forged header would otherwise allocate it).
  constexpr int kMaxSide = 20000;
  const std::optional<io::ImageHeader> header = io::ReadImageHeader(path);
  if (!header || header->width < 1 || header->height < 1 ||
      header->width > kMaxSide || header->height > kMaxSide) {
    return ParseError(
        path.string() +
        (header ? StrFormat(": the header says %d × %d pixels: sides must be "
                            "in [1, %d]",
                            header->width,
                            header->height,
                            kMaxSide)
                : std::string(": not a PNG image (corrupt or truncated)")));
  }
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return ParseError(path.string() + ": " + e.what());
  }
  if (image.empty())
    return ParseError(path.string() + ": not a readable image");
  if (image.channels() != 1 ||
      (image.depth() != CV_8U && image.depth() != CV_16U)) {
    return ParseError(path.string() +
                      ": must be a single-channel 8- or 16-bit image");
  }
  cv::Mat index;
  image.convertTo(index, CV_32S);
  cv::Mat labels(image.rows, image.cols, CV_16SC1);
  for (int r = 0; r < image.rows; ++r) {
    const int* in = index.ptr<int>(image.rows - 1 - r);
    int16_t* out = labels.ptr<int16_t>(r);
    for (int c = 0; c < image.cols; ++c) {
      if (in[c] > num_zones) {
        return ParseError(
            StrFormat("%s: pixel (%d, %d) = %d but there are %d zones",
                      path.string().c_str(),
                      c,
                      image.rows - 1 - r,
                      in[c],
                      num_zones));
      }
      out[c] = static_cast<int16_t>(in[c] - 1);
    }
  }
  return labels;
}

}  // namespace gist::semantic
