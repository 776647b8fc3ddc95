#include "gist/generators/simulated_navcomposer.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::generators {
namespace {

std::string Plural(std::string_view packaging) {
  std::string p(packaging);
  if (p == "loose") return "loose produce";
  if (p == "box" || p == "pouch") return p + "es";
  return p + "s";
}

std::string Words(std::string id) {
  std::replace(id.begin(), id.end(), '_', ' ');
  return id;
}

}  // namespace

Status SimulatedDescriberOptions::Validate() const {
  auto bad = [](const char* f, double v, const char* range) {
    return InvalidArgument(
        StrFormat("simulated_navcomposer.%s = %g: must be in %s", f, v, range));
  };
  if (width < 16 || width > 4096) return bad("width", width, "[16, 4096]");
  if (height < 16 || height > 4096) return bad("height", height, "[16, 4096]");
  if (!(horizontal_fov_deg > 20 && horizontal_fov_deg < 120))
    return bad("horizontal_fov_deg", horizontal_fov_deg, "(20, 120)");
  if (!(camera_height_m > 0.2 && camera_height_m <= 2.5))
    return bad("camera_height_m", camera_height_m, "(0.2, 2.5]");
  if (!(min_area_fraction >= 0 && min_area_fraction < 1))
    return bad("min_area_fraction", min_area_fraction, "[0, 1)");
  for (auto [f, v] : {std::pair{"clutter_weight", clutter_weight},
                      std::pair{"wall_section_weight", wall_section_weight},
                      std::pair{"product_weight", product_weight},
                      std::pair{"fixture_weight", fixture_weight}})
    if (!(v >= 0 && v <= 100)) return bad(f, v, "[0, 100]");
  if (max_objects < 1 || max_objects > 10)
    return bad("max_objects", max_objects, "[1, 10]");
  return Ok();
}

nlohmann::json ToJson(const SimulatedDescriberOptions& o) {
  return {{"width", o.width},
          {"height", o.height},
          {"horizontal_fov_deg", o.horizontal_fov_deg},
          {"camera_height_m", o.camera_height_m},
          {"min_area_fraction", o.min_area_fraction},
          {"clutter_weight", o.clutter_weight},
          {"wall_section_weight", o.wall_section_weight},
          {"product_weight", o.product_weight},
          {"fixture_weight", o.fixture_weight},
          {"max_objects", o.max_objects}};
}

Result<SimulatedDescriberOptions> SimulatedDescriberOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  SimulatedDescriberOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("width", o.width);
  r.Optional("height", o.height);
  r.Optional("horizontal_fov_deg", o.horizontal_fov_deg);
  r.Optional("camera_height_m", o.camera_height_m);
  r.Optional("min_area_fraction", o.min_area_fraction);
  r.Optional("clutter_weight", o.clutter_weight);
  r.Optional("wall_section_weight", o.wall_section_weight);
  r.Optional("product_weight", o.product_weight);
  r.Optional("fixture_weight", o.fixture_weight);
  r.Optional("max_objects", o.max_objects);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return o;
}

std::string ColourName(const scenes::Rgb& c) {
  static const std::pair<const char*, scenes::Rgb> kPalette[] = {
      {"red", {200, 40, 40}},
      {"yellow", {230, 200, 40}},
      {"blue", {40, 80, 200}},
      {"green", {40, 160, 60}},
      {"orange", {230, 130, 30}},
      {"purple", {130, 50, 160}},
      {"pink", {230, 120, 170}},
      {"white", {235, 235, 235}},
      {"black", {30, 30, 30}},
      {"grey", {128, 128, 128}},
      {"brown", {120, 80, 40}},
  };
  const char* best = "grey";
  int bd = 1 << 30;
  for (const auto& [name, p] : kPalette) {
    int d = 0;
    for (int k = 0; k < 3; ++k) {
      const int e = static_cast<int>(c[k]) - static_cast<int>(p[k]);
      d += e * e;
    }
    if (d < bd) {
      bd = d;
      best = name;
    }
  }
  return best;
}

Result<std::unique_ptr<SimulatedFrameDescriber>>
SimulatedFrameDescriber::Create(const scenes::Scene& scene,
                                const scenes::Catalogue& catalogue,
                                const SimulatedDescriberOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<SimulatedFrameDescriber> d(
      new SimulatedFrameDescriber(scene, catalogue, options));
  GIST_ASSIGN_OR_RETURN(AssetLibrary assets, AssetLibrary::LoadEmbedded());
  GIST_ASSIGN_OR_RETURN(d->mesh_, BuildSceneMesh(scene, catalogue, assets));
  capture::Intrinsics k;
  k.width = options.width;
  k.height = options.height;
  k.fx = k.fy = 0.5 * options.width /
                std::tan(0.5 * options.horizontal_fov_deg * M_PI / 180.0);
  k.cx = 0.5 * options.width;
  k.cy = 0.5 * options.height;
  ColorOptions co;
  co.blur_samples = 1;
  GIST_ASSIGN_OR_RETURN(d->renderer_, ColorRenderer::Create(d->mesh_, k, co));
  return d;
}

std::string SimulatedFrameDescriber::PhraseOf(uint32_t id) const {
  if (id == 0 || id == kFloorId || id == kWallId || id == kCeilingId) return "";
  if (id >= kClutterIdBase && id < kFloorId) {
    const size_t c = id - kClutterIdBase;
    if (c >= scene_.clutter.size()) return "";
    const scenes::Clutter& cl = scene_.clutter[c];
    const std::string colour = ColourName(cl.color);
    switch (cl.type) {
      case scenes::ClutterType::kCart:
        return "shopping cart";
      case scenes::ClutterType::kCrateStack:
        return colour + " crates";
      case scenes::ClutterType::kPromoDisplay:
        return colour + " promotional display";
      case scenes::ClutterType::kWallSection:
        return colour + " wall";
    }
    return "";
  }
  if (id >= kFixtureIdBase) {
    const size_t f = id - kFixtureIdBase;
    if (f >= scene_.fixtures.size()) return "";
    switch (scene_.fixtures[f].type) {
      case scenes::FixtureType::kWallShelf:
      case scenes::FixtureType::kGondola:
        return "shelving unit";
      case scenes::FixtureType::kEndCap:
        return "end-cap display";
      case scenes::FixtureType::kProduceTable:
      case scenes::FixtureType::kProduceBin:
        return "produce table";
      case scenes::FixtureType::kCooler:
        return "glass-door cooler";
      case scenes::FixtureType::kFreezer:
        return "freezer";
      case scenes::FixtureType::kCheckout:
        return "checkout counter";
      case scenes::FixtureType::kRack:
        return "tall rack";
      case scenes::FixtureType::kRail:
        return "railing";
    }
    return "";
  }
  const size_t p = id - 1;
  if (p >= scene_.placements.size()) return "";
  const scenes::Sku* sku = catalogue_.Find(scene_.placements[p].sku_id);
  if (!sku) return "";
  const std::string what = Words(sku->category);
  return Plural(scenes::PackagingName(sku->packaging)) + " of " +
         (sku->brand.empty() ? what : sku->brand + " " + what);
}

Result<cv::Mat> SimulatedFrameDescriber::RenderInstances(
    const instructions::ActionFrame& f) const {
  const double c = std::cos(f.heading_rad), s = std::sin(f.heading_rad);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(s, 0, c);   // right
  r.col(1) = Eigen::Vector3d(0, -1, 0);  // down
  r.col(2) = Eigen::Vector3d(c, 0, -s);  // forward
  pose.linear() = r;
  pose.translation() = WorldFromPlan(
      f.position_m.x(), f.position_m.y(), options_.camera_height_m);
  cv::Mat rgb, ids;
  std::lock_guard<std::mutex> lock(mutex_);
  GIST_RETURN_IF_ERROR(renderer_->Render(pose, pose, &rgb, &ids));
  return ids;
}

Result<std::vector<std::vector<instructions::SeenObject>>>
SimulatedFrameDescriber::Describe(
    const std::vector<instructions::ActionFrame>& frames,
    const std::string& target) const {
  std::vector<std::vector<instructions::SeenObject>> out;
  for (const instructions::ActionFrame& f : frames) {
    GIST_ASSIGN_OR_RETURN(cv::Mat ids, RenderInstances(f));
    struct Acc {
      double pixels = 0, sum_x = 0;
    };
    std::map<uint32_t, Acc> acc;
    for (int y = 0; y < ids.rows; ++y) {
      const int32_t* row = ids.ptr<int32_t>(y);
      for (int x = 0; x < ids.cols; ++x) {
        Acc& a = acc[static_cast<uint32_t>(row[x])];
        a.pixels += 1;
        a.sum_x += x;
      }
    }
    const double total = static_cast<double>(ids.rows) * ids.cols;
    // Per phrase: summed salience, position of the most salient instance.
    struct Obj {
      instructions::SeenObject seen;
      double best = -1;
    };
    std::map<std::string, Obj> by_phrase;
    instructions::SeenObject target_seen;
    double target_px = 0;
    for (const auto& [id, a] : acc) {
      const std::string phrase = PhraseOf(id);
      if (phrase.empty() || a.pixels / total < options_.min_area_fraction)
        continue;
      const double x = (a.sum_x / a.pixels + 0.5) / ids.cols * 2.0 - 1.0;
      double w = options_.fixture_weight;
      bool is_target = false;
      if (id >= kClutterIdBase && id < kFloorId) {
        w = scene_.clutter[id - kClutterIdBase].type ==
                    scenes::ClutterType::kWallSection
                ? options_.wall_section_weight
                : options_.clutter_weight;
      } else if (id < kFixtureIdBase) {
        w = options_.product_weight;
        const scenes::Sku* sku =
            catalogue_.Find(scene_.placements[id - 1].sku_id);
        is_target = sku && sku->name == target;
      }
      if (is_target) {
        if (a.pixels > target_px) {
          target_px = a.pixels;
          target_seen = {target, x, a.pixels / total, true};
        }
        continue;
      }
      const double sal = a.pixels / total * w * (1.0 - 0.5 * std::abs(x));
      Obj& o = by_phrase[phrase];
      o.seen.phrase = phrase;
      o.seen.salience += sal;
      if (sal > o.best) {
        o.best = sal;
        o.seen.image_x = x;
      }
    }
    std::vector<instructions::SeenObject> list;
    for (auto& [p, o] : by_phrase) list.push_back(o.seen);
    std::stable_sort(
        list.begin(), list.end(), [](const auto& a, const auto& b) {
          return a.salience > b.salience;
        });
    if (static_cast<int>(list.size()) > options_.max_objects)
      list.resize(options_.max_objects);
    if (target_px > 0) list.insert(list.begin(), target_seen);
    out.push_back(std::move(list));
  }
  return out;
}

}  // namespace gist::generators
