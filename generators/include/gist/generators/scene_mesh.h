// clang-format off
// The renderable form of a scene: one triangle soup in the ARKit-style world
// frame (+y up; world = (plan x, height, −plan y)), with per-triangle instance
// ids and materials, shared by the Embree depth renderer and the OSMesa colour
// renderer. Texture coordinates: u left → right, v top → bottom (v = 0 is row 0
// of the texture image).
//
// Instance ids (uint32, written per pixel to ground truth):
//   0                    nothing (outside the store)
//   1 + p                product placement p (scene.placements[p]), a run of facings
//   kFixtureIdBase + f   scene.fixtures[f]
//   kClutterIdBase + c   scene.clutter[c]
//   kFloorId, kWallId, kCeilingId
// clang-format on
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators {

inline constexpr uint32_t kFixtureIdBase = 1'000'000;
inline constexpr uint32_t kClutterIdBase = 2'000'000;
inline constexpr uint32_t kFloorId = 3'000'000;
inline constexpr uint32_t kWallId = 3'000'001;
inline constexpr uint32_t kCeilingId = 3'000'002;

// Plan point (x, y) at height z → world point.
inline Eigen::Vector3d WorldFromPlan(double x, double y, double z) {
  return {x, z, -y};
}

struct SceneMesh {
  struct Material {
    scenes::Rgb color{
        200, 200, 200};      // diffuse colour (multiplies the texture)
    int texture = -1;        // index into textures, or -1
    float shininess = 0.0f;  // 0 = matte; glass doors of coolers > 0
  };
  std::vector<Eigen::Vector3f> vertices;  // world frame, metres
  std::vector<Eigen::Vector3f> normals;   // per vertex, unit
  std::vector<Eigen::Vector2f>
      uvs;  // per vertex, [0,1]² into the material's texture
  std::vector<Eigen::Vector3i>
      triangles;  // counter-clockwise seen from outside
  std::vector<uint32_t> triangle_instance;  // per triangle
  std::vector<uint16_t>
      triangle_material;  // per triangle, index into materials
  std::vector<Material> materials;
  std::vector<cv::Mat>
      textures;  // CV_8UC3 BGR label textures (product fronts, signs)

  size_t triangle_count() const { return triangles.size(); }
};

// Meshes (cart, crate stack, promo display) loaded with assimp from the OBJ
// asset files in scenes/data/assets/, which are embedded in the binary
// (scenes::EmbeddedFile("assets/cart.obj")), by clutter type name ("cart",
// ...).
class AssetLibrary {
 public:
  // The embedded assets; errors name the missing or unreadable asset.
  static Result<AssetLibrary> LoadEmbedded();
  // Assets from a folder of <name>.obj files (a user's own meshes).
  static Result<AssetLibrary> LoadFolder(const std::filesystem::path& dir);
  // A mesh in its own frame: x right, y up, z toward the viewer, base on y = 0,
  // centred on x/z, scaled so its footprint is 1 m × 1 m (callers scale it to
  // the clutter item's size_m and height_m).
  struct Mesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<Eigen::Vector3f> normals;
    std::vector<Eigen::Vector3i> triangles;
  };
  const Mesh* Find(const std::string& name) const;

 private:
  std::vector<std::pair<std::string, Mesh>> meshes_;
};

// Products are boxes (or cylinders for cans, jars and bottles) sized from the
// catalogue, one per facing, with a front texture showing the brand and name;
// fixtures are shaded boxes with shelf boards; clutter comes from the assets.
Result<SceneMesh> BuildSceneMesh(const scenes::Scene& scene,
                                 const scenes::Catalogue& catalogue,
                                 const AssetLibrary& assets);

}  // namespace gist::generators
