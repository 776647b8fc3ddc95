#include "gist/semantic/zones.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"
#include "gist/common/kd_tree_2d.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"

namespace gist::semantic {
namespace {

using Eigen::Vector2d;

constexpr int kMaxZones = 32767;  // int16 labels

Status ValidateFields(std::string_view prefix, const ZoneOptions& o) {
  const std::string p = std::string(prefix) + (prefix.empty() ? "" : ".");
  auto range = [&](const char* name,
                   double v,
                   double lo,
                   double hi,
                   bool open_lo) -> Status {
    const bool ok = (open_lo ? v > lo : v >= lo) && v <= hi;
    if (ok) return Ok();
    return InvalidArgument(StrFormat("%s%s = %g: must be in %c%g, %g]",
                                     p.c_str(),
                                     name,
                                     v,
                                     open_lo ? '(' : '[',
                                     lo,
                                     hi));
  };
  GIST_RETURN_IF_ERROR(range("k", o.k, 1, KdTree2d::kMaxK, false));
  GIST_RETURN_IF_ERROR(range("power", o.power, 0, 8, false));
  GIST_RETURN_IF_ERROR(range("min_distance_m", o.min_distance_m, 0, 1, true));
  GIST_RETURN_IF_ERROR(range("max_distance_m", o.max_distance_m, 0, 100, true));
  GIST_RETURN_IF_ERROR(range("threads", o.threads, 0, 256, false));
  return Ok();
}

int ThreadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

// Votes rows [row0, row1) of the grid into `labels`.
void VoteRows(const map::OccupancyGrid& grid,
              const KdTree2d& tree,
              const std::vector<ZoneVoter>& voters,
              int num_zones,
              const ZoneOptions& o,
              int row0,
              int row1,
              cv::Mat& labels) {
  const double max_sq = o.max_distance_m * o.max_distance_m;
  const double min_sq = o.min_distance_m * o.min_distance_m;
  const bool inverse_square = o.power == 2.0;
  const double half_power = 0.5 * o.power;
  std::vector<double> weight(static_cast<size_t>(num_zones), 0.0);
  KdTree2d::Neighbor nn[KdTree2d::kMaxK];
  int touched[KdTree2d::kMaxK];
  const Vector2d origin = grid.origin_m();
  const double res = grid.resolution_m();
  for (int row = row0; row < row1; ++row) {
    int16_t* out = labels.ptr<int16_t>(row);
    const double y = origin.y() + (row + 0.5) * res;
    for (int col = 0; col < grid.width(); ++col) {
      if (grid.at(col, row) != map::Cell::kFree) continue;
      const Vector2d q(origin.x() + (col + 0.5) * res, y);
      const int n = tree.Knn(q, o.k, max_sq, nn);
      if (n == 0) continue;
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const int z = voters[nn[i].index].zone;
        const double d_sq = std::max(nn[i].distance_sq, min_sq);
        const double w =
            inverse_square ? 1.0 / d_sq : std::pow(d_sq, -half_power);
        if (weight[z] == 0.0) touched[m++] = z;
        weight[z] += w;
      }
      int best = touched[0];
      for (int i = 1; i < m; ++i) {
        const int z = touched[i];
        if (weight[z] > weight[best] || (weight[z] == weight[best] && z < best))
          best = z;
      }
      for (int i = 0; i < m; ++i) weight[touched[i]] = 0.0;
      out[col] = static_cast<int16_t>(best);
    }
  }
}

// Lower median of a histogram over [0, bins).
int HistogramMedian(const std::vector<int>& histogram, int total) {
  const int wanted = (total - 1) / 2;  // 0-based rank of the lower median
  int seen = 0;
  for (size_t i = 0; i < histogram.size(); ++i) {
    seen += histogram[i];
    if (seen > wanted) return static_cast<int>(i);
  }
  return static_cast<int>(histogram.size()) - 1;
}

// Clusters of every zone, into `zones` (cells, areas, clusters, fallbacks).
void Summarise(const cv::Mat& labels,
               const Vector2d& origin_m,
               double res,
               std::vector<ZoneSummary>& zones) {
  const int nz = static_cast<int>(zones.size());
  const double cell_area = res * res;
  std::vector<cv::Rect> box(nz);
  std::vector<int> lo_c(nz, labels.cols), lo_r(nz, labels.rows), hi_c(nz, -1),
      hi_r(nz, -1);
  for (int r = 0; r < labels.rows; ++r) {
    const int16_t* in = labels.ptr<int16_t>(r);
    for (int c = 0; c < labels.cols; ++c) {
      const int z = in[c];
      if (z < 0) continue;
      ++zones[z].cells;
      lo_c[z] = std::min(lo_c[z], c);
      hi_c[z] = std::max(hi_c[z], c);
      lo_r[z] = std::min(lo_r[z], r);
      hi_r[z] = std::max(hi_r[z], r);
    }
  }
  for (int z = 0; z < nz; ++z) {
    ZoneSummary& s = zones[z];
    s.area_m2 = s.cells * cell_area;
    s.clusters.clear();
    s.has_fallback = false;
    s.fallback_m = Vector2d::Zero();
    if (s.cells == 0) continue;
    const cv::Rect roi(
        lo_c[z], lo_r[z], hi_c[z] - lo_c[z] + 1, hi_r[z] - lo_r[z] + 1);
    const cv::Mat mask = labels(roi) == z;
    cv::Mat component, stats, centroids;
    const int n = cv::connectedComponentsWithStats(
        mask, component, stats, centroids, 8, CV_32S);
    // Per component: column and row histograms (ROI-relative) for the median.
    struct Acc {
      int cells = 0;
      std::vector<int> cols, rows;
    };
    std::vector<Acc> acc(static_cast<size_t>(n));
    for (int i = 1; i < n; ++i) {
      acc[i].cells = stats.at<int>(i, cv::CC_STAT_AREA);
      acc[i].cols.assign(static_cast<size_t>(roi.width), 0);
      acc[i].rows.assign(static_cast<size_t>(roi.height), 0);
    }
    for (int r = 0; r < roi.height; ++r) {
      const int* lab = component.ptr<int>(r);
      for (int c = 0; c < roi.width; ++c) {
        if (lab[c] == 0) continue;
        ++acc[lab[c]].cols[c];
        ++acc[lab[c]].rows[r];
      }
    }
    // Components are numbered in raster order of their first cell, so a
    // stable sort by size keeps ties deterministic.
    std::vector<int> order;
    for (int i = 1; i < n; ++i) order.push_back(i);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return acc[a].cells > acc[b].cells;
    });
    std::vector<Eigen::Vector2i> median_cell(static_cast<size_t>(n));
    std::vector<double> best_d(static_cast<size_t>(n),
                               std::numeric_limits<double>::infinity());
    std::vector<Eigen::Vector2i> target_cell(static_cast<size_t>(n));
    for (int i = 1; i < n; ++i) {
      median_cell[i] = {HistogramMedian(acc[i].cols, acc[i].cells),
                        HistogramMedian(acc[i].rows, acc[i].cells)};
    }
    // Nearest cell of each component to its median; raster order (row, then
    // column) with a strict comparison resolves ties to the lower row/column.
    for (int r = 0; r < roi.height; ++r) {
      const int* lab = component.ptr<int>(r);
      for (int c = 0; c < roi.width; ++c) {
        const int i = lab[c];
        if (i == 0) continue;
        const double dc = c - median_cell[i].x(), dr = r - median_cell[i].y();
        const double d = dc * dc + dr * dr;
        if (d < best_d[i]) {
          best_d[i] = d;
          target_cell[i] = {c, r};
        }
      }
    }
    auto centre = [&](const Eigen::Vector2i& roi_cell) {
      return Vector2d(origin_m.x() + (roi.x + roi_cell.x() + 0.5) * res,
                      origin_m.y() + (roi.y + roi_cell.y() + 0.5) * res);
    };
    for (int i : order) {
      ZoneCluster cl;
      cl.cells = acc[i].cells;
      cl.area_m2 = cl.cells * cell_area;
      cl.median_m = centre(median_cell[i]);
      cl.target_m = centre(target_cell[i]);
      s.clusters.push_back(cl);
    }
    s.has_fallback = true;
    s.fallback_m = s.clusters.front().target_m;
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
    const int threads = std::min(ThreadCount(options.threads), grid.height());
    if (threads <= 1) {
      VoteRows(grid, tree, voters, nz, options, 0, grid.height(), out.labels);
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t) {
        const int r0 = static_cast<int>(int64_t{grid.height()} * t / threads);
        const int r1 =
            static_cast<int>(int64_t{grid.height()} * (t + 1) / threads);
        pool.emplace_back([&, r0, r1] {
          VoteRows(grid, tree, voters, nz, options, r0, r1, out.labels);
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
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return NotFound(path.string() + ": no such file");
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
