#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <thread>

#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

capture::Intrinsics DepthK() {
  capture::Intrinsics K;
  K.width = capture::kDepthWidth;
  K.height = capture::kDepthHeight;
  K.fx = K.fy = 190.0;
  K.cx = 128.0;
  K.cy = 96.0;
  return K;
}

// Camera at the origin looking along world −z with OpenCV axes.
Isometry3d LookDownMinusZ() {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Vector3d(1, -1, -1).asDiagonal();
  return T;
}

void AddQuad(SceneMesh& m, const std::array<Vector3d, 4>& c, uint32_t id) {
  const int base = static_cast<int>(m.vertices.size());
  const Vector3f n =
      (c[1] - c[0]).cross(c[2] - c[0]).normalized().cast<float>();
  for (const Vector3d& p : c) {
    m.vertices.push_back(p.cast<float>());
    m.normals.push_back(n);
    m.uvs.push_back(Eigen::Vector2f::Zero());
  }
  for (const Eigen::Vector3i& t : {Eigen::Vector3i(base, base + 1, base + 2),
                                   Eigen::Vector3i(base, base + 2, base + 3)}) {
    m.triangles.push_back(t);
    m.triangle_instance.push_back(id);
    m.triangle_material.push_back(0);
  }
  if (m.materials.empty()) m.materials.push_back({});
}

std::unique_ptr<DepthRenderer> MakeRenderer(const SceneMesh& mesh,
                                            const LidarOptions& o = {}) {
  auto r = DepthRenderer::Create(mesh, o);
  GIST_CHECK(r.has_value(), r.has_value() ? "" : r.error().message);
  return *std::move(r);
}

TEST(DepthRenderer, WallAtTwoMetresGivesTwoMetresEverywhere) {
  SceneMesh mesh;
  AddQuad(mesh,
          {Vector3d(-10, -10, -2),
           Vector3d(10, -10, -2),
           Vector3d(10, 10, -2),
           Vector3d(-10, 10, -2)},
          kWallId);
  auto r = MakeRenderer(mesh);
  cv::Mat depth;
  r->RenderRaw(LookDownMinusZ(), DepthK(), &depth);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(depth.rows, 192);
  ASSERT_EQ(depth.cols, 256);
  double lo, hi;
  cv::minMaxLoc(depth, &lo, &hi);
  EXPECT_NEAR(lo, 2.0, 1e-4);
  EXPECT_NEAR(hi, 2.0, 1e-4);
}

TEST(DepthRenderer, TiltedPlaneMatchesAnalyticDepthPerPixel) {
  // Plane z_c = 2 + 0.5 x_c in camera coordinates; world = (x, −y, −z).
  SceneMesh mesh;
  auto world = [](double x, double y) {
    return Vector3d(x, -y, -(2 + 0.5 * x));
  };
  AddQuad(mesh, {world(-3, -3), world(3, -3), world(3, 3), world(-3, 3)}, 7);
  auto r = MakeRenderer(mesh);
  const capture::Intrinsics K = DepthK();
  cv::Mat depth;
  r->RenderRaw(LookDownMinusZ(), K, &depth);
  // Tolerance: float ray casting, 1e-4 m relative.
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const double a = (u + 0.5 - K.cx) / K.fx;
      const double expected = 2.0 / (1.0 - 0.5 * a);
      ASSERT_NEAR(depth.at<float>(v, u), expected, 1e-4 * expected)
          << "pixel " << u << "," << v;
    }
  }
}

TEST(DepthRenderer, MissIsZero) {
  SceneMesh mesh;
  AddQuad(mesh,
          {Vector3d(-1, -1, 2),
           Vector3d(1, -1, 2),
           Vector3d(1, 1, 2),
           Vector3d(-1, 1, 2)},
          kWallId);  // behind the camera
  auto r = MakeRenderer(mesh);
  cv::Mat depth, depth_mm, conf;
  r->RenderRaw(LookDownMinusZ(), DepthK(), &depth);
  EXPECT_EQ(cv::countNonZero(depth), 0);
  r->Render(LookDownMinusZ(), DepthK(), 1, &depth_mm, &conf);
  EXPECT_EQ(cv::countNonZero(depth_mm), 0);
  EXPECT_EQ(cv::countNonZero(conf), 0);
}

TEST(DepthRenderer, RejectsOutOfRangeIndices) {
  SceneMesh mesh;
  AddQuad(mesh,
          {Vector3d(-1, -1, -2),
           Vector3d(1, -1, -2),
           Vector3d(1, 1, -2),
           Vector3d(-1, 1, -2)},
          kWallId);
  mesh.triangles[1][2] = 99;
  auto r = DepthRenderer::Create(mesh, {});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("triangle 1"), std::string::npos);
}

// ---------------------------------------------------------------------------
// ci-small, through the whole chain: scene → mesh → BVH → LiDAR image →
// unprojection with K and the pose → back onto the mesh.

struct Store {
  GeneratedStore store;
  SceneMesh mesh;
};

const Store& Small() {
  static const Store s = [] {
    auto spec = LoadStoreSpec("ci-small");
    GIST_CHECK(spec.has_value(), "preset");
    auto g = GenerateStore(*spec, 1);
    GIST_CHECK(g.has_value(), g.has_value() ? "" : g.error().message);
    auto m = BuildSceneMesh(g->scene, g->catalogue, AssetLibrary());
    GIST_CHECK(m.has_value(), m.has_value() ? "" : m.error().message);
    return Store{*std::move(g), *std::move(m)};
  }();
  return s;
}

// Camera at plan point p, 1.35 m high, looking horizontally along plan yaw.
Isometry3d CameraAt(const Vector2d& p, double yaw) {
  const Vector3d z_c = WorldFromPlan(std::cos(yaw), std::sin(yaw), 0);
  const Vector3d y_c(0, -1, 0);
  const Vector3d x_c = y_c.cross(z_c);
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x_c;
  T.linear().col(1) = y_c;
  T.linear().col(2) = z_c;
  T.translation() = WorldFromPlan(p.x(), p.y(), 1.35);
  return T;
}

// The entrance pose, and a view from the entrance aisle towards the shelving
// on its left (a shelf-facing view).
Isometry3d EntranceView() {
  const auto& e = Small().store.scene.entrance;
  return CameraAt(e.p_m, e.yaw_rad);
}
Isometry3d ShelfView() {
  const auto& e = Small().store.scene.entrance;
  const Vector2d fwd(std::cos(e.yaw_rad), std::sin(e.yaw_rad));
  const Vector2d p = e.p_m + 2.5 * fwd;
  // Face whichever side has the nearer fixture face.
  double best = 1e9, yaw = e.yaw_rad + M_PI / 2;
  for (double side : {M_PI / 2, -M_PI / 2}) {
    const double a = e.yaw_rad + side;
    const Vector2d d(std::cos(a), std::sin(a));
    for (const auto& f : Small().store.scene.fixtures) {
      for (const auto& face : f.faces) {
        if (face.normal.dot(d) > -0.9) continue;  // must face the camera
        const double dist = (face.a - p).dot(d);
        const Vector2d q = p + dist * d;
        const Vector2d ab = face.b - face.a;
        const double t = (q - face.a).dot(ab) / ab.squaredNorm();
        if (dist > 0.2 && dist < best && t > 0.1 && t < 0.9) {
          best = dist;
          yaw = a;
        }
      }
    }
  }
  return CameraAt(p, yaw);
}

// Point–triangle distance (Ericson, Real-Time Collision Detection §5.1.5).
double PointTriangleDistance(const Vector3d& p,
                             const Vector3d& a,
                             const Vector3d& b,
                             const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    return (p - (a + d1 / (d1 - d3) * ab)).norm();
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    return (p - (a + d2 / (d2 - d6) * ac)).norm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  }
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Distance from a point to the mesh, exact for distances below `reach_m`,
// over a uniform grid of triangle bounding boxes grown by `reach_m`.
class MeshDistance {
 public:
  MeshDistance(const SceneMesh& mesh, double cell_m, double reach_m)
      : mesh_(mesh), cell_m_(cell_m) {
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      Vector3d lo = Vector3d::Constant(1e9), hi = Vector3d::Constant(-1e9);
      for (int k = 0; k < 3; ++k) {
        const Vector3d v = mesh.vertices[mesh.triangles[i][k]].cast<double>();
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      const Eigen::Vector3i a = Cell(lo.array() - reach_m),
                            b = Cell(hi.array() + reach_m);
      for (int x = a.x(); x <= b.x(); ++x)
        for (int y = a.y(); y <= b.y(); ++y)
          for (int z = a.z(); z <= b.z(); ++z)
            cells_[Key{x, y, z}].push_back(i);
    }
  }
  double operator()(const Vector3d& p) const {
    auto it = cells_.find(ToKey(Cell(p)));
    double best = 1e9;
    if (it == cells_.end()) return best;
    for (size_t i : it->second) {
      const auto& t = mesh_.triangles[i];
      best =
          std::min(best,
                   PointTriangleDistance(p,
                                         mesh_.vertices[t[0]].cast<double>(),
                                         mesh_.vertices[t[1]].cast<double>(),
                                         mesh_.vertices[t[2]].cast<double>()));
    }
    return best;
  }

 private:
  using Key = std::array<int, 3>;
  Eigen::Vector3i Cell(const Vector3d& p) const {
    return (p / cell_m_).array().floor().cast<int>();
  }
  static Key ToKey(const Eigen::Vector3i& c) { return {c.x(), c.y(), c.z()}; }
  const SceneMesh& mesh_;
  double cell_m_;
  std::map<Key, std::vector<size_t>> cells_;
};

TEST(DepthRenderer, UnprojectedDepthLiesOnTheMesh) {
  const LidarOptions o;
  auto r = MakeRenderer(Small().mesh, o);
  const capture::Intrinsics K = DepthK();
  const MeshDistance distance(Small().mesh, 0.25, 0.1);
  for (const auto& [name, pose] : {std::pair{"entrance", EntranceView()},
                                   std::pair{"shelf", ShelfView()}}) {
    cv::Mat depth_mm, conf;
    r->Render(pose, K, 42, &depth_mm, &conf);
    int valid = 0, on_surface = 0;
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const uint16_t mm = depth_mm.at<uint16_t>(v, u);
        if (mm == 0) continue;
        ++valid;
        const double z = mm / 1000.0;
        const Vector3d p_camera(
            (u + 0.5 - K.cx) / K.fx * z, (v + 0.5 - K.cy) / K.fy * z, z);
        const double range = p_camera.norm();
        // 4 sd of the range noise, + 1 mm (rounding to mm, float geometry).
        const double tol = 4 * (o.noise_base_m + o.noise_per_m * range) + 1e-3;
        if (distance(pose * p_camera) <= tol) ++on_surface;
      }
    }
    const double n = K.width * K.height;
    SCOPED_TRACE(name);
    EXPECT_GT(valid, 0.3 * n);
    // Gaussian noise beyond 4 sd: ~6e-5 of pixels; allow 1e-3.
    EXPECT_GE(on_surface, 0.999 * valid) << on_surface << " of " << valid;
    if (std::string(name) == "shelf") {
      EXPECT_GE(valid, 0.9 * n) << valid << " of " << n << " valid";
    }
  }
}

TEST(DepthRenderer, ConfidenceIsZeroOneTwoAndZeroAtEdges) {
  auto r = MakeRenderer(Small().mesh);
  cv::Mat depth_mm, conf;
  r->Render(ShelfView(), DepthK(), 3, &depth_mm, &conf);
  ASSERT_EQ(depth_mm.type(), CV_16UC1);
  ASSERT_EQ(conf.type(), CV_8UC1);
  std::map<int, int> counts;
  int kept_edges = 0;
  for (int v = 0; v < conf.rows; ++v) {
    for (int u = 0; u < conf.cols; ++u) {
      const int c = conf.at<uint8_t>(v, u);
      ++counts[c];
      ASSERT_LE(c, 2);
      if (depth_mm.at<uint16_t>(v, u) == 0) {
        ASSERT_EQ(c, 0) << "dropped pixel with confidence";
      } else if (c == 0) {
        ++kept_edges;
      }
    }
  }
  EXPECT_GT(counts[2], 0);
  // Shelf fronts, product tops and the back panels make depth edges that are
  // kept (at half the rate) with confidence 0.
  EXPECT_GT(kept_edges, 50);
}

TEST(DepthRenderer, SameSeedSameImageOtherSeedOtherNoise) {
  auto r = MakeRenderer(Small().mesh);
  cv::Mat d1, c1, d2, c2, d3, c3;
  r->Render(ShelfView(), DepthK(), 7, &d1, &c1);
  r->Render(ShelfView(), DepthK(), 7, &d2, &c2);
  r->Render(ShelfView(), DepthK(), 8, &d3, &c3);
  EXPECT_EQ(cv::norm(d1, d2, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(c1, c2, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(d1 != d3), 1000);
}

TEST(DepthRenderer, RowStripsEqualAFullRender) {
  auto r = MakeRenderer(Small().mesh);
  const capture::Intrinsics K = DepthK();
  cv::Mat full_d, full_c;
  r->Render(ShelfView(), K, 11, &full_d, &full_c);
  for (int split : {1, 37, 96, 191}) {
    cv::Mat d, c;
    r->RenderRows(ShelfView(), K, 11, split, K.height, &d, &c);
    r->RenderRows(ShelfView(), K, 11, 0, split, &d, &c);
    EXPECT_EQ(cv::norm(d, full_d, cv::NORM_INF), 0.0) << "split " << split;
    EXPECT_EQ(cv::norm(c, full_c, cv::NORM_INF), 0.0) << "split " << split;
  }
}

TEST(DepthRenderer, ConcurrentRendersAgree) {
  auto r = MakeRenderer(Small().mesh);
  cv::Mat expected_d, expected_c;
  r->Render(EntranceView(), DepthK(), 5, &expected_d, &expected_c);
  std::vector<cv::Mat> d(4), c(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back(
        [&, i] { r->Render(EntranceView(), DepthK(), 5, &d[i], &c[i]); });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(cv::norm(d[i], expected_d, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(c[i], expected_c, cv::NORM_INF), 0.0);
  }
}

TEST(DepthRenderer, MaxRangeIsRespected) {
  LidarOptions o;
  o.max_range_m = 2.0;
  o.medium_range_m = 1.5;
  o.low_range_m = 2.0;
  auto r = MakeRenderer(Small().mesh, o);
  const capture::Intrinsics K = DepthK();
  cv::Mat raw, depth_mm, conf;
  r->RenderRaw(EntranceView(), K, &raw);
  r->Render(EntranceView(), K, 1, &depth_mm, &conf);
  int far_raw = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const double x = (u + 0.5 - K.cx) / K.fx, y = (v + 0.5 - K.cy) / K.fy;
      const double ray = std::sqrt(x * x + y * y + 1);  // range / z
      const double true_range = raw.at<float>(v, u) * ray;
      if (true_range > 2.0 + 1e-4) {
        ++far_raw;
        EXPECT_EQ(depth_mm.at<uint16_t>(v, u), 0) << u << "," << v;
      }
      // Within range: noisy, but never past the limit by more than 4 sd.
      const double range = depth_mm.at<uint16_t>(v, u) / 1000.0 * ray;
      EXPECT_LE(range, 2.0 + 4 * (0.002 + 0.004 * 2.0) + 1e-3);
    }
  }
  EXPECT_GT(far_raw, 1000);  // the entrance view looks down a long aisle
}

TEST(DepthRenderer, RawDepthAgreesWithTheLidarModelWithoutNoise) {
  LidarOptions o;
  o.noise_base_m = 0;
  o.noise_per_m = 0;
  auto r = MakeRenderer(Small().mesh, o);
  cv::Mat raw, depth_mm, conf;
  r->RenderRaw(ShelfView(), DepthK(), &raw);
  r->Render(ShelfView(), DepthK(), 1, &depth_mm, &conf);
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      const uint16_t mm = depth_mm.at<uint16_t>(v, u);
      if (mm == 0) continue;
      ASSERT_NEAR(mm, std::round(raw.at<float>(v, u) * 1000), 1.0);
    }
  }
}

// ---------------------------------------------------------------------------
// Options.

TEST(LidarOptions, DefaultsValidate) { EXPECT_TRUE(LidarOptions().Validate()); }

TEST(LidarOptions, ValidateNamesTheField) {
  LidarOptions o;
  o.max_range_m = -1;
  auto s = o.Validate();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("max_range_m = -1"), std::string::npos)
      << s.error().message;
  o = {};
  o.edge_dropout = 1.5;
  ASSERT_FALSE(o.Validate());
  EXPECT_NE(o.Validate().error().message.find("edge_dropout"),
            std::string::npos);
  o = {};
  o.low_range_m = 2.0;  // below medium_range_m
  ASSERT_FALSE(o.Validate());
  EXPECT_NE(o.Validate().error().message.find("low_range_m"),
            std::string::npos);
  o = {};
  o.max_range_m = 25;
  EXPECT_FALSE(o.Validate());
}

TEST(LidarOptions, JsonRoundTrip) {
  LidarOptions o;
  o.max_range_m = 4.8;
  o.noise_per_m = 0.01;
  o.edge_dropout = 0.25;
  auto back = LidarOptionsFromJson(ToJson(o), "lidar");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto defaults = LidarOptionsFromJson(ToJson(LidarOptions()), "lidar");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(LidarOptions()));
  auto empty = LidarOptionsFromJson(nlohmann::json::object(), "lidar");
  ASSERT_TRUE(empty.has_value());
  EXPECT_EQ(ToJson(*empty), ToJson(LidarOptions()));
}

TEST(LidarOptions, UnknownKeyIsRejected) {
  nlohmann::json j = ToJson(LidarOptions());
  j["max_rnage_m"] = 3.0;
  auto o = LidarOptionsFromJson(j, "lidar");
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.error().message.find("max_rnage_m"), std::string::npos)
      << o.error().message;
}

TEST(LidarOptions, InvalidJsonValueIsRejected) {
  nlohmann::json j = ToJson(LidarOptions());
  j["edge_dropout"] = "half";
  EXPECT_FALSE(LidarOptionsFromJson(j, "lidar").has_value());
  j = ToJson(LidarOptions());
  j["max_range_m"] = 0.0;
  auto o = LidarOptionsFromJson(j, "lidar");
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.error().message.find("max_range_m"), std::string::npos);
}

TEST(DepthRenderer, CreateRejectsInvalidOptions) {
  LidarOptions o;
  o.noise_base_m = -1;
  auto r = DepthRenderer::Create(SceneMesh(), o);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("noise_base_m"), std::string::npos);
}

}  // namespace
}  // namespace gist::generators
