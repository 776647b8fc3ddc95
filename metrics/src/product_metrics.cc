#include "gist/metrics/product_metrics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/metrics/localization_metrics.h"
#include "gist/routing/route.h"
#include "gist/semantic/crops.h"

namespace gist::metrics {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;

std::vector<std::string> Words(std::string_view text) {
  static const std::set<std::string> kStop = {
      "and", "the", "goods", "food", "foods", "items", "other"};
  std::vector<std::string> out;
  std::istringstream in(semantic::NormaliseLabelText(text));
  std::string w;
  while (in >> w) {
    if (w.size() > 4 && w.ends_with("es"))
      w.resize(w.size() - 2);
    else if (w.size() > 3 && w.ends_with('s'))
      w.pop_back();
    if (w.size() < 3 || kStop.contains(w)) continue;
    out.push_back(w);
  }
  return out;
}

PositionErrorStats PositionStats(std::vector<double> v) {
  PositionErrorStats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto quantile = [&](double q) {
    const double pos = q * (v.size() - 1);
    const size_t lo = static_cast<size_t>(pos);
    const size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
  };
  s.median_m = quantile(0.5);
  s.p90_m = quantile(0.9);
  double sum = 0;
  for (double x : v) sum += x;
  s.mean_m = sum / v.size();
  return s;
}

nlohmann::json ToJson(const PositionErrorStats& s) {
  return {{"n", s.n},
          {"median_m", s.median_m},
          {"p90_m", s.p90_m},
          {"mean_m", s.mean_m}};
}

// ground_truth/instances.json: the placement behind each instance index (-1
// for what is no product) and the instance images' folder.
struct InstanceTable {
  std::vector<int> placement_of;
  std::string image_folder;
};
Result<InstanceTable> ReadInstanceTable(const fs::path& truth) {
  const fs::path table_path = truth / "instances.json";
  GIST_ASSIGN_OR_RETURN(nlohmann::json table,
                        ReadJsonFile(table_path.string()));
  InstanceTable out;
  if (!table.contains("instances") || !table["instances"].is_array())
    return ParseError(table_path.string() + ": needs an \"instances\" array");
  for (const auto& e : table["instances"]) {
    const int index = e.value("index", -1);
    if (index < 0 || index > 65535)
      return ParseError(table_path.string() + ": bad instance index");
    if (static_cast<int>(out.placement_of.size()) <= index)
      out.placement_of.resize(index + 1, -1);
    if (e.value("kind", "") == "product")
      out.placement_of[index] = e.value("placement", -1);
  }
  out.image_folder = table.value("image_folder", "instances");
  return out;
}

double Cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

Result<CropTruth> CropTruth::Load(const fs::path& capture_dir,
                                  const std::vector<semantic::Crop>& crops) {
  const fs::path truth = capture_dir / "ground_truth";
  GIST_ASSIGN_OR_RETURN(const InstanceTable table, ReadInstanceTable(truth));
  const std::vector<int>& placement_of = table.placement_of;
  const std::string& folder = table.image_folder;
  CropTruth out;
  out.placement.assign(crops.size(), -1);
  int loaded = -1;
  cv::Mat ids;
  for (size_t c = 0; c < crops.size(); ++c) {
    const semantic::Crop& crop = crops[c];
    if (crop.frame != loaded) {
      const fs::path image =
          truth / folder / (capture::FrameId(crop.frame) + ".png");
      ids = cv::imread(image.string(), cv::IMREAD_UNCHANGED);
      if (ids.empty() || ids.type() != CV_16UC1)
        return IoError(image.string() +
                       ": missing or not a 16-bit instance image");
      loaded = crop.frame;
    }
    const cv::Rect2d& b = crop.detection_box;
    const cv::Rect core(static_cast<int>(b.x + 0.25 * b.width),
                        static_cast<int>(b.y + 0.25 * b.height),
                        std::max(1, static_cast<int>(0.5 * b.width)),
                        std::max(1, static_cast<int>(0.5 * b.height)));
    const cv::Rect r = core & cv::Rect(0, 0, ids.cols, ids.rows);
    std::map<int, int> votes;
    for (int v = r.y; v < r.y + r.height; ++v) {
      const uint16_t* row = ids.ptr<uint16_t>(v);
      for (int u = r.x; u < r.x + r.width; ++u) {
        const int idx = row[u];
        if (idx < static_cast<int>(placement_of.size()) &&
            placement_of[idx] >= 0)
          ++votes[placement_of[idx]];
      }
    }
    int best = -1, best_votes = 0;
    for (const auto& [p, n] : votes) {
      if (n > best_votes) best = p, best_votes = n;
    }
    // A product covering under a tenth of the core is background.
    if (best_votes * 10 >= std::max(1, r.area())) out.placement[c] = best;
  }
  return out;
}

LabelMatch MatchLabel(const semantic::ProductLabel& label,
                      const scenes::Sku& sku,
                      const scenes::Scene& scene) {
  const std::string name = semantic::NormaliseLabelText(label.name);
  const std::string true_name = semantic::NormaliseLabelText(sku.name);
  if (!true_name.empty() &&
      (" " + name + " ").find(" " + true_name + " ") != std::string::npos)
    return LabelMatch::kExact;
  const std::string brand = semantic::NormaliseLabelText(label.brand);
  if (!brand.empty() && brand == semantic::NormaliseLabelText(sku.brand))
    return LabelMatch::kBrandOnly;
  std::set<std::string> truth_words;
  std::string zone_name = sku.zone;
  if (const scenes::Zone* z = scene.FindZone(sku.zone)) zone_name = z->name;
  std::string category_id = sku.category;
  std::replace(category_id.begin(), category_id.end(), '_', ' ');
  for (const std::string& source : {zone_name, category_id, sku.product_type}) {
    for (auto& w : Words(source)) truth_words.insert(w);
  }
  for (const auto& w : Words(label.category)) {
    if (truth_words.contains(w)) return LabelMatch::kCategoryOnly;
  }
  return LabelMatch::kWrong;
}

ProductScore ScoreProducts(const semantic::ProductMap& map,
                           const topology::Graph& graph,
                           const CropTruth& truth,
                           const scenes::Scene& scene,
                           const scenes::Catalogue& catalogue) {
  ProductScore s;
  s.products = static_cast<int>(map.products.size());
  std::set<std::string> stocked;
  std::map<int, LevelRecall> levels;
  for (const auto& pl : scene.placements) {
    stocked.insert(pl.sku_id);
    LevelRecall& l = levels[pl.level];
    l.level = pl.level;
    ++l.placements;
  }
  s.skus_stocked = static_cast<int>(stocked.size());
  s.placements = static_cast<int>(scene.placements.size());

  std::vector<int> found(scene.placements.size(), 0);  // 1 seen, 2 exact
  std::set<std::string> skus_found;
  std::vector<double> raw_err, snap_err;
  for (const semantic::Product& p : map.products) {
    std::map<int, int> votes;
    for (int o : p.observations) {
      const int crop = map.observations[o].crop;
      const int pl = crop < static_cast<int>(truth.placement.size())
                         ? truth.placement[crop]
                         : -1;
      if (pl >= 0) ++votes[pl];
    }
    if (p.sharp) ++s.sharp_products;
    if (votes.empty()) {
      ++s.products_background;
      continue;
    }
    ++s.products_true;
    int pl = votes.begin()->first, best = 0;
    for (const auto& [k, n] : votes) {
      if (n > best) pl = k, best = n;
    }
    const scenes::Placement& placement = scene.placements[pl];
    const scenes::Sku* sku = catalogue.Find(placement.sku_id);
    const LabelMatch match =
        sku ? MatchLabel(p.label, *sku, scene) : LabelMatch::kWrong;
    switch (match) {
      case LabelMatch::kExact:
        ++s.label_exact;
        break;
      case LabelMatch::kBrandOnly:
        ++s.label_brand_only;
        break;
      case LabelMatch::kCategoryOnly:
        ++s.label_category_only;
        break;
      case LabelMatch::kWrong:
        ++s.label_wrong;
        break;
    }
    if (p.sharp && match == LabelMatch::kExact) ++s.sharp_exact;
    for (const auto& [k, n] : votes) {
      found[k] = std::max(found[k], 1);
      skus_found.insert(scene.placements[k].sku_id);
    }
    if (match == LabelMatch::kExact) found[pl] = 2;

    const Vector2d true_m = placement.position_m.head<2>();
    raw_err.push_back((p.raw_position_m - true_m).norm());
    snap_err.push_back((p.position_m - true_m).norm());

    if (p.binding && p.binding->edge_id >= 0 &&
        p.binding->edge_id < graph.num_edges()) {
      const topology::Edge& e = graph.edges()[p.binding->edge_id];
      const Vector2d a = graph.nodes()[e.a].position_m,
                     b = graph.nodes()[e.b].position_m;
      const routing::EdgeBinding tb =
          routing::ProjectOntoEdge(graph, p.binding->edge_id, true_m);
      const double lateral = Cross(b - a, true_m - tb.projection_m);
      const routing::Side true_side = lateral > 0   ? routing::Side::kLeft
                                      : lateral < 0 ? routing::Side::kRight
                                                    : routing::Side::kOn;
      ++s.side_checked;
      if (true_side != routing::Side::kOn && true_side == p.binding->side)
        ++s.side_correct;
      // The aisle point in front of the true placement.
      const scenes::Fixture* f = scene.FindFixture(placement.fixture_id);
      if (f && placement.face >= 0 &&
          placement.face < static_cast<int>(f->faces.size())) {
        const Vector2d aisle = true_m + 0.5 * f->faces[placement.face].normal;
        ++s.edge_checked;
        if ((p.binding->projection_m - aisle).norm() <= 1.5)
          ++s.edge_near_truth;
      }
    }
  }
  for (size_t k = 0; k < found.size(); ++k) {
    if (!found[k]) continue;
    ++s.placements_found;
    LevelRecall& l = levels[scene.placements[k].level];
    ++l.found;
    if (found[k] == 2) ++l.found_exact;
  }
  for (const auto& [level, l] : levels) s.by_level.push_back(l);
  s.distinct_skus_found = static_cast<int>(skus_found.size());
  s.found_by_placement = found;
  s.error_raw = PositionStats(std::move(raw_err));
  s.error_snapped = PositionStats(std::move(snap_err));
  return s;
}

nlohmann::json ToJson(const ProductScore& s) {
  nlohmann::json levels = nlohmann::json::array();
  for (const LevelRecall& l : s.by_level) {
    levels.push_back(
        {{"level", l.level},
         {"placements", l.placements},
         {"found", l.found},
         {"found_exact", l.found_exact},
         {"recall", l.placements ? double(l.found) / l.placements : 0.0},
         {"recall_exact",
          l.placements ? double(l.found_exact) / l.placements : 0.0}});
  }
  const double t = std::max(1, s.products_true);
  return {
      {"products", s.products},
      {"products_background", s.products_background},
      {"products_true", s.products_true},
      {"skus_stocked", s.skus_stocked},
      {"distinct_skus_found", s.distinct_skus_found},
      {"placements", s.placements},
      {"placements_found", s.placements_found},
      {"placement_recall",
       s.placements ? double(s.placements_found) / s.placements : 0.0},
      {"recall_by_level", std::move(levels)},
      {"labels",
       {{"exact", s.label_exact},
        {"brand_only", s.label_brand_only},
        {"category_only", s.label_category_only},
        {"wrong", s.label_wrong},
        {"exact_share", s.label_exact / t},
        {"brand_only_share", s.label_brand_only / t},
        {"category_only_share", s.label_category_only / t},
        {"wrong_share", s.label_wrong / t}}},
      {"sharp_products", s.sharp_products},
      {"sharp_exact", s.sharp_exact},
      {"position_error_raw", ToJson(s.error_raw)},
      {"position_error_snapped", ToJson(s.error_snapped)},
      {"side",
       {{"checked", s.side_checked},
        {"correct", s.side_correct},
        {"accuracy",
         s.side_checked ? double(s.side_correct) / s.side_checked : 0.0}}},
      {"edge_near_truth",
       {{"checked", s.edge_checked},
        {"near", s.edge_near_truth},
        {"share",
         s.edge_checked ? double(s.edge_near_truth) / s.edge_checked : 0.0}}},
  };
}

Result<std::vector<LevelCoverage>> ScoreCoverage(
    const fs::path& capture_dir,
    const std::vector<int>& frames,
    const std::vector<semantic::Crop>& detections,
    const ProductScore& score,
    const scenes::Scene& scene,
    const CoverageOptions& options) {
  const size_t n = scene.placements.size();
  if (score.found_by_placement.size() != n) {
    return InvalidArgument(
        "ScoreCoverage: the product score is not of this scene");
  }
  GIST_ASSIGN_OR_RETURN(const CropTruth detected_truth,
                        CropTruth::Load(capture_dir, detections));
  std::vector<bool> detected(n, false);
  for (int p : detected_truth.placement) {
    if (p >= 0 && static_cast<size_t>(p) < n) detected[p] = true;
  }
  GIST_ASSIGN_OR_RETURN(const TruePoses poses, ReadTruePoses(capture_dir));
  GIST_ASSIGN_OR_RETURN(const capture::Capture capture,
                        capture::Capture::Open(capture_dir));
  const fs::path truth = capture_dir / "ground_truth";
  GIST_ASSIGN_OR_RETURN(const InstanceTable table, ReadInstanceTable(truth));
  const std::vector<int>& placement_of = table.placement_of;
  const std::string& folder = table.image_folder;
  const double cos_max =
      std::cos(options.max_oblique_deg * std::numbers::pi / 180.0);
  std::vector<bool> in_view(n, false), frontal(n, false), sharp(n, false);
  for (int f : frames) {
    if (f < 0 || f >= static_cast<int>(poses.world_T_camera.size()))
      return InvalidArgument(
          StrFormat("ScoreCoverage: frame %d has no pose", f));
    const fs::path image = truth / folder / (capture::FrameId(f) + ".png");
    const cv::Mat ids = cv::imread(image.string(), cv::IMREAD_UNCHANGED);
    if (ids.empty() || ids.type() != CV_16UC1)
      return IoError(image.string() +
                     ": missing or not a 16-bit instance image");
    struct Seen {
      int pixels = 0;
      int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;
    };
    std::map<int, Seen> seen;
    for (int v = 0; v < ids.rows; ++v) {
      const uint16_t* row = ids.ptr<uint16_t>(v);
      for (int u = 0; u < ids.cols; ++u) {
        const int idx = row[u];
        if (idx >= static_cast<int>(placement_of.size())) continue;
        const int p = placement_of[idx];
        if (p < 0 || static_cast<size_t>(p) >= n) continue;
        Seen& s = seen[p];
        ++s.pixels;
        s.u0 = std::min(s.u0, u), s.u1 = std::max(s.u1, u);
        s.v0 = std::min(s.v0, v), s.v1 = std::max(s.v1, v);
      }
    }
    const Eigen::Vector3d c = poses.world_T_camera[f].translation();
    const Vector2d camera_m(c.x(), -c.z());
    cv::Mat rgb;
    for (const auto& [p, s] : seen) {
      if (s.pixels < options.min_visible_px) continue;
      in_view[p] = true;
      const scenes::Placement& pl = scene.placements[p];
      const scenes::Fixture* fx = scene.FindFixture(pl.fixture_id);
      if (fx != nullptr && pl.face >= 0 &&
          pl.face < static_cast<int>(fx->faces.size())) {
        const Vector2d to_camera = camera_m - pl.position_m.head<2>();
        if (to_camera.norm() > 1e-6 &&
            to_camera.normalized().dot(fx->faces[pl.face].normal) < cos_max)
          continue;
      }
      frontal[p] = true;
      if (sharp[p]) continue;
      if (rgb.empty()) {
        GIST_ASSIGN_OR_RETURN(rgb, capture.LoadRgb(f));
      }
      const cv::Rect box =
          cv::Rect(s.u0, s.v0, s.u1 - s.u0 + 1, s.v1 - s.v0 + 1) &
          cv::Rect(0, 0, rgb.cols, rgb.rows);
      if (box.area() > 0 && semantic::LaplacianVariance(rgb(box).clone()) >=
                                options.min_sharpness)
        sharp[p] = true;
    }
  }
  std::map<int, LevelCoverage> levels;
  for (size_t p = 0; p < n; ++p) {
    LevelCoverage& l = levels[scene.placements[p].level];
    l.level = scene.placements[p].level;
    ++l.placements;
    if (score.found_by_placement[p] > 0) {
      ++l.found;
    } else if (detected[p]) {
      ++l.not_labelled;
    } else if (!in_view[p]) {
      ++l.never_in_view;
    } else if (!frontal[p]) {
      ++l.too_oblique;
    } else if (!sharp[p]) {
      ++l.too_blurred;
    } else {
      ++l.not_detected;
    }
  }
  std::vector<LevelCoverage> out;
  for (const auto& [level, l] : levels) out.push_back(l);
  return out;
}

nlohmann::json ToJson(const std::vector<LevelCoverage>& coverage) {
  nlohmann::json rows = nlohmann::json::array();
  for (const LevelCoverage& l : coverage) {
    rows.push_back({{"level", l.level},
                    {"placements", l.placements},
                    {"found", l.found},
                    {"not_labelled", l.not_labelled},
                    {"never_in_view", l.never_in_view},
                    {"too_oblique", l.too_oblique},
                    {"too_blurred", l.too_blurred},
                    {"not_detected", l.not_detected}});
  }
  return rows;
}

}  // namespace gist::metrics
