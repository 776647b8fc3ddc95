#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <set>
#include <thread>
#include <vector>

#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

// ---------------------------------------------------------------------------
// Hand-built scene meshes.

uint16_t AddMaterial(SceneMesh& mesh, scenes::Rgb color, int texture = -1) {
  SceneMesh::Material m;
  m.color = color;
  m.texture = texture;
  mesh.materials.push_back(m);
  return static_cast<uint16_t>(mesh.materials.size() - 1);
}

// A quad a, b, c, d, counter-clockwise seen from the front (the side its
// normal points to): a bottom-left, b bottom-right, c top-right, d top-left as
// seen from the front. uv (0, 0) is the texture image's top-left pixel, so
// d gets uv (0, 0) and a gets (0, 1).
void AddQuad(SceneMesh& mesh,
             const Eigen::Vector3f& a,
             const Eigen::Vector3f& b,
             const Eigen::Vector3f& c,
             const Eigen::Vector3f& d,
             uint16_t material,
             uint32_t id) {
  const Eigen::Vector3f n = (b - a).cross(d - a).normalized();
  const int base = static_cast<int>(mesh.vertices.size());
  const Eigen::Vector2f uv[4] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  const Eigen::Vector3f p[4] = {a, b, c, d};
  for (int k = 0; k < 4; ++k) {
    mesh.vertices.push_back(p[k]);
    mesh.normals.push_back(n);
    mesh.uvs.push_back(uv[k]);
  }
  mesh.triangles.emplace_back(base, base + 1, base + 2);
  mesh.triangles.emplace_back(base, base + 2, base + 3);
  for (int k = 0; k < 2; ++k) {
    mesh.triangle_instance.push_back(id);
    mesh.triangle_material.push_back(material);
  }
}

// An axis-aligned box from lo to hi, faces wound outward.
void AddBox(SceneMesh& mesh,
            const Eigen::Vector3f& lo,
            const Eigen::Vector3f& hi,
            uint16_t material,
            uint32_t id) {
  const auto P = [&](int x, int y, int z) {
    return Eigen::Vector3f(
        x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
  };
  AddQuad(mesh, P(0, 0, 0), P(0, 0, 1), P(0, 1, 1), P(0, 1, 0), material, id);
  AddQuad(mesh, P(1, 0, 1), P(1, 0, 0), P(1, 1, 0), P(1, 1, 1), material, id);
  AddQuad(mesh, P(0, 0, 0), P(1, 0, 0), P(1, 0, 1), P(0, 0, 1), material, id);
  AddQuad(mesh, P(0, 1, 1), P(1, 1, 1), P(1, 1, 0), P(0, 1, 0), material, id);
  AddQuad(mesh, P(1, 0, 0), P(0, 0, 0), P(0, 1, 0), P(1, 1, 0), material, id);
  AddQuad(mesh, P(0, 0, 1), P(1, 0, 1), P(1, 1, 1), P(0, 1, 1), material, id);
}

void AddCube(SceneMesh& mesh,
             const Eigen::Vector3f& centre,
             float half,
             uint16_t material,
             uint32_t id) {
  AddBox(mesh,
         centre - Eigen::Vector3f::Constant(half),
         centre + Eigen::Vector3f::Constant(half),
         material,
         id);
}

// A small off-centre camera (cx, cy not at the image centre).
capture::Intrinsics SmallK() {
  capture::Intrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = 150.0;
  K.fy = 148.0;
  K.cx = 83.3;
  K.cy = 56.6;
  return K;
}

ColorOptions NoBlur() {
  ColorOptions o;
  o.blur_samples = 1;
  return o;
}

// An upright camera (image down = world −y) at `position`, looking along world
// +z (image right = world −x) turned by yaw about world y, then pitch about
// its own x axis (positive pitch looks up).
Eigen::Isometry3d Pose(const Eigen::Vector3d& position,
                       double yaw_rad,
                       double pitch_rad) {
  const Eigen::Matrix3d look_along_z = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()) *
                  look_along_z *
                  Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX());
  pose.translation() = position;
  return pose;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  return cv::norm(a, b, cv::NORM_INF) == 0;
}

std::unique_ptr<ColorRenderer> MakeRenderer(const SceneMesh& mesh,
                                            const capture::Intrinsics& K,
                                            const ColorOptions& options) {
  auto renderer = ColorRenderer::Create(mesh, K, options);
  EXPECT_TRUE(renderer.has_value()) << renderer.error().message;
  return renderer ? std::move(*renderer) : nullptr;
}

// A small store-like scene: floor, back wall, a few coloured boxes and a
// textured quad.
SceneMesh StoreLikeScene() {
  SceneMesh mesh;
  const uint16_t floor = AddMaterial(mesh, {210, 210, 210});
  const uint16_t wall = AddMaterial(mesh, {240, 236, 228});
  const uint16_t red = AddMaterial(mesh, {200, 40, 40});
  const uint16_t blue = AddMaterial(mesh, {40, 60, 200});
  cv::Mat label(32, 64, CV_8UC3, cv::Scalar(30, 200, 240));
  label(cv::Rect(0, 0, 32, 16)).setTo(cv::Scalar(200, 30, 30));
  mesh.textures.push_back(label);
  const uint16_t textured = AddMaterial(mesh, {255, 255, 255}, 0);
  AddQuad(
      mesh, {-5, 0, 10}, {5, 0, 10}, {5, 0, -2}, {-5, 0, -2}, floor, kFloorId);
  AddQuad(mesh, {5, 0, 8}, {-5, 0, 8}, {-5, 4, 8}, {5, 4, 8}, wall, kWallId);
  AddCube(mesh, {-1.0f, 0.5f, 4.0f}, 0.4f, red, 1);
  AddCube(mesh, {0.8f, 0.8f, 5.0f}, 0.5f, blue, 2);
  AddBox(mesh, {-0.3f, 0.0f, 2.5f}, {0.3f, 0.9f, 2.9f}, red, kFixtureIdBase);
  AddQuad(mesh,
          {-0.3f, 1.6f, 3.0f},
          {0.3f, 1.6f, 3.0f},
          {0.3f, 1.3f, 3.0f},
          {-0.3f, 1.3f, 3.0f},
          textured,
          kClutterIdBase + 7);
  return mesh;
}

Eigen::Isometry3d StoreCamera(double x_offset_m) {
  return Pose({x_offset_m, 1.4, 0.0}, 0.05, -0.15);
}

// ---------------------------------------------------------------------------
// Options.

TEST(ColorOptions, DefaultsValidate) {
  EXPECT_TRUE(ColorOptions{}.Validate().has_value());
}

TEST(ColorOptions, ValidateNamesTheField) {
  ColorOptions o;
  o.blur_samples = 0;
  auto s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message,
            "ColorOptions::blur_samples = 0: must be in [1, 64]");
  o = ColorOptions{};
  o.ambient = 1.5;
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_EQ(o.Validate().error().message,
            "ColorOptions::ambient = 1.5: must be in [0, 1]");
  o = ColorOptions{};
  o.exposure_s = -0.1;
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_EQ(o.Validate().error().message,
            "ColorOptions::exposure_s = -0.1: must be in [0, 1]");
}

TEST(ColorOptions, JsonRoundTripKeepsEveryField) {
  ColorOptions o;
  o.blur_samples = 7;
  o.exposure_s = 0.008;
  o.ambient = 0.3;
  const nlohmann::json j = ToJson(o);
  auto back = ColorOptionsFromJson(j, "color");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->blur_samples, 7);
  EXPECT_EQ(back->exposure_s, 0.008);
  EXPECT_EQ(back->ambient, 0.3);
  EXPECT_EQ(ToJson(*back), j);
  auto defaults = ColorOptionsFromJson(ToJson(ColorOptions{}), "color");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(ColorOptions{}));
}

TEST(ColorOptions, UnknownKeyIsRejectedByName) {
  auto o = ColorOptionsFromJson({{"blur_sample", 4}}, "color");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "color.blur_sample: unknown key");
}

TEST(ColorOptions, OutOfRangeJsonNamesThePath) {
  auto o = ColorOptionsFromJson({{"blur_samples", 100}}, "color");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "color.blur_samples = 100: must be in [1, 64]");
  auto t = ColorOptionsFromJson({{"ambient", "bright"}}, "color");
  ASSERT_FALSE(t.has_value());
  EXPECT_NE(t.error().message.find("color.ambient"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Misuse.

TEST(ColorRenderer, RejectsInconsistentMesh) {
  SceneMesh mesh;
  const uint16_t m = AddMaterial(mesh, {255, 255, 255});
  AddCube(mesh, {0, 0, 2}, 0.1f, m, 5);
  mesh.triangles[3] = Eigen::Vector3i(0, 1, 999);
  auto r = ColorRenderer::Create(mesh, SmallK(), NoBlur());
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("triangles[3]"), std::string::npos)
      << r.error().message;

  SceneMesh big_id;
  AddCube(big_id, {0, 0, 2}, 0.1f, AddMaterial(big_id, {1, 2, 3}), 1u << 24);
  auto r2 = ColorRenderer::Create(big_id, SmallK(), NoBlur());
  ASSERT_FALSE(r2.has_value());
  EXPECT_NE(r2.error().message.find("24 bits"), std::string::npos);

  SceneMesh bad_texture;
  AddCube(
      bad_texture, {0, 0, 2}, 0.1f, AddMaterial(bad_texture, {1, 2, 3}, 0), 1);
  bad_texture.textures.push_back(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)));
  auto r3 = ColorRenderer::Create(bad_texture, SmallK(), NoBlur());
  ASSERT_FALSE(r3.has_value());
  EXPECT_NE(r3.error().message.find("textures[0]"), std::string::npos);
}

TEST(ColorRenderer, RejectsBadIntrinsicsAndOptions) {
  SceneMesh mesh;
  capture::Intrinsics K = SmallK();
  K.width = 0;
  auto r = ColorRenderer::Create(mesh, K, NoBlur());
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("intrinsics.width = 0"), std::string::npos)
      << r.error().message;
  ColorOptions o;
  o.blur_samples = -1;
  auto r2 = ColorRenderer::Create(mesh, SmallK(), o);
  ASSERT_FALSE(r2.has_value());
  EXPECT_NE(r2.error().message.find("blur_samples"), std::string::npos);
}

TEST(ColorRenderer, EmptyMeshRendersBackground) {
  SceneMesh mesh;
  auto renderer = MakeRenderer(mesh, SmallK(), ColorOptions{});
  ASSERT_NE(renderer, nullptr);
  cv::Mat rgb, ids;
  const auto pose = Eigen::Isometry3d::Identity();
  ASSERT_TRUE(renderer->Render(pose, pose, &rgb, &ids).has_value());
  EXPECT_EQ(rgb.type(), CV_8UC3);
  EXPECT_EQ(ids.type(), CV_32SC1);
  EXPECT_EQ(cv::countNonZero(ids), 0);
}

// ---------------------------------------------------------------------------
// Geometry.

// Tiny cubes at known world points must appear (in the id image) centred on
// the pixel K projects them to. Each cube spans ~4 px, so its pixel centroid
// is within 1 px of the projected centre (perspective shift of the centroid
// is < 0.1 px at this size).
TEST(ColorRenderer, WorldPointsLandOnTheirKProjectedPixel) {
  const capture::Intrinsics K = SmallK();
  const Eigen::Isometry3d world_T_camera = Pose({0.3, 1.2, -0.5}, 0.4, -0.2);
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  SceneMesh mesh;
  const uint16_t m = AddMaterial(mesh, {255, 255, 255});
  struct Target {
    Eigen::Vector2d uv;
    uint32_t id;
  };
  std::vector<Target> targets;
  // Camera points spread over the image, including near the corners.
  const std::vector<Eigen::Vector3d> camera_points = {{0.0, 0.0, 2.0},
                                                      {-0.9, -0.6, 2.5},
                                                      {0.8, 0.55, 2.2},
                                                      {-1.2, 0.9, 3.3},
                                                      {1.3, -0.8, 3.0},
                                                      {0.1, 0.2, 7.0}};
  for (size_t i = 0; i < camera_points.size(); ++i) {
    const Eigen::Vector3d& pc = camera_points[i];
    const Eigen::Vector3d pw = world_T_camera * pc;
    const double half_m = 2.0 * pc.z() / K.fx;  // ≈ 2 px half-width
    const uint32_t id = 100 + static_cast<uint32_t>(i);
    AddCube(mesh, pw.cast<float>(), static_cast<float>(half_m), m, id);
    const Eigen::Vector3d p = camera_T_world * pw;
    targets.push_back(
        {{K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy}, id});
  }
  auto renderer = MakeRenderer(mesh, K, NoBlur());
  ASSERT_NE(renderer, nullptr);
  cv::Mat rgb, ids;
  ASSERT_TRUE(
      renderer->Render(world_T_camera, world_T_camera, &rgb, &ids).has_value());
  for (const Target& target : targets) {
    double su = 0, sv = 0;
    int n = 0;
    for (int v = 0; v < ids.rows; ++v) {
      for (int u = 0; u < ids.cols; ++u) {
        if (ids.at<int32_t>(v, u) == static_cast<int32_t>(target.id)) {
          su += u;
          sv += v;
          ++n;
        }
      }
    }
    ASSERT_GT(n, 0) << "cube " << target.id << " not visible";
    EXPECT_NEAR(su / n, target.uv.x(), 1.0) << "cube " << target.id;
    EXPECT_NEAR(sv / n, target.uv.y(), 1.0) << "cube " << target.id;
    // The colour image shows the cube there too.
    const cv::Vec3b c =
        rgb.at<cv::Vec3b>(static_cast<int>(std::lround(target.uv.y())),
                          static_cast<int>(std::lround(target.uv.x())));
    EXPECT_GT(c[0] + c[1] + c[2], 100) << "cube " << target.id;
  }
}

// A pixel-exact check of the projection: a large quad whose left edge
// projects to u = 39.5 and bottom edge to v = 20.5 (half-way between pixel
// centres) covers exactly the columns u >= 40 and rows v <= 20.
TEST(ColorRenderer, EdgesFallBetweenPixelCentres) {
  const capture::Intrinsics K = SmallK();
  // Camera at the origin looking along world −z, image down = world −y:
  // camera (x, y, z) = world (x, −y, −z).
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double z = 2.0;
  const auto X = [&](double u) { return (u - K.cx) * z / K.fx; };
  const auto Y = [&](double v) { return -(v - K.cy) * z / K.fy; };
  const float x0 = static_cast<float>(X(39.5)), x1 = static_cast<float>(X(200));
  const float y0 = static_cast<float>(Y(20.5)), y1 = static_cast<float>(Y(-50));
  const float zw = static_cast<float>(-z);
  SceneMesh mesh;
  const uint16_t m = AddMaterial(mesh, {255, 255, 255});
  AddQuad(mesh, {x0, y0, zw}, {x1, y0, zw}, {x1, y1, zw}, {x0, y1, zw}, m, 9);
  auto renderer = MakeRenderer(mesh, K, NoBlur());
  ASSERT_NE(renderer, nullptr);
  cv::Mat ids;
  ASSERT_TRUE(renderer->Render(pose, pose, nullptr, &ids).has_value());
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const int32_t expected = (u >= 40 && v <= 20) ? 9 : 0;
      ASSERT_EQ(ids.at<int32_t>(v, u), expected) << "u " << u << " v " << v;
    }
  }
}

// ---------------------------------------------------------------------------
// Instance ids.

TEST(ColorRenderer, InstanceIdsAreExact) {
  const std::vector<uint32_t> box_ids = {
      1234567, 1, kFixtureIdBase + 12345, kCeilingId, 0xFFFFFF};
  SceneMesh mesh;
  const uint16_t m = AddMaterial(mesh, {120, 130, 140});
  for (size_t i = 0; i < box_ids.size(); ++i) {
    AddCube(mesh,
            {-1.0f + 0.5f * static_cast<float>(i), 0.0f, 4.0f},
            0.2f,
            m,
            box_ids[i]);
  }
  auto renderer = MakeRenderer(mesh, SmallK(), ColorOptions{});
  ASSERT_NE(renderer, nullptr);
  // Slight rotation: edges cross pixels at all angles.
  const Eigen::Isometry3d pose = Pose({0.0, 0.1, 0.0}, 0.03, 0.05);
  cv::Mat ids;
  ASSERT_TRUE(renderer->Render(pose, pose, nullptr, &ids).has_value());
  std::set<int32_t> seen;
  for (int v = 0; v < ids.rows; ++v) {
    for (int u = 0; u < ids.cols; ++u) seen.insert(ids.at<int32_t>(v, u));
  }
  std::set<int32_t> expected = {0};
  for (uint32_t id : box_ids) expected.insert(static_cast<int32_t>(id));
  EXPECT_EQ(seen, expected);  // no blended or dithered values anywhere
  EXPECT_EQ(ids.at<int32_t>(0, 0), 0);
  EXPECT_EQ(ids.at<int32_t>(119, 159), 0);
  // The 1234567 box covers a solid block of pixels with exactly that value.
  int count = 0;
  for (int v = 0; v < ids.rows; ++v) {
    for (int u = 0; u < ids.cols; ++u)
      count += ids.at<int32_t>(v, u) == 1234567;
  }
  EXPECT_GT(count, 100);
}

// The id pass ignores blur: it is rendered at the current pose.
TEST(ColorRenderer, InstanceIdsUseTheCurrentPose) {
  SceneMesh mesh = StoreLikeScene();
  ColorOptions blur;
  blur.blur_samples = 8;
  auto blurred = MakeRenderer(mesh, SmallK(), blur);
  auto sharp = MakeRenderer(mesh, SmallK(), NoBlur());
  ASSERT_NE(blurred, nullptr);
  ASSERT_NE(sharp, nullptr);
  cv::Mat ids_blur, ids_sharp;
  ASSERT_TRUE(
      blurred->Render(StoreCamera(-0.3), StoreCamera(0.0), nullptr, &ids_blur)
          .has_value());
  ASSERT_TRUE(
      sharp->Render(StoreCamera(0.0), StoreCamera(0.0), nullptr, &ids_sharp)
          .has_value());
  EXPECT_TRUE(Identical(ids_blur, ids_sharp));
}

// ---------------------------------------------------------------------------
// Shading and textures.

TEST(ColorRenderer, WhiteUnderFullAmbientIsWhite) {
  SceneMesh mesh;
  const uint16_t white = AddMaterial(mesh, {255, 255, 255});
  AddCube(mesh, {0.0f, 0.0f, 3.0f}, 0.5f, white, 1);
  ColorOptions o = NoBlur();
  o.ambient = 1.0;
  auto renderer = MakeRenderer(mesh, SmallK(), o);
  ASSERT_NE(renderer, nullptr);
  const Eigen::Isometry3d pose = Pose({0.4, 0.5, 0.0}, -0.1, 0.2);
  cv::Mat rgb, ids;
  ASSERT_TRUE(renderer->Render(pose, pose, &rgb, &ids).has_value());
  int covered = 0;
  for (int v = 0; v < rgb.rows; ++v) {
    for (int u = 0; u < rgb.cols; ++u) {
      if (ids.at<int32_t>(v, u) != 1) continue;
      ++covered;
      const cv::Vec3b c = rgb.at<cv::Vec3b>(v, u);
      ASSERT_GE(c[0], 250);  // tolerance: 5 levels of rounding
      ASSERT_GE(c[1], 250);
      ASSERT_GE(c[2], 250);
    }
  }
  EXPECT_GT(covered, 1000);
}

// Lambert: with ambient 0.45 a top face (under the overhead light) is brighter
// than a side face facing away from both lights, which is at ambient (≈ 0.45 ×
// colour, ±3 levels); colours keep their hue (BGR output).
TEST(ColorRenderer, OverheadLightAndAmbientShadeFaces) {
  SceneMesh mesh;
  const uint16_t red = AddMaterial(mesh, {240, 20, 20});
  // A floor patch seen from above and a wall facing the camera (−z normal).
  AddQuad(mesh, {-2, 0, 5}, {2, 0, 5}, {2, 0, 1}, {-2, 0, 1}, red, 1);
  AddQuad(mesh, {2, 0, 6}, {-2, 0, 6}, {-2, 3, 6}, {2, 3, 6}, red, 2);
  ColorOptions o = NoBlur();
  o.ambient = 0.45;
  auto renderer = MakeRenderer(mesh, SmallK(), o);
  ASSERT_NE(renderer, nullptr);
  const Eigen::Isometry3d pose = Pose({0.0, 1.0, 0.0}, 0.0, -0.1);
  cv::Mat rgb, ids;
  ASSERT_TRUE(renderer->Render(pose, pose, &rgb, &ids).has_value());
  cv::Vec3b floor{}, wall{};
  for (int v = 0; v < rgb.rows; ++v) {
    if (ids.at<int32_t>(v, 80) == 1) floor = rgb.at<cv::Vec3b>(v, 80);
    if (ids.at<int32_t>(v, 80) == 2 && wall == cv::Vec3b())
      wall = rgb.at<cv::Vec3b>(v, 80);
  }
  EXPECT_GT(floor[2], 200);  // red channel (BGR)
  EXPECT_LT(floor[0], 40);
  EXPECT_NEAR(wall[2], 0.45 * 240, 3.0);
  EXPECT_GT(floor[2], wall[2] + 50);
}

// uv (0, 0) is the texture image's top-left pixel: a quad facing the camera
// shows the image upright and unmirrored (BGR texture in, BGR image out).
TEST(ColorRenderer, TextureIsUprightAndUnmirrored) {
  SceneMesh mesh;
  cv::Mat tex(64, 64, CV_8UC3);
  tex(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar(0, 0, 255));        // TL red
  tex(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(0, 255, 0));       // TR green
  tex(cv::Rect(0, 32, 32, 32)).setTo(cv::Scalar(255, 0, 0));       // BL blue
  tex(cv::Rect(32, 32, 32, 32)).setTo(cv::Scalar(255, 255, 255));  // BR white
  mesh.textures.push_back(tex);
  const uint16_t m = AddMaterial(mesh, {255, 255, 255}, 0);
  // Camera at the origin looking along world +z, upright (image right = world
  // −x, image down = world −y). The quad faces it (normal −z); its
  // bottom-left corner as seen is world (1, −1, 2).
  AddQuad(mesh, {1, -1, 2}, {-1, -1, 2}, {-1, 1, 2}, {1, 1, 2}, m, 1);
  ColorOptions o = NoBlur();
  o.ambient = 1.0;
  capture::Intrinsics K = SmallK();
  K.cx = 79.5;
  K.cy = 59.5;
  auto renderer = MakeRenderer(mesh, K, o);
  ASSERT_NE(renderer, nullptr);
  const Eigen::Isometry3d pose = Pose({0, 0, 0}, 0, 0);
  cv::Mat rgb;
  ASSERT_TRUE(renderer->Render(pose, pose, &rgb, nullptr).has_value());
  const auto at = [&](int u, int v) { return rgb.at<cv::Vec3b>(v, u); };
  // Quadrant centres at ±0.5 m → ±37.5 px from the centre.
  EXPECT_EQ(at(42, 22), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(at(117, 22), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(at(42, 97), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at(117, 97), cv::Vec3b(255, 255, 255));
}

// ---------------------------------------------------------------------------
// Motion blur.

// Counts pixels strictly between dark and bright (a blurred edge).
int IntermediatePixels(const cv::Mat& rgb) {
  int n = 0;
  for (int v = 0; v < rgb.rows; ++v) {
    for (int u = 0; u < rgb.cols; ++u) {
      const int g = rgb.at<cv::Vec3b>(v, u)[1];
      n += g > 20 && g < 235;
    }
  }
  return n;
}

// The blur is image-space: each pixel averages blur_samples taps along its
// motion, at the midpoints of equal slices of the exposure, so the blurred
// band spans (1 − 1/blur_samples) of the sweep. The sweep is 20 px (not 10)
// so that the band's growth from 4 to 8 taps (15 → 17.5 px) exceeds a whole
// column; over 10 px (7.5 → 8.75 px) both round to the same 8 columns.
TEST(ColorRenderer, MovingCameraBlursEdgesMoreWithMoreSamples) {
  SceneMesh mesh;
  const uint16_t white = AddMaterial(mesh, {255, 255, 255});
  AddQuad(mesh, {0, -2, 3}, {-3, -2, 3}, {-3, 2, 3}, {0, 2, 3}, white, 1);
  const Eigen::Isometry3d previous = Pose({-0.2, 0, 0}, 0, 0);
  const Eigen::Isometry3d current = Pose({0.2, 0, 0}, 0, 0);  // 20 px shift
  std::vector<int> counts;
  for (int samples : {1, 2, 4, 8}) {
    ColorOptions o;
    o.ambient = 1.0;
    o.blur_samples = samples;
    auto renderer = MakeRenderer(mesh, SmallK(), o);
    ASSERT_NE(renderer, nullptr);
    cv::Mat rgb;
    ASSERT_TRUE(renderer->Render(previous, current, &rgb, nullptr).has_value());
    counts.push_back(IntermediatePixels(rgb));
  }
  EXPECT_EQ(counts[0], 0);  // one sharp sub-frame: only black and white
  for (size_t i = 1; i < counts.size(); ++i) {
    EXPECT_GT(counts[i], counts[i - 1])
        << "samples index " << i << ": " << counts[i];
  }
  // 8 taps over a 20 px sweep: the edge spreads over ≥ 12 columns.
  EXPECT_GE(counts.back(), 12 * 120);
}

TEST(ColorRenderer, SamePosesGiveTheUnblurredImage) {
  const SceneMesh mesh = StoreLikeScene();
  ColorOptions blur;
  blur.blur_samples = 6;
  auto blurred = MakeRenderer(mesh, SmallK(), blur);
  auto sharp = MakeRenderer(mesh, SmallK(), NoBlur());
  ASSERT_NE(blurred, nullptr);
  ASSERT_NE(sharp, nullptr);
  cv::Mat a, b;
  ASSERT_TRUE(
      blurred->Render(StoreCamera(0), StoreCamera(0), &a, nullptr).has_value());
  ASSERT_TRUE(
      sharp->Render(StoreCamera(0), StoreCamera(0), &b, nullptr).has_value());
  EXPECT_TRUE(Identical(a, b));
}

// ---------------------------------------------------------------------------
// Determinism and threads.

struct Frame {
  cv::Mat rgb, ids;
};

std::vector<Frame> RenderSequence(ColorRenderer& renderer, int frames) {
  std::vector<Frame> out;
  for (int i = 0; i < frames; ++i) {
    Frame f;
    const Status s = renderer.Render(
        StoreCamera(0.05 * i), StoreCamera(0.05 * (i + 1)), &f.rgb, &f.ids);
    EXPECT_TRUE(s.has_value()) << s.error().message;
    out.push_back(std::move(f));
  }
  return out;
}

TEST(ColorRenderer, SameInputsGiveByteIdenticalImages) {
  const SceneMesh mesh = StoreLikeScene();
  auto first = MakeRenderer(mesh, SmallK(), ColorOptions{});
  ASSERT_NE(first, nullptr);
  const std::vector<Frame> a = RenderSequence(*first, 3);
  const std::vector<Frame> b = RenderSequence(*first, 3);  // same renderer
  auto second = MakeRenderer(mesh, SmallK(), ColorOptions{});
  ASSERT_NE(second, nullptr);
  const std::vector<Frame> c = RenderSequence(*second, 3);  // fresh one
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(Identical(a[i].rgb, b[i].rgb)) << i;
    EXPECT_TRUE(Identical(a[i].ids, b[i].ids)) << i;
    EXPECT_TRUE(Identical(a[i].rgb, c[i].rgb)) << i;
    EXPECT_TRUE(Identical(a[i].ids, c[i].ids)) << i;
  }
  // The scene is actually drawn (not a blank image).
  EXPECT_GT(cv::countNonZero(a[0].ids), 1000);
}

TEST(ColorRenderer, TwoThreadsMatchSequentialRenders) {
  const SceneMesh mesh = StoreLikeScene();
  SceneMesh other = StoreLikeScene();
  AddCube(other, {0.0f, 1.0f, 3.5f}, 0.3f, 1, 3);
  constexpr int kFrames = 4;
  std::vector<Frame> seq_a, seq_b;
  {
    auto ra = MakeRenderer(mesh, SmallK(), ColorOptions{});
    auto rb = MakeRenderer(other, SmallK(), ColorOptions{});
    ASSERT_NE(ra, nullptr);
    ASSERT_NE(rb, nullptr);
    seq_a = RenderSequence(*ra, kFrames);
    seq_b = RenderSequence(*rb, kFrames);
  }
  std::vector<Frame> par_a, par_b;
  const auto work = [](const SceneMesh* m, std::vector<Frame>* out) {
    // Each thread creates, uses and destroys its own renderer (context).
    auto r = MakeRenderer(*m, SmallK(), ColorOptions{});
    if (r != nullptr) *out = RenderSequence(*r, kFrames);
  };
  std::thread ta(work, &mesh, &par_a);
  std::thread tb(work, &other, &par_b);
  ta.join();
  tb.join();
  ASSERT_EQ(par_a.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(par_b.size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_TRUE(Identical(seq_a[i].rgb, par_a[i].rgb)) << i;
    EXPECT_TRUE(Identical(seq_a[i].ids, par_a[i].ids)) << i;
    EXPECT_TRUE(Identical(seq_b[i].rgb, par_b[i].rgb)) << i;
    EXPECT_TRUE(Identical(seq_b[i].ids, par_b[i].ids)) << i;
  }
  EXPECT_FALSE(Identical(seq_a[0].ids, seq_b[0].ids));  // scenes differ
}

// Two renderers alternating on one thread each re-bind their own context.
TEST(ColorRenderer, InterleavedRenderersOnOneThreadStayIndependent) {
  const SceneMesh mesh = StoreLikeScene();
  auto a = MakeRenderer(mesh, SmallK(), NoBlur());
  capture::Intrinsics K2 = SmallK();  // the same camera at half resolution
  K2.width = 80;
  K2.height = 60;
  K2.fx /= 2;
  K2.fy /= 2;
  K2.cx = (K2.cx + 0.5) / 2 - 0.5;
  K2.cy = (K2.cy + 0.5) / 2 - 0.5;
  auto b = MakeRenderer(mesh, K2, NoBlur());
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  cv::Mat a1, b1, a2;
  ASSERT_TRUE(a->Render(StoreCamera(0), StoreCamera(0), &a1, nullptr));
  ASSERT_TRUE(b->Render(StoreCamera(0), StoreCamera(0), &b1, nullptr));
  ASSERT_TRUE(a->Render(StoreCamera(0), StoreCamera(0), &a2, nullptr));
  EXPECT_EQ(b1.size(), cv::Size(80, 60));
  EXPECT_TRUE(Identical(a1, a2));
}

// ---------------------------------------------------------------------------
// Throughput at the phone resolution (reported, not asserted: machines vary).

TEST(ColorRenderer, ReportsFramesPerSecondAt960x720) {
  // A busier scene: 40 × 25 product boxes on shelves, floor and walls.
  SceneMesh mesh = StoreLikeScene();
  const uint16_t m = AddMaterial(mesh, {180, 120, 60}, 0);
  for (int row = 0; row < 25; ++row) {
    for (int col = 0; col < 40; ++col) {
      const Eigen::Vector3f lo(-2.0f + 0.1f * col, 0.1f + 0.08f * row, 6.0f);
      AddBox(mesh,
             lo,
             lo + Eigen::Vector3f(0.08f, 0.07f, 0.1f),
             m,
             static_cast<uint32_t>(1000 + row * 40 + col));
    }
  }
  capture::Intrinsics K;
  K.width = 960;
  K.height = 720;
  K.fx = K.fy = 700;
  K.cx = 479.5;
  K.cy = 359.5;
  for (int samples : {1, 4}) {
    ColorOptions o;
    o.blur_samples = samples;
    auto renderer = MakeRenderer(mesh, K, o);
    ASSERT_NE(renderer, nullptr);
    cv::Mat rgb, ids;
    constexpr int kFrames = 20;
    ASSERT_TRUE(
        renderer->Render(StoreCamera(0), StoreCamera(0.01), &rgb, &ids));
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < kFrames; ++i) {
      ASSERT_TRUE(renderer->Render(
          StoreCamera(0.01 * i), StoreCamera(0.01 * (i + 1)), &rgb, &ids));
    }
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    std::printf("960x720, %zu triangles, blur_samples=%d + id pass: %.1f fps\n",
                mesh.triangle_count(),
                samples,
                kFrames / s);
  }
}

// The real store mesh (~110k triangles, thousands of materials and label
// textures) walked along the entrance aisle at the phone resolution with the
// default options (motion blur + id pass). Asserts correctness only; prints
// the throughput.
TEST(ColorRenderer, ReportsFramesPerSecondOnPaperGrocery) {
  auto spec = LoadStoreSpec("paper-grocery");
  ASSERT_TRUE(spec.has_value()) << spec.error().message;
  auto store = GenerateStore(*spec, 1);
  ASSERT_TRUE(store.has_value()) << store.error().message;
  auto assets = AssetLibrary::LoadEmbedded();
  ASSERT_TRUE(assets.has_value()) << assets.error().message;
  auto mesh = BuildSceneMesh(store->scene, store->catalogue, *assets);
  ASSERT_TRUE(mesh.has_value()) << mesh.error().message;

  capture::Intrinsics K;
  K.width = 960;
  K.height = 720;
  K.fx = K.fy = 700;
  K.cx = 479.5;
  K.cy = 359.5;
  const auto create_start = std::chrono::steady_clock::now();
  auto renderer = MakeRenderer(*mesh, K, ColorOptions{});
  ASSERT_NE(renderer, nullptr);
  const double create_s = std::chrono::duration<double>(
                              std::chrono::steady_clock::now() - create_start)
                              .count();

  // Walking in from the entrance along its heading at chest height, 4 cm per
  // frame (1.2 m/s at 30 Hz), looking slightly down, with a little yaw sway.
  const scenes::Pose2 entrance = store->scene.entrance;
  const auto pose_at = [&](int i) {
    const double yaw = entrance.yaw_rad + 0.03 * std::sin(0.4 * i);
    const Eigen::Vector2d p =
        entrance.p_m +
        (0.5 + 0.04 * i) * Eigen::Vector2d(std::cos(entrance.yaw_rad),
                                           std::sin(entrance.yaw_rad));
    const Eigen::Vector3d forward(std::cos(yaw), 0.0, -std::sin(yaw));
    const Eigen::Vector3d down(0.0, -1.0, 0.0);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear().col(0) = down.cross(forward);
    pose.linear().col(1) = down;
    pose.linear().col(2) = forward;
    pose.linear() =
        pose.linear() *
        Eigen::AngleAxisd(-0.15, Eigen::Vector3d::UnitX()).toRotationMatrix();
    pose.translation() = WorldFromPlan(p.x(), p.y(), 1.4);
    return pose;
  };

  const int32_t max_id = static_cast<int32_t>(kCeilingId);
  constexpr int kFrames = 20;
  cv::Mat rgb, ids;
  // One warm-up frame (first-use costs inside the GL driver).
  ASSERT_TRUE(renderer->Render(pose_at(0), pose_at(1), &rgb, &ids));
  const auto start = std::chrono::steady_clock::now();
  for (int i = 1; i <= kFrames; ++i) {
    const Status s = renderer->Render(pose_at(i), pose_at(i + 1), &rgb, &ids);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    ASSERT_EQ(rgb.size(), cv::Size(K.width, K.height));
    ASSERT_EQ(ids.size(), cv::Size(K.width, K.height));
    EXPECT_GT(cv::countNonZero(rgb.reshape(1)), K.width * K.height) << i;
    EXPECT_GT(cv::countNonZero(ids), K.width * K.height / 2) << i;
    double lo = 0, hi = 0;
    cv::minMaxLoc(ids, &lo, &hi);
    EXPECT_GE(lo, 0) << i;
    EXPECT_LE(hi, max_id) << i;
  }
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf(
      "paper-grocery: %zu triangles, %zu materials, %zu textures; Create "
      "%.2f s; 960x720, blur_samples=%d + id pass: %.1f fps\n",
      mesh->triangle_count(),
      mesh->materials.size(),
      mesh->textures.size(),
      create_s,
      ColorOptions{}.blur_samples,
      kFrames / s);
}

}  // namespace
}  // namespace gist::generators
