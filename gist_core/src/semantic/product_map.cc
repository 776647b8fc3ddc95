#include "gist/semantic/product_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <numeric>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"
#include "gist/common/kd_tree_2d.h"
#include "gist/common/option_checks.h"
#include "gist/common/strings.h"
#include "gist/map/line_cells.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using Eigen::Vector2d;
using Eigen::Vector2i;
using Eigen::Vector3d;
using internal::Median;

Status ValidateFields(std::string_view prefix, const ProductMapOptions& o) {
  auto range =
      [&](const char* name, double v, double lo, double hi, bool open_lo) {
        return CheckOptionRange(prefix, name, v, lo, hi, open_lo);
      };
  GIST_RETURN_IF_ERROR(
      range("box_core_fraction", o.box_core_fraction, 0, 1, true));
  GIST_RETURN_IF_ERROR(
      range("min_depth_pixels", o.min_depth_pixels, 1, 10000, false));
  GIST_RETURN_IF_ERROR(range("min_confidence", o.min_confidence, 0, 2, false));
  GIST_RETURN_IF_ERROR(
      range("snap_extension_m", o.snap_extension_m, 0, 5, false));
  GIST_RETURN_IF_ERROR(range("max_snap_m", o.max_snap_m, 0, 5, false));
  GIST_RETURN_IF_ERROR(
      range("snap_tolerance_m", o.snap_tolerance_m, 0, 1, false));
  GIST_RETURN_IF_ERROR(range("grid_ray_max_m", o.grid_ray_max_m, 0, 50, true));
  GIST_RETURN_IF_ERROR(range("merge_radius_m", o.merge_radius_m, 0, 10, false));
  GIST_RETURN_IF_ERROR(
      range("partial_merge_radius_m", o.partial_merge_radius_m, 0, 2, false));
  GIST_RETURN_IF_ERROR(range(
      "partial_max_height_gap_m", o.partial_max_height_gap_m, 0, 2, false));
  return Ok();
}

Vector2d ToMap(const Vector3d& world) { return {world.x(), -world.z()}; }

Vector2d MedianPoint(const std::vector<Vector2d>& points) {
  std::vector<double> xs, ys;
  for (const auto& p : points) {
    xs.push_back(p.x());
    ys.push_back(p.y());
  }
  return {Median(xs), Median(ys)};
}

// The key observations merge on: name and brand, or for a partial answer
// (no name) brand and category.
std::string MergeKey(const ProductLabel& label) {
  const std::string name = NormaliseLabelText(label.name);
  const std::string brand = NormaliseLabelText(label.brand);
  if (!name.empty()) return name + "|" + brand;
  return "|" + brand + "|" + NormaliseLabelText(label.category);
}

std::string LabelIdentity(const ProductLabel& l) {
  return l.name + "\x1f" + l.brand + "\x1f" + l.packaging + "\x1f" + l.category;
}

struct Snap {
  bool hit = false;     // the ray entered an occupied cell
  Vector2d boundary_m;  // where it entered
  Vector2d access_m;    // centre of the last non-occupied cell before it
};

// Walks the grid from the camera's cell through `point` to `extension_m`
// past it; reports where the ray first enters an occupied cell.
Snap CastToShelf(const map::OccupancyGrid& grid,
                 const Vector2d& camera_m,
                 const Vector2d& point_m,
                 double extension_m) {
  Snap snap;
  const Vector2d d = point_m - camera_m;
  const double len = d.norm();
  if (len < 1e-6) return snap;
  const Vector2d end_m = point_m + d / len * extension_m;
  const Vector2i a = grid.CellOf(camera_m);
  const Vector2i b = grid.CellOf(end_m);
  if (!grid.Contains(a.x(), a.y())) return snap;
  if (grid.at(a.x(), a.y()) == map::Cell::kOccupied) return snap;
  Vector2i previous = a;
  map::VisitLineCells(a, b, [&](int col, int row) {
    if (!grid.Contains(col, row)) return false;
    if (grid.at(col, row) == map::Cell::kOccupied) {
      const Vector2d free_c = grid.CenterOf(previous.x(), previous.y());
      const Vector2d occ_c = grid.CenterOf(col, row);
      // The crossing between the two cell centres, projected on the ray.
      const Vector2d mid = 0.5 * (free_c + occ_c);
      const Vector2d u = d / len;
      snap.hit = true;
      snap.boundary_m = camera_m + u * u.dot(mid - camera_m);
      snap.access_m = free_c;
      return false;
    }
    previous = {col, row};
    return true;
  });
  return snap;
}

}  // namespace

Status ProductMapOptions::Validate() const { return ValidateFields("", *this); }

nlohmann::json ToJson(const ProductMapOptions& o) {
  return {{"box_core_fraction", o.box_core_fraction},
          {"min_depth_pixels", o.min_depth_pixels},
          {"min_confidence", o.min_confidence},
          {"snap", o.snap},
          {"snap_extension_m", o.snap_extension_m},
          {"max_snap_m", o.max_snap_m},
          {"snap_tolerance_m", o.snap_tolerance_m},
          {"grid_ray_without_depth", o.grid_ray_without_depth},
          {"grid_ray_max_m", o.grid_ray_max_m},
          {"merge_radius_m", o.merge_radius_m},
          {"partial_merge_radius_m", o.partial_merge_radius_m},
          {"partial_max_height_gap_m", o.partial_max_height_gap_m}};
}

Result<ProductMapOptions> ProductMapOptionsFromJson(const nlohmann::json& j,
                                                    std::string_view source) {
  ProductMapOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("box_core_fraction", o.box_core_fraction);
  r.Optional("min_depth_pixels", o.min_depth_pixels);
  r.Optional("min_confidence", o.min_confidence);
  r.Optional("snap", o.snap);
  r.Optional("snap_extension_m", o.snap_extension_m);
  r.Optional("max_snap_m", o.max_snap_m);
  r.Optional("snap_tolerance_m", o.snap_tolerance_m);
  r.Optional("grid_ray_without_depth", o.grid_ray_without_depth);
  r.Optional("grid_ray_max_m", o.grid_ray_max_m);
  r.Optional("merge_radius_m", o.merge_radius_m);
  r.Optional("partial_merge_radius_m", o.partial_merge_radius_m);
  r.Optional("partial_max_height_gap_m", o.partial_max_height_gap_m);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

std::optional<double> MedianBoxDepth(const cv::Mat& depth,
                                     const cv::Mat& confidence,
                                     const capture::Intrinsics& rgb_k,
                                     const cv::Rect2d& b,
                                     double centre_x,
                                     double width_fraction,
                                     const ProductMapOptions& options) {
  // At depth resolution.
  const double sx = static_cast<double>(depth.cols) / rgb_k.width;
  const double sy = static_cast<double>(depth.rows) / rgb_k.height;
  const double f = options.box_core_fraction;
  const double cu = b.x + centre_x * b.width, cv_ = b.y + 0.5 * b.height;
  const int u0 = std::max(
      0,
      static_cast<int>(std::floor((cu - 0.5 * width_fraction * b.width) * sx)));
  const int u1 = std::min(
      depth.cols - 1,
      static_cast<int>(std::floor((cu + 0.5 * width_fraction * b.width) * sx)));
  const int v0 = std::max(
      0, static_cast<int>(std::floor((cv_ - 0.5 * f * b.height) * sy)));
  const int v1 =
      std::min(depth.rows - 1,
               static_cast<int>(std::floor((cv_ + 0.5 * f * b.height) * sy)));
  std::vector<double> zs;
  for (int v = v0; v <= v1; ++v) {
    const uint16_t* dz = depth.ptr<uint16_t>(v);
    const uint8_t* cf = confidence.ptr<uint8_t>(v);
    for (int u = u0; u <= u1; ++u) {
      if (dz[u] > 0 && cf[u] >= options.min_confidence)
        zs.push_back(dz[u] * 1e-3);
    }
  }
  if (static_cast<int>(zs.size()) < options.min_depth_pixels)
    return std::nullopt;
  return Median(std::move(zs));
}

void LocateDetection(const capture::Capture& capture,
                     const cv::Mat& depth,
                     const cv::Mat& confidence,
                     double floor_height_m,
                     const ProductMapOptions& options,
                     DetectionRecord* record) {
  const capture::Frame& frame = capture.frame(record->frame);
  const capture::Intrinsics rgb_k =
      frame.rgb_intrinsics.value_or(capture.rgb_intrinsics());
  const cv::Rect2d& b = record->box;
  const Eigen::Isometry3d& T = frame.world_T_camera;
  const std::optional<double> z = MedianBoxDepth(
      depth, confidence, rgb_k, b, 0.5, options.box_core_fraction, options);
  record->located = z.has_value();
  if (!z) return;
  const double v = b.y + 0.5 * b.height;
  auto unproject = [&](double u, double depth_m) {
    const Vector3d ray((u - rgb_k.cx) / rgb_k.fx, (v - rgb_k.cy) / rgb_k.fy, 1);
    return Vector3d(T.translation() + depth_m * (T.linear() * ray));
  };
  const Vector3d centre = unproject(b.x + 0.5 * b.width, *z);
  record->depth_m = *z;
  record->centre_m = ToMap(centre);
  record->height_m = centre.y() - floor_height_m;
  const std::optional<double> zl =
      MedianBoxDepth(depth, confidence, rgb_k, b, 0.2, 0.2, options);
  const std::optional<double> zr =
      MedianBoxDepth(depth, confidence, rgb_k, b, 0.8, 0.2, options);
  const Vector2d l = ToMap(unproject(b.x + 0.2 * b.width, zl.value_or(*z)));
  const Vector2d r = ToMap(unproject(b.x + 0.8 * b.width, zr.value_or(*z)));
  // Extended from 20 % and 80 % of the width to the box edges.
  record->left_m = l + (l - r) / 3.0;
  record->right_m = r + (r - l) / 3.0;
  record->frontality = 1;
  const Vector2d face = r - l;
  const Vector2d view = record->centre_m - ToMap(T.translation());
  if (zl && zr && face.norm() > 1e-6 && view.norm() > 1e-6) {
    const Vector2d normal(-face.y(), face.x());
    record->frontality = std::abs(normal.normalized().dot(view.normalized()));
  }
}

std::string NormaliseLabelText(std::string_view text) {
  std::string out;
  bool pending_space = false;
  for (unsigned char c : text) {
    if (std::isalnum(c)) {
      if (pending_space && !out.empty()) out.push_back(' ');
      pending_space = false;
      out.push_back(static_cast<char>(std::tolower(c)));
    } else if (c != '\'') {  // "Patak's" → "pataks"
      pending_space = true;
    }
  }
  return out;
}

Result<ProductMap> LocateProducts(const capture::Capture& capture,
                                  const map::OccupancyGrid& grid,
                                  double floor_height_m,
                                  const std::vector<Crop>& crops,
                                  const std::vector<ProductLabel>& labels,
                                  const ProductMapOptions& options) {
  GIST_RETURN_IF_ERROR(ValidateFields("product_map", options));
  if (crops.size() != labels.size()) {
    return InvalidArgument(
        StrFormat("%zu crops but %zu labels", crops.size(), labels.size()));
  }
  ProductMap out;
  // Crops arrive grouped by frame: load each frame's depth once.
  int loaded_frame = -1;
  cv::Mat depth, confidence;
  for (size_t c = 0; c < crops.size(); ++c) {
    const Crop& crop = crops[c];
    if (!labels[c].is_product) {
      ++out.not_products;
      continue;
    }
    if (crop.frame < 0 || crop.frame >= capture.size()) {
      return InvalidArgument(
          StrFormat("crop %zu: frame %d is not in the capture", c, crop.frame));
    }
    if (crop.frame != loaded_frame) {
      GIST_ASSIGN_OR_RETURN(depth, capture.LoadDepth(crop.frame));
      GIST_ASSIGN_OR_RETURN(confidence, capture.LoadConfidence(crop.frame));
      loaded_frame = crop.frame;
    }
    const capture::Frame& frame = capture.frame(crop.frame);
    const capture::Intrinsics rgb_k =
        frame.rgb_intrinsics.value_or(capture.rgb_intrinsics());
    Observation o;
    o.crop = static_cast<int>(c);
    o.frame = crop.frame;
    o.pass = crop.pass;
    o.box = crop.detection_box;
    o.label = labels[c];
    o.track = crop.track;

    const cv::Rect2d& b = crop.detection_box;
    const double cu = b.x + 0.5 * b.width, cv_ = b.y + 0.5 * b.height;
    const std::optional<double> z = MedianBoxDepth(
        depth, confidence, rgb_k, b, 0.5, options.box_core_fraction, options);
    // X = t + Z · R · K⁻¹ · ũ at the box centre (RGB intrinsics).
    const Vector3d ray(
        (cu - rgb_k.cx) / rgb_k.fx, (cv_ - rgb_k.cy) / rgb_k.fy, 1.0);
    const Eigen::Isometry3d& T = frame.world_T_camera;
    const Vector3d ray_world = T.linear() * ray;
    o.camera_m = ToMap(T.translation());
    if (!z) {
      // No depth: walk the ray's floor projection on the grid.
      const Vector2d dir = ToMap(ray_world);
      const double horizontal = dir.norm();
      Snap s;
      if (options.grid_ray_without_depth && horizontal > 1e-6) {
        s = CastToShelf(grid,
                        o.camera_m,
                        o.camera_m + dir / horizontal * options.grid_ray_max_m,
                        0.0);
      }
      if (!s.hit) {
        ++out.dropped_no_depth;
        out.observations.push_back(std::move(o));
        continue;
      }
      const double run = (s.boundary_m - o.camera_m).norm();
      o.has_depth = true;
      o.from_grid = true;
      o.raw_m = o.position_m = s.boundary_m;
      o.access_m = s.access_m;
      o.height_m = T.translation().y() + run * ray_world.y() / horizontal -
                   floor_height_m;
      ++out.placed_by_grid;
      out.observations.push_back(std::move(o));
      continue;
    }
    o.has_depth = true;
    o.depth_m = *z;
    const Vector3d world = T.translation() + o.depth_m * ray_world;
    o.raw_m = ToMap(world);
    o.height_m = world.y() - floor_height_m;
    o.position_m = o.raw_m;
    o.access_m = o.raw_m;
    if (options.snap) {
      const Snap s =
          CastToShelf(grid, o.camera_m, o.raw_m, options.snap_extension_m);
      const double move = s.hit ? (s.boundary_m - o.raw_m).norm() : 0.0;
      if (s.hit && move <= options.max_snap_m) {
        o.access_m = s.access_m;
        if (move > options.snap_tolerance_m && move > 1e-9) {
          o.snapped = true;
          o.position_m = s.boundary_m;
        }
      }
    }
    if (o.snapped) ++out.snapped;
    out.observations.push_back(std::move(o));
  }

  // Merge: group by key (ordered map → deterministic), then single-linkage
  // clusters within merge_radius_m; the views of one track are one product
  // whatever their labels. One union-find over all observations.
  std::vector<int> parent(out.observations.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto unite = [&](int a, int b) {
    const int ra = find(a), rb = find(b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  };
  std::map<std::string, std::vector<int>> by_key;
  std::map<int, int> first_of_track;
  for (size_t i = 0; i < out.observations.size(); ++i) {
    const Observation& o = out.observations[i];
    if (!o.has_depth) continue;
    by_key[MergeKey(o.label)].push_back(static_cast<int>(i));
    if (o.track >= 0) {
      const auto [it, fresh] =
          first_of_track.emplace(o.track, static_cast<int>(i));
      if (!fresh) unite(it->second, static_cast<int>(i));
    }
  }
  for (const auto& [key, members] : by_key) {
    for (size_t i = 0; i < members.size(); ++i) {
      for (size_t k = i + 1; k < members.size(); ++k) {
        const double d = (out.observations[members[i]].position_m -
                          out.observations[members[k]].position_m)
                             .norm();
        if (d <= options.merge_radius_m) unite(members[i], members[k]);
      }
    }
  }
  // Partial answers of tracks join the nearest complete answer at their spot.
  if (options.partial_merge_radius_m > 0) {
    std::vector<int> complete;
    std::vector<Vector2d> points;
    for (size_t i = 0; i < out.observations.size(); ++i) {
      const Observation& o = out.observations[i];
      if (o.has_depth && o.track >= 0 && !o.label.name.empty() &&
          !o.label.brand.empty()) {
        complete.push_back(static_cast<int>(i));
        points.push_back(o.position_m);
      }
    }
    const KdTree2d tree(points);
    const double r2 =
        options.partial_merge_radius_m * options.partial_merge_radius_m;
    for (size_t i = 0; i < out.observations.size(); ++i) {
      const Observation& o = out.observations[i];
      if (!o.has_depth || o.track < 0 ||
          (!o.label.name.empty() && !o.label.brand.empty())) {
        continue;
      }
      for (const KdTree2d::Neighbor& n :
           tree.Knn(o.position_m, KdTree2d::kMaxK, r2)) {
        const Observation& c = out.observations[complete[n.index]];
        if (std::abs(c.height_m - o.height_m) <=
            options.partial_max_height_gap_m) {
          unite(static_cast<int>(i), complete[n.index]);
          break;
        }
      }
    }
  }
  struct Cluster {
    std::vector<int> members;
  };
  std::map<int, std::vector<int>> groups;  // root → members, ascending
  for (size_t i = 0; i < out.observations.size(); ++i) {
    if (out.observations[i].has_depth)
      groups[find(static_cast<int>(i))].push_back(static_cast<int>(i));
  }
  std::vector<Cluster> clusters;
  for (auto& [root, group] : groups) clusters.push_back({group});
  // Products in order of their first observation (stable across runs).
  std::sort(
      clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) {
        return a.members.front() < b.members.front();
      });
  for (const Cluster& cl : clusters) {
    Product p;
    p.id = static_cast<int>(out.products.size());
    p.count = static_cast<int>(cl.members.size());
    std::vector<Vector2d> pos, raw, access;
    std::vector<double> heights;
    std::map<std::string, int> votes;
    for (int m : cl.members) {
      Observation& o = out.observations[m];
      o.product = p.id;
      pos.push_back(o.position_m);
      raw.push_back(o.raw_m);
      access.push_back(o.access_m);
      heights.push_back(o.height_m);
      // Sharp observations' labels outvote blurry ones; within a track a
      // complete answer (name and brand) outvotes a partial one.
      const bool complete = !o.label.name.empty() && !o.label.brand.empty();
      votes[LabelIdentity(o.label)] +=
          (o.label.blurry ? 1 : 3) + (o.track >= 0 && complete ? 3 : 0);
      p.sharp = p.sharp || !o.label.blurry;
      p.observations.push_back(m);
    }
    int best = -1;
    for (int m : cl.members) {
      const Observation& o = out.observations[m];
      const int v = votes[LabelIdentity(o.label)];
      if (v > best) {
        best = v;
        p.label = o.label;
        p.pass = o.pass;
      }
    }
    p.label.blurry = !p.sharp;
    p.key = MergeKey(p.label);
    p.position_m = MedianPoint(pos);
    p.raw_position_m = MedianPoint(raw);
    p.access_m = MedianPoint(access);
    p.height_m = Median(heights);
    out.products.push_back(std::move(p));
  }
  return out;
}

void BindProducts(const topology::Graph& graph,
                  const map::OccupancyGrid& grid,
                  ProductMap* products) {
  if (graph.num_edges() == 0) return;
  const auto clear = [&](const Vector2d& from, const Vector2d& to) {
    const Vector2i a = grid.CellOf(from), b = grid.CellOf(to);
    return map::VisitLineCells(a, b, [&](int col, int row) {
      return grid.Contains(col, row) &&
             grid.at(col, row) != map::Cell::kOccupied;
    });
  };
  for (Product& p : products->products) {
    std::vector<routing::EdgeBinding> candidates;
    for (int e = 0; e < graph.num_edges(); ++e)
      candidates.push_back(routing::ProjectOntoEdge(graph, e, p.position_m));
    std::stable_sort(
        candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
          return a.distance_m < b.distance_m;
        });
    p.binding = candidates.front();
    for (const auto& c : candidates) {
      if (clear(c.projection_m, p.access_m)) {
        p.binding = c;
        break;
      }
    }
  }
}

nlohmann::json ProductsToJson(const ProductMap& map) {
  nlohmann::json list = nlohmann::json::array();
  for (const Product& p : map.products) {
    nlohmann::json frames = nlohmann::json::array();
    for (int o : p.observations) frames.push_back(map.observations[o].frame);
    nlohmann::json j = {
        {"id", p.id},
        {"name", p.label.name},
        {"brand", p.label.brand},
        {"packaging", p.label.packaging},
        {"category", p.label.category},
        {"pass", DetectionPassName(p.pass)},
        {"position_m", p.position_m},
        {"raw_position_m", p.raw_position_m},
        {"access_m", p.access_m},
        {"height_m", p.height_m},
        {"count", p.count},
        {"sharp", p.sharp},
        {"frames", std::move(frames)},
    };
    if (p.binding) {
      j["edge"] = p.binding->edge_id;
      j["t"] = p.binding->t;
      j["side"] = routing::SideName(p.binding->side);
      j["distance_m"] = p.binding->distance_m;
      j["projection_m"] = p.binding->projection_m;
    }
    list.push_back(std::move(j));
  }
  return list;
}

Result<std::vector<Product>> ProductsFromJson(const nlohmann::json& j,
                                              std::string_view source) {
  if (!j.is_array())
    return ParseError(std::string(source) + ": must be an array");
  std::vector<Product> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string where = StrFormat(
        "%.*s[%zu]", static_cast<int>(source.size()), source.data(), i);
    JsonReader r(j[i], where);
    Product p;
    std::string pass = "shelf", side;
    std::vector<int> frames;
    int edge = -1;
    double t = 0, distance = 0;
    Vector2d projection = Vector2d::Zero();
    r.Required("id", p.id);
    r.Required("name", p.label.name);
    r.Required("brand", p.label.brand);
    r.Required("packaging", p.label.packaging);
    r.Required("category", p.label.category);
    r.Optional("pass", pass);
    r.Required("position_m", p.position_m);
    r.Optional("raw_position_m", p.raw_position_m);
    r.Optional("access_m", p.access_m);
    r.Optional("height_m", p.height_m);
    r.Required("count", p.count);
    r.Required("sharp", p.sharp);
    r.Optional("frames", frames);
    r.Optional("edge", edge);
    r.Optional("t", t);
    r.Optional("side", side);
    r.Optional("distance_m", distance);
    r.Optional("projection_m", projection);
    if (pass != "shelf" && pass != "produce")
      r.Fail("pass", "must be \"shelf\" or \"produce\"");
    if (p.id != static_cast<int>(i))
      r.Fail("id", "must equal the position in the list");
    GIST_RETURN_IF_ERROR(r.Finish());
    p.pass =
        pass == "produce" ? DetectionPass::kProduce : DetectionPass::kShelf;
    p.label.blurry = !p.sharp;
    p.key = MergeKey(p.label);
    if (edge >= 0) {
      routing::EdgeBinding b;
      b.edge_id = edge;
      b.t = t;
      b.point_m = p.position_m;
      b.projection_m = projection;
      b.distance_m = distance;
      b.side = side == "left"    ? routing::Side::kLeft
               : side == "right" ? routing::Side::kRight
                                 : routing::Side::kOn;
      p.binding = b;
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace gist::semantic
