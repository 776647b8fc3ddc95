#include "gist/generators/capture_renderer.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "gist/capture/capture.h"
#include "gist/generators/store_generator.h"
#include "gist/generators/trajectory.h"

namespace gist::generators {
namespace {
namespace fs = std::filesystem;

// One small rendered capture of ci-small, shared by the tests below.
struct Rendered {
  fs::path root, scene_dir, capture_dir;
  RenderOptions options;
  scenes::Scene scene;
};

const Rendered& Small() {
  static const Rendered r = [] {
    Rendered out;
    out.root = fs::temp_directory_path() /
               ("gist_render_test_" + std::to_string(::getpid()));
    fs::remove_all(out.root);
    out.scene_dir = out.root / "store";
    out.capture_dir = out.root / "capture";
    auto spec = LoadStoreSpec("ci-small");
    GIST_CHECK(spec.has_value(), "preset");
    auto store = GenerateStore(*spec, 2);
    GIST_CHECK(store.has_value(), "generate");
    GIST_CHECK(WriteStore(*store, out.scene_dir).has_value(), "write store");
    out.scene = store->scene;
    out.options.max_frames = 24;
    out.options.trajectory.frame_every = 30;  // spread the frames over the walk
    out.options.trajectory.target_duration_s = 0;
    auto summary =
        RenderCapture(out.scene_dir, out.capture_dir, out.options, 7);
    GIST_CHECK(summary.has_value(),
               summary.has_value() ? "" : summary.error().message);
    return out;
  }();
  return r;
}

// Distance from p (plan x, y, height z) to an axis-aligned box; 0 inside.
double BoxDistance(const Eigen::Vector3d& p,
                   const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d =
      (lo - p).cwiseMax(p - hi).cwiseMax(Eigen::Vector3d::Zero());
  return d.norm();
}

TEST(RenderCapture, WritesACaptureTheCoreReaderLoads) {
  const Rendered& r = Small();
  auto capture = capture::Capture::Open(r.capture_dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  EXPECT_EQ(capture->size(), r.options.max_frames);
  EXPECT_TRUE(capture->has_rgb());
  EXPECT_EQ(capture->rgb_intrinsics().width, 960);
  EXPECT_EQ(capture->depth_intrinsics().width, 256);
  auto depth = capture->LoadDepth(3);
  ASSERT_TRUE(depth.has_value()) << depth.error().message;
  EXPECT_EQ(depth->type(), CV_16UC1);
  auto rgb = capture->LoadRgb(3);
  ASSERT_TRUE(rgb.has_value()) << rgb.error().message;
  for (const char* f : {"ground_truth/scene.json",
                        "ground_truth/poses.csv",
                        "ground_truth/instances.json",
                        "ground_truth/instances/000003.png",
                        "ground_truth/contact_sheet.png",
                        "imu.csv"}) {
    EXPECT_TRUE(fs::exists(r.capture_dir / f)) << f;
  }
}

// The test that proves the pose and axis conventions end to end: depth from
// the capture, unprojected with the ground-truth poses, lands on the scene's
// surfaces (fixture boxes, product boxes, floor, walls) within the LiDAR noise.
TEST(RenderCapture, UnprojectedDepthLiesOnSceneSurfaces) {
  const Rendered& r = Small();
  auto capture = capture::Capture::Open(r.capture_dir);
  ASSERT_TRUE(capture.has_value());
  // True poses: ground_truth/poses.csv in the odometry format.
  std::ifstream in(r.capture_dir / "ground_truth" / "poses.csv");
  std::string line;
  std::getline(in, line);
  std::vector<Eigen::Isometry3d> truth;
  while (std::getline(in, line)) {
    for (char& c : line) c = c == ',' ? ' ' : c;
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    std::string id;
    s >> t >> id >> x >> y >> z >> qx >> qy >> qz >> qw;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    truth.push_back(T);
  }
  ASSERT_EQ(static_cast<int>(truth.size()), capture->size());

  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>
      boxes;  // plan x, y, height
  for (const auto& f : r.scene.fixtures) {
    boxes.emplace_back(Eigen::Vector3d(f.min_m.x(), f.min_m.y(), 0),
                       Eigen::Vector3d(f.max_m.x(), f.max_m.y(), f.height_m));
  }
  const Eigen::Vector2d lo = r.scene.min_m(), hi = r.scene.max_m();
  const auto& K = capture->depth_intrinsics();
  int64_t valid = 0, on_surface = 0;
  for (int i = 0; i < capture->size(); ++i) {
    auto depth = capture->LoadDepth(i);
    ASSERT_TRUE(depth.has_value());
    for (int v = 0; v < depth->rows; v += 2) {
      for (int u = 0; u < depth->cols; u += 2) {
        const uint16_t mm = depth->at<uint16_t>(v, u);
        if (mm == 0) continue;
        const double z = mm / 1000.0;
        const Eigen::Vector3d p_camera(
            (u + 0.5 - K.cx) / K.fx * z, (v + 0.5 - K.cy) / K.fy * z, z);
        const Eigen::Vector3d p_world = truth[i] * p_camera;
        const Eigen::Vector3d p(
            p_world.x(), -p_world.z(), p_world.y());  // plan x, y, height
        // Noise at this range (LidarOptions defaults: 2 mm + 4 mm/m), 4 sd,
        // plus 1 cm of geometry the boxes do not model exactly (product
        // set-back, cylinders).
        const double tol = 4 * (0.002 + 0.004 * z) + 0.01;
        double d = std::min({std::abs(p.z()),
                             std::abs(p.z() - r.scene.wall_height_m),
                             std::abs(p.x() - lo.x()),
                             std::abs(p.x() - hi.x()),
                             std::abs(p.y() - lo.y()),
                             std::abs(p.y() - hi.y())});
        for (const auto& [a, b] : boxes) d = std::min(d, BoxDistance(p, a, b));
        for (const auto& c : r.scene.clutter) {
          const double reach = 0.5 * c.size_m.norm();
          d = std::min(
              d,
              std::max(0.0, (p.head<2>() - c.center_m).norm() - reach) +
                  std::max(0.0, p.z() - c.height_m));
        }
        ++valid;
        on_surface += d <= tol;
      }
    }
  }
  ASSERT_GT(valid, 1000);
  EXPECT_GE(static_cast<double>(on_surface) / valid, 0.99)
      << on_surface << " of " << valid;
}

TEST(RenderCapture, SameSeedGivesIdenticalCapture) {
  const Rendered& r = Small();
  RenderOptions o = r.options;
  o.max_frames = 3;
  o.threads = 1;  // a different thread count must not change the output
  const fs::path a = r.root / "a";
  ASSERT_TRUE(RenderCapture(r.scene_dir, a, o, 7).has_value());
  for (const char* f : {"odometry.csv",
                        "depth/000002.png",
                        "confidence/000001.png",
                        "rgb/000002.jpg",
                        "ground_truth/instances/000002.png"}) {
    std::ifstream x(a / f, std::ios::binary),
        y(r.capture_dir / f, std::ios::binary);
    std::stringstream sx, sy;
    sx << x.rdbuf();
    sy << y.rdbuf();
    if (std::string(f) == "odometry.csv") {
      // The 24-frame capture's first three rows equal the 3-frame capture's
      // rows.
      const std::string head = sx.str();
      EXPECT_EQ(sy.str().substr(0, head.size()), head);
    } else {
      EXPECT_EQ(sx.str(), sy.str()) << f;
    }
  }
}

TEST(RenderCapture, BadInputIsAnErrorAndLeavesNothing) {
  const Rendered& r = Small();
  const fs::path out = r.root / "bad";
  auto missing = RenderCapture(r.root / "nope", out, r.options, 1);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().message.find("scene.json"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  // A corrupt scene.json names the file.
  const fs::path broken = r.root / "broken";
  fs::create_directories(broken);
  std::ofstream(broken / "scene.json") << "{\"format_version\": 1, ";
  std::ofstream(broken / "catalogue.json") << "{}";
  auto corrupt = RenderCapture(broken, out, r.options, 1);
  ASSERT_FALSE(corrupt.has_value());
  EXPECT_NE(corrupt.error().message.find("broken/scene.json"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  // An unwritable output folder.
  auto unwritable =
      RenderCapture(r.scene_dir, "/proc/gist-capture", r.options, 1);
  EXPECT_FALSE(unwritable.has_value());
}

TEST(RenderOptions, DefaultsValidateAndJsonRoundTrips) {
  const RenderOptions o;
  EXPECT_TRUE(o.Validate().has_value());
  auto back = RenderOptionsFromJson(ToJson(o), "render");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto bad = RenderOptionsFromJson({{"lidar", {{"max_rang_m", 3}}}}, "render");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("render.lidar.max_rang_m: unknown key"),
            std::string::npos);
}

}  // namespace
}  // namespace gist::generators
