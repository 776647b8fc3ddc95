#include "gist/localize/pose_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <thread>

#include "gist/common/json_reader.h"
#include "gist/common/option_checks.h"
#include "gist/common/parallel.h"
#include "gist/common/strings.h"

namespace gist::localize {
namespace {

using Eigen::Vector2d;

Status ValidateFields(std::string_view prefix, const LocalizerOptions& o) {
  const std::string p = std::string(prefix) + (prefix.empty() ? "" : ".");
  auto range =
      [&](const char* name, double v, double lo, double hi, bool open_lo) {
        return CheckOptionRange(prefix, name, v, lo, hi, open_lo);
      };
  GIST_RETURN_IF_ERROR(range("cell_size_m", o.cell_size_m, 0.05, 10, false));
  GIST_RETURN_IF_ERROR(range("headings", o.headings, 1, 360, false));
  GIST_RETURN_IF_ERROR(range("fov_deg", o.fov_deg, 0, 360, true));
  GIST_RETURN_IF_ERROR(range("rays", o.rays, 1, 1000, false));
  GIST_RETURN_IF_ERROR(range("max_range_m", o.max_range_m, 0, 100, true));
  GIST_RETURN_IF_ERROR(
      range("product_radius_m", o.product_radius_m, 0, 5, false));
  GIST_RETURN_IF_ERROR(
      range("query_min_box_side_px", o.query_min_box_side_px, 1, 1000, false));
  GIST_RETURN_IF_ERROR(range("k", o.k, 1, 1000, false));
  GIST_RETURN_IF_ERROR(range("threads", o.threads, 0, 256, false));
  if (!o.use_brand && !o.use_category) {
    return InvalidArgument(
        p + "use_category = false: use_brand is false too (no label field)");
  }
  // The encoder's own checks, with its fields named under "encoder".
  GIST_RETURN_IF_ERROR(
      HashedTfIdfOptionsFromJson(ToJson(o.encoder), p + "encoder"));
  return Ok();
}

// Runs fn(begin, end) over [0, n) split into `threads` contiguous parts.
template <typename Fn>
void ParallelRanges(int n, int threads, Fn&& fn) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    fn(0, n);
    return;
  }
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    const int b = static_cast<int>(static_cast<int64_t>(n) * t / threads);
    const int e = static_cast<int>(static_cast<int64_t>(n) * (t + 1) / threads);
    workers.emplace_back([&fn, b, e] { fn(b, e); });
  }
  for (auto& w : workers) w.join();
}

uint64_t MixBytes(uint64_t h, const void* p, size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
  return h;
}
template <typename T>
uint64_t MixValue(uint64_t h, const T& v) {
  return MixBytes(h, &v, sizeof v);
}
uint64_t MixString(uint64_t h, std::string_view s) {
  h = MixValue(h, static_cast<uint64_t>(s.size()));
  return MixBytes(h, s.data(), s.size());
}

// The options that change the map's content (not k, threads, query fields).
nlohmann::json ShapeJson(const LocalizerOptions& o) {
  nlohmann::json j = ToJson(o);
  j.erase("k");
  j.erase("threads");
  j.erase("query_skip_blurry");
  j.erase("query_min_box_side_px");
  return j;
}

}  // namespace

Status LocalizerOptions::Validate() const {
  return ValidateFields("LocalizerOptions", *this);
}

nlohmann::json ToJson(const LocalizerOptions& o) {
  return {{"cell_size_m", o.cell_size_m},
          {"headings", o.headings},
          {"fov_deg", o.fov_deg},
          {"rays", o.rays},
          {"max_range_m", o.max_range_m},
          {"product_radius_m", o.product_radius_m},
          {"sharp_only", o.sharp_only},
          {"use_brand", o.use_brand},
          {"use_category", o.use_category},
          {"query_skip_blurry", o.query_skip_blurry},
          {"query_min_box_side_px", o.query_min_box_side_px},
          {"k", o.k},
          {"encoder", ToJson(o.encoder)},
          {"threads", o.threads}};
}

Result<LocalizerOptions> LocalizerOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source) {
  LocalizerOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("cell_size_m", o.cell_size_m);
  r.Optional("headings", o.headings);
  r.Optional("fov_deg", o.fov_deg);
  r.Optional("rays", o.rays);
  r.Optional("max_range_m", o.max_range_m);
  r.Optional("product_radius_m", o.product_radius_m);
  r.Optional("sharp_only", o.sharp_only);
  r.Optional("use_brand", o.use_brand);
  r.Optional("use_category", o.use_category);
  r.Optional("query_skip_blurry", o.query_skip_blurry);
  r.Optional("query_min_box_side_px", o.query_min_box_side_px);
  r.Optional("k", o.k);
  const nlohmann::json& enc = r.Object("encoder");
  r.Optional("threads", o.threads);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_ASSIGN_OR_RETURN(
      o.encoder, HashedTfIdfOptionsFromJson(enc, r.FieldPath("encoder")));
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

std::string LabelText(const semantic::ProductLabel& label,
                      const LocalizerOptions& options) {
  if (!label.is_product) return {};
  std::string s;
  if (options.use_brand) s += label.brand;
  if (options.use_category) s += " " + label.category;
  return semantic::NormaliseLabelText(s);
}

std::string LabelDocument(std::vector<std::string> labels) {
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  std::string doc;
  for (const std::string& l : labels) {
    if (l.empty()) continue;
    if (!doc.empty()) doc += ", ";
    doc += l;
  }
  return doc;
}

std::string PoseMap::Text(int i) const {
  std::vector<std::string> labels;
  for (uint32_t id : products_of(i)) labels.push_back(product_labels[id]);
  return LabelDocument(std::move(labels));
}

int PoseMap::HeadingBin(double heading_rad) const {
  const int h = options.headings;
  const double step = 2 * std::numbers::pi / h;
  int b = static_cast<int>(std::lround(heading_rad / step)) % h;
  if (b < 0) b += h;
  return b;
}

int PoseMap::PoseAt(const Vector2d& p_m, double heading_rad) const {
  if (cols == 0 || rows == 0) return -1;
  const Vector2d q = (p_m - origin_m) / options.cell_size_m;
  if (!(q.x() >= 0 && q.y() >= 0)) return -1;  // also NaN
  const int c = static_cast<int>(q.x()), r = static_cast<int>(q.y());
  if (c >= cols || r >= rows) return -1;
  return lattice[(static_cast<size_t>(r) * cols + c) * options.headings +
                 HeadingBin(heading_rad)];
}

ProductRaster BuildProductRaster(const map::OccupancyGrid& grid,
                                 const std::vector<semantic::Product>& products,
                                 const LocalizerOptions& options) {
  ProductRaster r;
  r.width = grid.width();
  r.height = grid.height();
  const size_t cells = static_cast<size_t>(r.width) * r.height;
  std::vector<std::vector<uint32_t>> per_cell(cells);
  const double res = grid.resolution_m();
  const double rad = options.product_radius_m;
  const int reach = static_cast<int>(std::ceil(rad / res)) + 1;
  for (size_t i = 0; i < products.size(); ++i) {
    const semantic::Product& p = products[i];
    if (options.sharp_only && !p.sharp) continue;
    if (LabelText(p.label, options).empty()) continue;
    if (!p.position_m.allFinite()) continue;
    const Eigen::Vector2i c = grid.CellOf(p.position_m);
    for (int row = c.y() - reach; row <= c.y() + reach; ++row) {
      for (int col = c.x() - reach; col <= c.x() + reach; ++col) {
        if (!grid.Contains(col, row)) continue;
        if ((grid.CenterOf(col, row) - p.position_m).norm() > rad) continue;
        per_cell[static_cast<size_t>(row) * r.width + col].push_back(
            static_cast<uint32_t>(i));
      }
    }
  }
  r.offsets.assign(cells + 1, 0);
  for (size_t c = 0; c < cells; ++c) {
    r.offsets[c + 1] = r.offsets[c] + static_cast<uint32_t>(per_cell[c].size());
    r.ids.insert(r.ids.end(), per_cell[c].begin(), per_cell[c].end());
  }
  return r;
}

std::vector<uint32_t> VisibleProducts(const map::OccupancyGrid& grid,
                                      const ProductRaster& raster,
                                      const Vector2d& p_m,
                                      double heading_rad,
                                      const LocalizerOptions& options) {
  std::vector<uint32_t> seen;
  const double res = grid.resolution_m();
  const double step = 0.5 * res;
  const int steps = static_cast<int>(std::floor(options.max_range_m / step));
  const double fov = options.fov_deg * std::numbers::pi / 180.0;
  const Vector2d rel0 = (p_m - grid.origin_m()) / res;
  for (int i = 0; i < options.rays; ++i) {
    const double a =
        options.rays == 1
            ? heading_rad
            : heading_rad +
                  fov * (static_cast<double>(i) / (options.rays - 1) - 0.5);
    const Vector2d d(std::cos(a), std::sin(a));
    int last_c = INT32_MIN, last_r = INT32_MIN;
    for (int s = 0; s <= steps; ++s) {
      const Vector2d q = rel0 + d * (s * 0.5);
      const int c = static_cast<int>(std::floor(q.x()));
      const int r = static_cast<int>(std::floor(q.y()));
      if (c == last_c && r == last_r) continue;
      last_c = c;
      last_r = r;
      if (!grid.Contains(c, r)) break;
      const size_t cell = static_cast<size_t>(r) * raster.width + c;
      for (uint32_t k = raster.offsets[cell]; k < raster.offsets[cell + 1]; ++k)
        seen.push_back(raster.ids[k]);
      if (grid.at(c, r) != map::Cell::kFree) break;
    }
  }
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  return seen;
}

uint64_t PoseMapSourceHash(const map::OccupancyGrid& grid,
                           const std::vector<semantic::Product>& products,
                           const LocalizerOptions& options,
                           const TextEncoder& encoder) {
  uint64_t h = 0xcbf29ce484222325ull;
  h = MixValue(h, grid.width());
  h = MixValue(h, grid.height());
  h = MixValue(h, grid.resolution_m());
  h = MixValue(h, grid.origin_m().x());
  h = MixValue(h, grid.origin_m().y());
  h = MixBytes(h, grid.cells().data(), grid.cells().size());
  h = MixValue(h, static_cast<uint64_t>(products.size()));
  for (const semantic::Product& p : products) {
    h = MixString(h, p.label.brand);
    h = MixString(h, p.label.category);
    h = MixValue(h, p.label.is_product);
    h = MixValue(h, p.sharp);
    h = MixValue(h, p.position_m.x());
    h = MixValue(h, p.position_m.y());
  }
  h = MixString(h, ShapeJson(options).dump());
  h = MixString(h, encoder.name());
  return h;
}

Result<PoseMap> BuildPoseMap(const map::OccupancyGrid& grid,
                             const std::vector<semantic::Product>& products,
                             TextEncoder& encoder,
                             const LocalizerOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  GIST_RETURN_IF_ERROR(options.Validate());
  if (grid.width() <= 0 || grid.height() <= 0)
    return InvalidArgument("BuildPoseMap: the occupancy grid is empty");
  if (encoder.dim() <= 0)
    return InvalidArgument(StrFormat("BuildPoseMap: encoder %s has dim %d",
                                     encoder.name().c_str(),
                                     encoder.dim()));
  PoseMap pm;
  pm.options = options;
  pm.encoder_name = encoder.name();
  pm.source_hash = PoseMapSourceHash(grid, products, options, encoder);
  pm.origin_m = grid.origin_m();
  pm.dim = encoder.dim();
  const double extent_x = grid.width() * grid.resolution_m();
  const double extent_y = grid.height() * grid.resolution_m();
  pm.cols = static_cast<int>(std::ceil(extent_x / options.cell_size_m - 1e-9));
  pm.rows = static_cast<int>(std::ceil(extent_y / options.cell_size_m - 1e-9));
  pm.lattice.assign(static_cast<size_t>(pm.cols) * pm.rows * options.headings,
                    -1);
  for (int r = 0; r < pm.rows; ++r) {
    for (int c = 0; c < pm.cols; ++c) {
      const Vector2d centre =
          pm.origin_m + options.cell_size_m * Vector2d(c + 0.5, r + 0.5);
      const Eigen::Vector2i g = grid.CellOf(centre);
      if (!grid.Contains(g.x(), g.y()) ||
          grid.at(g.x(), g.y()) != map::Cell::kFree)
        continue;
      for (int h = 0; h < options.headings; ++h) {
        pm.lattice[(static_cast<size_t>(r) * pm.cols + c) * options.headings +
                   h] = static_cast<int32_t>(pm.poses.size());
        pm.poses.push_back(
            {c, r, h, centre, 2 * std::numbers::pi * h / options.headings});
      }
    }
  }
  pm.product_labels.resize(products.size());
  for (size_t i = 0; i < products.size(); ++i) {
    if (options.sharp_only && !products[i].sharp) continue;
    pm.product_labels[i] = LabelText(products[i].label, options);
  }
  const ProductRaster raster = BuildProductRaster(grid, products, options);
  const int n = pm.size();
  const int threads = ThreadCount(options.threads);
  std::vector<std::vector<uint32_t>> seen(n);
  ParallelRanges(n, threads, [&](int b, int e) {
    for (int i = b; i < e; ++i) {
      seen[i] = VisibleProducts(
          grid, raster, pm.poses[i].p_m, pm.poses[i].heading_rad, options);
    }
  });
  pm.product_offsets.assign(static_cast<size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) {
    pm.product_offsets[i + 1] =
        pm.product_offsets[i] + static_cast<uint32_t>(seen[i].size());
    pm.product_ids.insert(pm.product_ids.end(), seen[i].begin(), seen[i].end());
  }
  std::vector<std::string> docs(n);
  for (int i = 0; i < n; ++i) docs[i] = pm.Text(i);
  GIST_RETURN_IF_ERROR(encoder.Fit(docs));
  pm.encoder_state = encoder.SaveState();
  pm.embeddings.assign(static_cast<size_t>(n) * pm.dim, 0.0f);
  ParallelRanges(n, threads, [&](int b, int e) {
    for (int i = b; i < e; ++i) {
      // Neighbouring poses often see the same products: encode a document
      // once per run of equal documents.
      if (i > b && docs[i] == docs[i - 1]) {
        std::memcpy(pm.embeddings.data() + static_cast<size_t>(i) * pm.dim,
                    pm.embeddings.data() + static_cast<size_t>(i - 1) * pm.dim,
                    sizeof(float) * pm.dim);
        continue;
      }
      encoder.Encode(docs[i],
                     {pm.embeddings.data() + static_cast<size_t>(i) * pm.dim,
                      static_cast<size_t>(pm.dim)});
    }
  });
  pm.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return pm;
}

}  // namespace gist::localize
