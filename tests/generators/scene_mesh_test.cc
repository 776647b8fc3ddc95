#include "gist/generators/scene_mesh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <set>

#include "common/cached_store.h"
#include "gist/generators/store_generator.h"

namespace gist::generators {
namespace {

const GeneratedStore& Small() {
  return test_support::CachedStore("ci-small", 1);
}

const SceneMesh& SmallMesh() {
  static const SceneMesh mesh = [] {
    auto m = BuildSceneMesh(Small().scene, Small().catalogue, AssetLibrary());
    GIST_CHECK(m.has_value(), m.has_value() ? "" : m.error().message);
    return *std::move(m);
  }();
  return mesh;
}

TEST(BuildSceneMesh, ArraysAreConsistentAndIndicesValid) {
  const SceneMesh& m = SmallMesh();
  ASSERT_GT(m.triangle_count(), 1000u);
  EXPECT_EQ(m.normals.size(), m.vertices.size());
  EXPECT_EQ(m.uvs.size(), m.vertices.size());
  EXPECT_EQ(m.triangle_instance.size(), m.triangles.size());
  EXPECT_EQ(m.triangle_material.size(), m.triangles.size());
  const int nv = static_cast<int>(m.vertices.size());
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    ASSERT_GE(m.triangles[i].minCoeff(), 0) << "triangle " << i;
    ASSERT_LT(m.triangles[i].maxCoeff(), nv) << "triangle " << i;
    ASSERT_LT(m.triangle_material[i], m.materials.size()) << "triangle " << i;
  }
  for (const auto& mat : m.materials) {
    EXPECT_GE(mat.texture, -1);
    EXPECT_LT(mat.texture, static_cast<int>(m.textures.size()));
  }
  for (const Eigen::Vector2f& uv : m.uvs) {
    ASSERT_GE(uv.minCoeff(), 0.0f);
    ASSERT_LE(uv.maxCoeff(), 1.0f);
  }
}

TEST(BuildSceneMesh, NormalsAreUnitAndMatchCounterClockwiseWinding) {
  const SceneMesh& m = SmallMesh();
  for (const Eigen::Vector3f& n : m.normals) {
    ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
  }
  // Flat shading: each corner's normal is the triangle's geometric normal.
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const Eigen::Vector3i& t = m.triangles[i];
    const Eigen::Vector3f g = (m.vertices[t[1]] - m.vertices[t[0]])
                                  .cross(m.vertices[t[2]] - m.vertices[t[0]]);
    ASSERT_GT(g.norm(), 0.0f) << "degenerate triangle " << i;
    for (int k = 0; k < 3; ++k) {
      ASSERT_GT(g.normalized().dot(m.normals[t[k]]), 0.999f)
          << "triangle " << i;
    }
  }
}

TEST(BuildSceneMesh, InstanceIdsFollowTheDocumentedScheme) {
  const SceneMesh& m = SmallMesh();
  const auto& scene = Small().scene;
  const uint32_t np = static_cast<uint32_t>(scene.placements.size());
  const uint32_t nf = static_cast<uint32_t>(scene.fixtures.size());
  const uint32_t nc = static_cast<uint32_t>(scene.clutter.size());
  std::set<uint32_t> seen;
  for (uint32_t id : m.triangle_instance) {
    const bool ok = (id >= 1 && id < 1 + np) ||
                    (id >= kFixtureIdBase && id < kFixtureIdBase + nf) ||
                    (id >= kClutterIdBase && id < kClutterIdBase + nc) ||
                    id == kFloorId || id == kWallId || id == kCeilingId;
    ASSERT_TRUE(ok) << "instance id " << id;
    seen.insert(id);
  }
  for (uint32_t p = 0; p < np; ++p) {
    EXPECT_TRUE(seen.count(1 + p)) << "placement " << p << " has no triangles";
  }
  for (uint32_t f = 0; f < nf; ++f) EXPECT_TRUE(seen.count(kFixtureIdBase + f));
  for (uint32_t c = 0; c < nc; ++c) EXPECT_TRUE(seen.count(kClutterIdBase + c));
  EXPECT_TRUE(seen.count(kFloorId));
  EXPECT_TRUE(seen.count(kWallId));
  EXPECT_TRUE(seen.count(kCeilingId));
}

TEST(BuildSceneMesh, ProductsSitOnTheirShelfAndFaceTheAisle) {
  const SceneMesh& m = SmallMesh();
  const auto& scene = Small().scene;
  // Per placement: lowest vertex height (world y) and whether some textured
  // triangle faces along the face normal (world = (nx, 0, −ny)).
  std::vector<float> min_y(scene.placements.size(), 1e9f);
  std::vector<bool> front(scene.placements.size(), false);
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const uint32_t id = m.triangle_instance[i];
    if (id < 1 || id > scene.placements.size()) continue;
    const size_t p = id - 1;
    const Eigen::Vector3i& t = m.triangles[i];
    for (int k = 0; k < 3; ++k) {
      min_y[p] = std::min(min_y[p], m.vertices[t[k]].y());
    }
    const auto& pl = scene.placements[p];
    const auto* f = scene.FindFixture(pl.fixture_id);
    ASSERT_NE(f, nullptr);
    const Eigen::Vector2d n = f->faces[pl.face].normal;
    const Eigen::Vector3f nw(
        static_cast<float>(n.x()), 0, static_cast<float>(-n.y()));
    if (m.materials[m.triangle_material[i]].texture >= 0 &&
        m.normals[t[0]].dot(nw) > 0.7f) {
      front[p] = true;
    }
  }
  for (size_t p = 0; p < scene.placements.size(); ++p) {
    const auto& pl = scene.placements[p];
    const auto* f = scene.FindFixture(pl.fixture_id);
    EXPECT_NEAR(min_y[p], f->shelf_heights_m[pl.level], 1e-4)
        << "placement " << p;
    EXPECT_TRUE(front[p]) << "placement " << p << " has no labelled front";
  }
}

TEST(BuildSceneMesh, OneTextureAtMostPerPlacedSku) {
  const SceneMesh& m = SmallMesh();
  std::set<std::string> skus;
  for (const auto& p : Small().scene.placements) skus.insert(p.sku_id);
  EXPECT_GT(m.textures.size(), 0u);
  EXPECT_LE(m.textures.size(), skus.size());
  for (const cv::Mat& t : m.textures) {
    EXPECT_EQ(t.type(), CV_8UC3);
    EXPECT_FALSE(t.empty());
  }
}

TEST(BuildSceneMesh, IsDeterministic) {
  auto again = BuildSceneMesh(Small().scene, Small().catalogue, AssetLibrary());
  ASSERT_TRUE(again.has_value()) << again.error().message;
  const SceneMesh& a = SmallMesh();
  const SceneMesh& b = *again;
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_instance, b.triangle_instance);
  EXPECT_EQ(a.triangle_material, b.triangle_material);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].color, b.materials[i].color);
    EXPECT_EQ(a.materials[i].texture, b.materials[i].texture);
    EXPECT_EQ(a.materials[i].shininess, b.materials[i].shininess);
  }
  ASSERT_EQ(a.textures.size(), b.textures.size());
  for (size_t i = 0; i < a.textures.size(); ++i) {
    EXPECT_EQ(cv::norm(a.textures[i], b.textures[i], cv::NORM_INF), 0.0);
  }
}

TEST(BuildSceneMesh, UnknownSkuIsNotFound) {
  scenes::Scene scene = Small().scene;
  scene.placements.at(0).sku_id = "sku-missing";
  auto m = BuildSceneMesh(scene, Small().catalogue, AssetLibrary());
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, ErrorCode::kNotFound);
  EXPECT_NE(m.error().message.find("sku-missing"), std::string::npos);
}

TEST(BuildSceneMesh, ClutterWithoutAssetsIsABoxOnItsFootprint) {
  // An asset-less library falls back to boxes of the clutter footprint; the
  // clutter triangles stay within the rotated footprint.
  const SceneMesh& m = SmallMesh();
  const auto& scene = Small().scene;
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const uint32_t id = m.triangle_instance[i];
    if (id < kClutterIdBase || id >= kClutterIdBase + scene.clutter.size()) {
      continue;
    }
    const auto& c = scene.clutter[id - kClutterIdBase];
    if (c.type == scenes::ClutterType::kWallSection) continue;
    const Eigen::Vector2d e1(std::cos(c.yaw_rad), std::sin(c.yaw_rad));
    const Eigen::Vector2d e2(-e1.y(), e1.x());
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& v = m.vertices[m.triangles[i][k]];
      const Eigen::Vector2d plan(v.x(), -v.z());
      const Eigen::Vector2d d = plan - c.center_m;
      EXPECT_LE(std::abs(d.dot(e1)), c.size_m.x() / 2 + 1e-4);
      EXPECT_LE(std::abs(d.dot(e2)), c.size_m.y() / 2 + 1e-4);
      EXPECT_GE(v.y(), -1e-5);
      EXPECT_LE(v.y(), c.height_m + 1e-4);
    }
  }
}

}  // namespace
}  // namespace gist::generators
