#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/io/bounded_read.h"
#include "simulated_sensors_internal.h"

namespace gist::generators {
namespace internal {
namespace fs = std::filesystem;

Result<std::unique_ptr<SensorGroundTruth>> LoadSensorGroundTruth(
    const fs::path& capture_dir) {
  auto truth = std::make_unique<SensorGroundTruth>();
  truth->capture_dir = capture_dir;
  const fs::path gt = capture_dir / "ground_truth";
  const fs::path instances_path = gt / "instances.json";
  for (const fs::path& p :
       {instances_path, gt / "scene.json", gt / "catalogue.json"}) {
    if (!fs::exists(p)) {
      return NotFound(p.string() +
                      ": missing (the simulated sensors need a rendered "
                      "capture's ground truth)");
    }
  }
  GIST_ASSIGN_OR_RETURN(truth->scene, scenes::ReadScene(gt / "scene.json"));
  GIST_ASSIGN_OR_RETURN(truth->catalogue,
                        scenes::ReadCatalogue(gt / "catalogue.json"));
  GIST_ASSIGN_OR_RETURN(const nlohmann::json j,
                        ReadJsonFile(instances_path.string()));
  const std::string source = instances_path.string();
  JsonReader r(j, source);
  int version = 0;
  std::string folder = "instances";
  nlohmann::json table;
  r.Required("format_version", version);
  r.Optional("image_folder", folder);
  r.Required("instances", table);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (version != 1)
    return ParseError(source + ": format_version = " + std::to_string(version) +
                      ": must be 1");
  if (!table.is_array())
    return ParseError(source + ": instances: must be an array");
  truth->image_folder = gt / folder;
  truth->instances.resize(table.size());
  std::vector<bool> seen(table.size(), false);
  for (size_t i = 0; i < table.size(); ++i) {
    JsonReader e(table[i], StrFormat("%s: instances[%zu]", source.c_str(), i));
    int index = -1, placement = -1;
    uint64_t instance_id = 0;
    bool transient = false;
    std::string kind, sku_id, fixture_id, clutter_id;
    e.Required("index", index);
    e.Required("instance_id", instance_id);
    e.Required("kind", kind);
    e.Optional("placement", placement);
    e.Optional("sku_id", sku_id);
    e.Optional("fixture_id", fixture_id);
    e.Optional("clutter_id", clutter_id);
    e.Optional("transient", transient);
    if (index < 0 || static_cast<size_t>(index) >= table.size() ||
        seen[static_cast<size_t>(index)]) {
      e.Fail("index", "must be a distinct index in [0, number of instances)");
    }
    GIST_RETURN_IF_ERROR(e.Finish());
    seen[static_cast<size_t>(index)] = true;
    InstanceInfo& info = truth->instances[static_cast<size_t>(index)];
    static const std::array<std::pair<const char*, InstanceKind>, 7> kinds = {
        {{"none", InstanceKind::kNone},
         {"product", InstanceKind::kProduct},
         {"fixture", InstanceKind::kFixture},
         {"clutter", InstanceKind::kClutter},
         {"floor", InstanceKind::kFloor},
         {"wall", InstanceKind::kWall},
         {"ceiling", InstanceKind::kCeiling}}};
    auto k = std::find_if(kinds.begin(), kinds.end(), [&](const auto& x) {
      return kind == x.first;
    });
    if (k == kinds.end()) {
      return ParseError(StrFormat("%s: instances[%zu].kind = \"%s\": unknown",
                                  source.c_str(),
                                  i,
                                  kind.c_str()));
    }
    info.kind = k->second;
    if (info.kind != InstanceKind::kProduct) continue;
    const auto& placements = truth->scene.placements;
    if (placement < 0 || static_cast<size_t>(placement) >= placements.size()) {
      return ParseError(StrFormat(
          "%s: instances[%zu].placement = %d: not a placement of scene.json",
          source.c_str(),
          i,
          placement));
    }
    const scenes::Placement& p = placements[static_cast<size_t>(placement)];
    info.placement = placement;
    info.sku = truth->catalogue.Find(p.sku_id);
    if (info.sku == nullptr) {
      return ParseError(
          StrFormat("%s: placement %d: SKU '%s' is not in "
                    "catalogue.json",
                    source.c_str(),
                    placement,
                    p.sku_id.c_str()));
    }
    const scenes::Fixture* f = truth->scene.FindFixture(p.fixture_id);
    info.loose_produce =
        info.sku->packaging == scenes::Packaging::kLoose ||
        (f != nullptr && (f->type == scenes::FixtureType::kProduceTable ||
                          f->type == scenes::FixtureType::kProduceBin));
  }
  return truth;
}

Result<cv::Mat> LoadInstanceImage(const SensorGroundTruth& truth, int frame) {
  const fs::path path = truth.image_folder / (capture::FrameId(frame) + ".png");
  if (frame < 0 || !fs::exists(path))
    return NotFound(path.string() + ": no instance image for frame " +
                    std::to_string(frame));
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty() || image.type() != CV_16UC1)
    return ParseError(path.string() + ": not a uint16 single-channel PNG");
  const size_t n = truth.instances.size();
  for (int v = 0; v < image.rows; ++v) {
    const uint16_t* row = image.ptr<uint16_t>(v);
    for (int u = 0; u < image.cols; ++u) {
      if (row[u] >= n) {
        return ParseError(
            StrFormat("%s: pixel (%d, %d) = %d: not an index of instances.json",
                      path.string().c_str(),
                      u,
                      v,
                      row[u]));
      }
    }
  }
  return image;
}

double LaplacianVarianceOf(const cv::Mat& bgr) {
  if (bgr.empty()) return 0;
  cv::Mat grey, lap;
  if (bgr.channels() == 3) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = bgr;
  }
  cv::Laplacian(grey, lap, CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(lap, mean, sd);
  return sd[0] * sd[0];
}

}  // namespace internal

namespace {
namespace fs = std::filesystem;
using internal::InstanceKind;
using Options = SimulatedDetectorOptions;

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double Logit(double p) {
  p = std::clamp(p, 1e-9, 1 - 1e-9);
  return std::log(p / (1 - p));
}

// Knuth's method; fine for the small means used here (<= 100).
int Poisson(Rng& rng, double mean) {
  if (mean <= 0) return 0;
  const double limit = std::exp(-mean);
  int k = 0;
  for (double prod = rng.Uniform(); prod > limit; prod *= rng.Uniform()) ++k;
  return k;
}

Result<std::vector<Eigen::Isometry3d>> ReadPoses(const fs::path& path) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, uint64_t{1} << 30, "a pose table"));
  std::istringstream in(text);
  std::string line;
  std::vector<Eigen::Isometry3d> poses;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 || line.find_first_not_of(" \r\t") == std::string::npos)
      continue;  // header
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        v.push_back(NAN);
      }
    }
    if (v.size() != 9 || !std::all_of(v.begin(), v.end(), [](double x) {
          return std::isfinite(x);
        })) {
      return ParseError(
          StrFormat("%s:%d: expected 9 numbers "
                    "(timestamp, frame, x, y, z, qx, qy, qz, qw)",
                    path.string().c_str(),
                    line_no));
    }
    if (static_cast<size_t>(v[1]) != poses.size()) {
      return ParseError(StrFormat("%s:%d: frame %g out of order",
                                  path.string().c_str(),
                                  line_no,
                                  v[1]));
    }
    Eigen::Quaterniond q(v[8], v[5], v[6], v[7]);
    if (q.norm() < 1e-6)
      return ParseError(
          StrFormat("%s:%d: zero quaternion", path.string().c_str(), line_no));
    Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
    world_T_camera.linear() = q.normalized().toRotationMatrix();
    world_T_camera.translation() = Eigen::Vector3d(v[2], v[3], v[4]);
    poses.push_back(world_T_camera);
  }
  if (poses.empty()) return ParseError(path.string() + ": no poses");
  return poses;
}

Result<Eigen::Matrix3d> ReadCameraMatrix(const fs::path& path) {
  GIST_ASSIGN_OR_RETURN(const std::string text,
                        io::ReadFileBounded(path, 1 << 20, "a camera matrix"));
  std::istringstream in(text);
  Eigen::Matrix3d k;
  std::string line;
  for (int r = 0; r < 3; ++r) {
    if (!std::getline(in, line))
      return ParseError(path.string() + ": expected 3 rows");
    std::stringstream ss(line);
    std::string cell;
    for (int c = 0; c < 3; ++c) {
      if (!std::getline(ss, cell, ','))
        return ParseError(StrFormat(
            "%s:%d: expected 3 numbers", path.string().c_str(), r + 1));
      try {
        k(r, c) = std::stod(cell);
      } catch (const std::exception&) {
        return ParseError(StrFormat("%s:%d: not a number: '%s'",
                                    path.string().c_str(),
                                    r + 1,
                                    cell.c_str()));
      }
    }
  }
  if (!(k(0, 0) > 0 && k(1, 1) > 0))
    return ParseError(path.string() + ": focal lengths must be > 0");
  return k;
}

double PolygonArea(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return std::abs(a) / 2;
}

// Sutherland–Hodgman against the half-plane n·p >= c.
std::vector<Eigen::Vector2d> ClipHalfPlane(
    const std::vector<Eigen::Vector2d>& poly,
    const Eigen::Vector2d& n,
    double c) {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    const double da = n.dot(a) - c, db = n.dot(b) - c;
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

// Projected area of the placement's front rectangle: {total, in frame}, in
// pixels; {0, 0} when it lies behind the camera.
std::pair<double, double> FrontArea(const scenes::Scene& scene,
                                    const scenes::Placement& p,
                                    double height_m,
                                    const Eigen::Isometry3d& world_T_camera,
                                    const Eigen::Matrix3d& k,
                                    int width,
                                    int height) {
  const scenes::Fixture* f = scene.FindFixture(p.fixture_id);
  if (f == nullptr || p.face < 0 ||
      static_cast<size_t>(p.face) >= f->faces.size())
    return {0, 0};
  const scenes::ShelfFace& face = f->faces[static_cast<size_t>(p.face)];
  Eigen::Vector2d t = face.b - face.a;
  if (t.norm() < 1e-9) return {0, 0};
  t.normalize();
  const Eigen::Vector2d c = p.position_m.head<2>();
  const double z = p.position_m.z();
  const std::array<Eigen::Vector3d, 4> corners_plan = {
      Eigen::Vector3d((c - t * p.width_m / 2).x(),
                      (c - t * p.width_m / 2).y(),
                      z - height_m / 2),
      Eigen::Vector3d((c + t * p.width_m / 2).x(),
                      (c + t * p.width_m / 2).y(),
                      z - height_m / 2),
      Eigen::Vector3d((c + t * p.width_m / 2).x(),
                      (c + t * p.width_m / 2).y(),
                      z + height_m / 2),
      Eigen::Vector3d((c - t * p.width_m / 2).x(),
                      (c - t * p.width_m / 2).y(),
                      z + height_m / 2)};
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  std::vector<Eigen::Vector3d> cam;
  for (const auto& q : corners_plan) {
    const Eigen::Vector3d p_world(q.x(), q.z(), -q.y());
    cam.push_back(camera_T_world * p_world);
  }
  // Clip against the near plane z >= near in camera space.
  constexpr double kNear = 0.05;
  std::vector<Eigen::Vector3d> clipped;
  for (size_t i = 0; i < cam.size(); ++i) {
    const Eigen::Vector3d& a = cam[i];
    const Eigen::Vector3d& b = cam[(i + 1) % cam.size()];
    if (a.z() >= kNear) clipped.push_back(a);
    if ((a.z() >= kNear) != (b.z() >= kNear))
      clipped.push_back(a + (b - a) * ((kNear - a.z()) / (b.z() - a.z())));
  }
  if (clipped.size() < 3) return {0, 0};
  std::vector<Eigen::Vector2d> poly;
  for (const auto& q : clipped) {
    poly.emplace_back(k(0, 0) * q.x() / q.z() + k(0, 2),
                      k(1, 1) * q.y() / q.z() + k(1, 2));
  }
  const double total = PolygonArea(poly);
  poly = ClipHalfPlane(poly, {1, 0}, 0);
  poly = ClipHalfPlane(poly, {-1, 0}, -width);
  poly = ClipHalfPlane(poly, {0, 1}, 0);
  poly = ClipHalfPlane(poly, {0, -1}, -height);
  const double inside = poly.size() >= 3 ? PolygonArea(poly) : 0;
  return {total, inside};
}

struct Extent {
  int count = 0;
  int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;
};

class SimulatedDetector final : public semantic::Detector {
 public:
  SimulatedDetector(std::unique_ptr<internal::SensorGroundTruth> truth,
                    std::vector<Eigen::Isometry3d> poses,
                    Eigen::Matrix3d k,
                    Options options,
                    uint64_t seed)
      : truth_(std::move(truth)),
        poses_(std::move(poses)),
        k_(k),
        options_(options),
        seed_(seed) {}

  std::string name() const override { return "simulated"; }

  Result<std::vector<semantic::Detection>> Detect(
      int frame_index, const cv::Mat& bgr) const override {
    if (frame_index < 0 || static_cast<size_t>(frame_index) >= poses_.size()) {
      return InvalidArgument(
          StrFormat("simulated detector: frame %d: the capture has %zu frames",
                    frame_index,
                    poses_.size()));
    }
    GIST_ASSIGN_OR_RETURN(const cv::Mat ids,
                          internal::LoadInstanceImage(*truth_, frame_index));
    if (bgr.type() != CV_8UC3 || bgr.size() != ids.size()) {
      return InvalidArgument(StrFormat(
          "simulated detector: frame %d: bgr must be CV_8UC3 %dx%d (got type "
          "%d, %dx%d)",
          frame_index,
          ids.cols,
          ids.rows,
          bgr.type(),
          bgr.cols,
          bgr.rows));
    }
    std::vector<Extent> extents(truth_->instances.size());
    for (int v = 0; v < ids.rows; ++v) {
      const uint16_t* row = ids.ptr<uint16_t>(v);
      for (int u = 0; u < ids.cols; ++u) {
        Extent& e = extents[row[u]];
        ++e.count;
        e.u0 = std::min(e.u0, u);
        e.u1 = std::max(e.u1, u);
        e.v0 = std::min(e.v0, v);
        e.v1 = std::max(e.v1, v);
      }
    }
    const Rng frame_rng = Rng(seed_).Fork(static_cast<uint64_t>(frame_index));
    const cv::Rect2d image_rect(0, 0, ids.cols, ids.rows);
    std::vector<semantic::Detection> out;
    for (size_t i = 0; i < extents.size(); ++i) {
      const Extent& e = extents[i];
      const internal::InstanceInfo& info = truth_->instances[i];
      if (e.count == 0 || info.kind != InstanceKind::kProduct) continue;
      const Options::Pass& pass =
          info.loose_produce ? options_.produce : options_.shelf;
      const scenes::Placement& placement =
          truth_->scene.placements[static_cast<size_t>(info.placement)];
      const auto [total_px, in_frame_px] =
          FrontArea(truth_->scene,
                    placement,
                    info.sku->height_m,
                    poses_[static_cast<size_t>(frame_index)],
                    k_,
                    ids.cols,
                    ids.rows);
      const double in_frame_fraction =
          total_px > 0 ? std::min(1.0, in_frame_px / total_px) : 1.0;
      const double visible_fraction =
          in_frame_px > 0 ? std::min(1.0, e.count / in_frame_px) : 1.0;
      const cv::Rect mask_box(e.u0, e.v0, e.u1 - e.u0 + 1, e.v1 - e.v0 + 1);
      const double sharpness = internal::LaplacianVarianceOf(bgr(mask_box));
      const double s =
          Sigmoid((e.count - pass.size_midpoint_px) / pass.size_scale_px);
      const double o =
          Sigmoid((visible_fraction - options_.occlusion_midpoint) /
                  options_.occlusion_scale);
      const double t =
          Sigmoid((in_frame_fraction - options_.truncation_midpoint) /
                  options_.truncation_scale);
      const double b = Sigmoid((std::log(std::max(sharpness, 1e-9)) -
                                std::log(options_.blur_midpoint)) /
                               options_.blur_log_scale);
      const double p = pass.max_strength * s * o * t * b;
      Rng rng = frame_rng.Fork(static_cast<uint64_t>(i));
      const double w = mask_box.width, h = mask_box.height;
      const double j = options_.box_jitter;
      const double x0 = mask_box.x + rng.Normal(0, j * w);
      const double x1 = mask_box.x + w + rng.Normal(0, j * w);
      const double y0 = mask_box.y + rng.Normal(0, j * h);
      const double y1 = mask_box.y + h + rng.Normal(0, j * h);
      const double score =
          Sigmoid(Logit(p) + rng.Normal(0, options_.confidence_noise_logit));
      if (score < options_.confidence_threshold) continue;
      cv::Rect2d box(std::min(x0, x1),
                     std::min(y0, y1),
                     std::abs(x1 - x0),
                     std::abs(y1 - y0));
      box &= image_rect;
      if (box.width < 1 || box.height < 1) continue;
      out.push_back({box,
                     score,
                     info.loose_produce ? semantic::DetectionPass::kProduce
                                        : semantic::DetectionPass::kShelf});
    }
    AddFalsePositives(frame_index,
                      ids,
                      extents,
                      semantic::DetectionPass::kShelf,
                      options_.shelf,
                      out);
    AddFalsePositives(frame_index,
                      ids,
                      extents,
                      semantic::DetectionPass::kProduce,
                      options_.produce,
                      out);
    return out;
  }

 private:
  void AddFalsePositives(int frame_index,
                         const cv::Mat& ids,
                         const std::vector<Extent>& extents,
                         semantic::DetectionPass pass_tag,
                         const Options::Pass& pass,
                         std::vector<semantic::Detection>& out) const {
    Rng rng = Rng(seed_)
                  .Fork("false positives")
                  .Fork(static_cast<uint64_t>(frame_index))
                  .Fork(static_cast<uint64_t>(pass_tag));
    const int n = Poisson(rng, pass.false_positives_per_frame);
    if (n == 0) return;
    std::vector<double> weights(extents.size(), 0.0);
    double total = 0;
    for (size_t i = 0; i < extents.size(); ++i) {
      const InstanceKind kind = truth_->instances[i].kind;
      if (kind == InstanceKind::kNone || kind == InstanceKind::kProduct)
        continue;
      weights[i] =
          extents[i].count * (kind == InstanceKind::kClutter
                                  ? options_.clutter_false_positive_weight
                                  : 1.0);
      total += weights[i];
    }
    if (total <= 0) return;
    const cv::Rect2d image_rect(0, 0, ids.cols, ids.rows);
    const double log_lo = std::log(options_.false_positive_min_side_px);
    const double log_hi = std::log(options_.false_positive_max_side_px);
    for (int f = 0; f < n; ++f) {
      const size_t i = rng.Weighted(weights);
      const Extent& e = extents[i];
      // A pixel of the region: rejection within its extent, else its centre.
      double u = 0.5 * (e.u0 + e.u1), v = 0.5 * (e.v0 + e.v1);
      for (int tries = 0; tries < 64; ++tries) {
        const int cu = static_cast<int>(rng.UniformInt(e.u0, e.u1));
        const int cv = static_cast<int>(rng.UniformInt(e.v0, e.v1));
        if (ids.at<uint16_t>(cv, cu) == i) {
          u = cu;
          v = cv;
          break;
        }
      }
      const double side = std::exp(rng.Uniform(log_lo, log_hi));
      const double aspect = std::exp(rng.Uniform(std::log(0.6), std::log(1.6)));
      const double w = side * std::sqrt(aspect), h = side / std::sqrt(aspect);
      const double score =
          Sigmoid(Logit(options_.false_positive_confidence) +
                  rng.Normal(0, options_.confidence_noise_logit));
      if (score < options_.confidence_threshold) continue;
      cv::Rect2d box(u - w / 2, v - h / 2, w, h);
      box &= image_rect;
      if (box.width < 1 || box.height < 1) continue;
      out.push_back({box, score, pass_tag});
    }
  }

  std::unique_ptr<internal::SensorGroundTruth> truth_;
  std::vector<Eigen::Isometry3d> poses_;
  Eigen::Matrix3d k_;
  Options options_;
  uint64_t seed_;
};

Status CheckRange(std::string_view field,
                  double v,
                  double lo,
                  double hi,
                  bool open_lo = false,
                  bool open_hi = false) {
  const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) &&
                  (open_hi ? v < hi : v <= hi);
  if (ok) return Ok();
  return InvalidArgument(
      StrFormat("SimulatedDetectorOptions::%.*s = %g: must "
                "be in %c%g, %g%c",
                static_cast<int>(field.size()),
                field.data(),
                v,
                open_lo ? '(' : '[',
                lo,
                hi,
                open_hi ? ')' : ']'));
}

Status ValidatePass(const Options::Pass& p, const std::string& name) {
  GIST_RETURN_IF_ERROR(
      CheckRange(name + ".max_strength", p.max_strength, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange(name + ".size_midpoint_px", p.size_midpoint_px, 0, 1e6));
  GIST_RETURN_IF_ERROR(
      CheckRange(name + ".size_scale_px", p.size_scale_px, 0, 1e6, true));
  GIST_RETURN_IF_ERROR(CheckRange(name + ".false_positives_per_frame",
                                  p.false_positives_per_frame,
                                  0,
                                  100));
  return Ok();
}

nlohmann::json PassToJson(const Options::Pass& p) {
  return {{"max_strength", p.max_strength},
          {"size_midpoint_px", p.size_midpoint_px},
          {"size_scale_px", p.size_scale_px},
          {"false_positives_per_frame", p.false_positives_per_frame}};
}

Status PassFromJson(const nlohmann::json& j,
                    const std::string& path,
                    Options::Pass& p) {
  JsonReader r(j, path);
  r.Optional("max_strength", p.max_strength);
  r.Optional("size_midpoint_px", p.size_midpoint_px);
  r.Optional("size_scale_px", p.size_scale_px);
  r.Optional("false_positives_per_frame", p.false_positives_per_frame);
  return r.Finish();
}

}  // namespace

Status SimulatedDetectorOptions::Validate() const {
  GIST_RETURN_IF_ERROR(ValidatePass(shelf, "shelf"));
  GIST_RETURN_IF_ERROR(ValidatePass(produce, "produce"));
  GIST_RETURN_IF_ERROR(
      CheckRange("occlusion_midpoint", occlusion_midpoint, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("occlusion_scale", occlusion_scale, 0, 1, true));
  GIST_RETURN_IF_ERROR(
      CheckRange("truncation_midpoint", truncation_midpoint, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("truncation_scale", truncation_scale, 0, 1, true));
  GIST_RETURN_IF_ERROR(
      CheckRange("blur_midpoint", blur_midpoint, 0, 1e6, true));
  GIST_RETURN_IF_ERROR(
      CheckRange("blur_log_scale", blur_log_scale, 0, 10, true));
  GIST_RETURN_IF_ERROR(CheckRange("box_jitter", box_jitter, 0, 0.5));
  GIST_RETURN_IF_ERROR(
      CheckRange("confidence_noise_logit", confidence_noise_logit, 0, 5));
  GIST_RETURN_IF_ERROR(
      CheckRange("confidence_threshold", confidence_threshold, 0, 1));
  GIST_RETURN_IF_ERROR(CheckRange("false_positive_confidence",
                                  false_positive_confidence,
                                  0,
                                  1,
                                  true,
                                  true));
  GIST_RETURN_IF_ERROR(CheckRange(
      "false_positive_min_side_px", false_positive_min_side_px, 1, 2000));
  GIST_RETURN_IF_ERROR(CheckRange("false_positive_max_side_px",
                                  false_positive_max_side_px,
                                  false_positive_min_side_px,
                                  2000));
  GIST_RETURN_IF_ERROR(CheckRange(
      "clutter_false_positive_weight", clutter_false_positive_weight, 0, 1000));
  return Ok();
}

nlohmann::json ToJson(const SimulatedDetectorOptions& o) {
  return {{"shelf", PassToJson(o.shelf)},
          {"produce", PassToJson(o.produce)},
          {"occlusion_midpoint", o.occlusion_midpoint},
          {"occlusion_scale", o.occlusion_scale},
          {"truncation_midpoint", o.truncation_midpoint},
          {"truncation_scale", o.truncation_scale},
          {"blur_midpoint", o.blur_midpoint},
          {"blur_log_scale", o.blur_log_scale},
          {"box_jitter", o.box_jitter},
          {"confidence_noise_logit", o.confidence_noise_logit},
          {"confidence_threshold", o.confidence_threshold},
          {"false_positive_confidence", o.false_positive_confidence},
          {"false_positive_min_side_px", o.false_positive_min_side_px},
          {"false_positive_max_side_px", o.false_positive_max_side_px},
          {"clutter_false_positive_weight", o.clutter_false_positive_weight}};
}

Result<SimulatedDetectorOptions> SimulatedDetectorOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  SimulatedDetectorOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("occlusion_midpoint", o.occlusion_midpoint);
  r.Optional("occlusion_scale", o.occlusion_scale);
  r.Optional("truncation_midpoint", o.truncation_midpoint);
  r.Optional("truncation_scale", o.truncation_scale);
  r.Optional("blur_midpoint", o.blur_midpoint);
  r.Optional("blur_log_scale", o.blur_log_scale);
  r.Optional("box_jitter", o.box_jitter);
  r.Optional("confidence_noise_logit", o.confidence_noise_logit);
  r.Optional("confidence_threshold", o.confidence_threshold);
  r.Optional("false_positive_confidence", o.false_positive_confidence);
  r.Optional("false_positive_min_side_px", o.false_positive_min_side_px);
  r.Optional("false_positive_max_side_px", o.false_positive_max_side_px);
  r.Optional("clutter_false_positive_weight", o.clutter_false_positive_weight);
  const nlohmann::json& shelf = r.Object("shelf");
  const nlohmann::json& produce = r.Object("produce");
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(PassFromJson(shelf, r.FieldPath("shelf"), o.shelf));
  GIST_RETURN_IF_ERROR(
      PassFromJson(produce, r.FieldPath("produce"), o.produce));
  if (auto s = o.Validate(); !s) {
    return std::unexpected(s.error().WithContext(source));
  }
  return o;
}

Result<std::unique_ptr<semantic::Detector>> MakeSimulatedDetector(
    const fs::path& capture_dir,
    const SimulatedDetectorOptions& options,
    uint64_t seed) {
  GIST_RETURN_IF_ERROR(options.Validate());
  const fs::path poses_path = capture_dir / "ground_truth" / "poses.csv";
  if (!fs::exists(poses_path))
    return NotFound(poses_path.string() +
                    ": missing (the simulated detector needs the true poses)");
  GIST_ASSIGN_OR_RETURN(auto truth,
                        internal::LoadSensorGroundTruth(capture_dir));
  GIST_ASSIGN_OR_RETURN(auto poses, ReadPoses(poses_path));
  GIST_ASSIGN_OR_RETURN(const Eigen::Matrix3d k,
                        ReadCameraMatrix(capture_dir / "camera_matrix.csv"));
  return std::make_unique<SimulatedDetector>(
      std::move(truth), std::move(poses), k, options, seed);
}

}  // namespace gist::generators
