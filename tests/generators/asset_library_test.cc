#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "gist/generators/scene_mesh.h"

namespace gist::generators {
namespace {

// A fresh, empty temporary folder, removed with the test.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  void Write(const std::string& file, const std::string& text) const {
    std::ofstream(path_ / file, std::ios::binary) << text;
  }

 private:
  std::filesystem::path path_;
};

// Checks the documented frame: x, z in [-0.5, 0.5], y in [0, 1], each bound
// reached (tolerance 1e-4), unit normals, valid triangle indices.
void ExpectNormalised(const AssetLibrary::Mesh& mesh, const std::string& name) {
  SCOPED_TRACE(name);
  ASSERT_FALSE(mesh.vertices.empty());
  ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
  Eigen::Vector3f lo = mesh.vertices[0];
  Eigen::Vector3f hi = mesh.vertices[0];
  for (const Eigen::Vector3f& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  constexpr float kTol = 1e-4f;
  EXPECT_NEAR(lo.x(), -0.5f, kTol);
  EXPECT_NEAR(hi.x(), 0.5f, kTol);
  EXPECT_NEAR(lo.y(), 0.0f, kTol);
  EXPECT_NEAR(hi.y(), 1.0f, kTol);
  EXPECT_NEAR(lo.z(), -0.5f, kTol);
  EXPECT_NEAR(hi.z(), 0.5f, kTol);
  for (const Eigen::Vector3f& n : mesh.normals) {
    ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
  }
  const auto nv = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    ASSERT_TRUE((t.array() >= 0).all() && (t.array() < nv).all());
  }
}

TEST(AssetLibrary, EmbeddedAssetsLoadNormalised) {
  auto library = AssetLibrary::LoadEmbedded();
  ASSERT_TRUE(library.has_value()) << library.error().message;
  for (const std::string name : {"cart", "crate_stack", "promo_display"}) {
    const AssetLibrary::Mesh* mesh = library->Find(name);
    ASSERT_NE(mesh, nullptr) << name;
    EXPECT_GT(mesh->triangles.size(), 50u) << name;
    ExpectNormalised(*mesh, name);
  }
}

TEST(AssetLibrary, FindUnknownNameIsNull) {
  auto library = AssetLibrary::LoadEmbedded();
  ASSERT_TRUE(library.has_value()) << library.error().message;
  EXPECT_EQ(library->Find("pallet"), nullptr);
  EXPECT_EQ(library->Find(""), nullptr);
  EXPECT_EQ(AssetLibrary{}.Find("cart"), nullptr);
}

TEST(AssetLibrary, LoadFolderNormalisesByFileName) {
  TempDir dir("gist_asset_ok");
  // A 2 × 4 × 6 box off the origin: normalisation must rescale each axis.
  dir.Write(
      "box.obj",
      "v 1 1 1\nv 3 1 1\nv 3 5 1\nv 1 5 1\n"
      "v 1 1 7\nv 3 1 7\nv 3 5 7\nv 1 5 7\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n");
  dir.Write("notes.txt", "not a mesh");
  auto library = AssetLibrary::LoadFolder(dir.path());
  ASSERT_TRUE(library.has_value()) << library.error().message;
  const AssetLibrary::Mesh* box = library->Find("box");
  ASSERT_NE(box, nullptr);
  EXPECT_EQ(box->triangles.size(), 12u);
  ExpectNormalised(*box, "box");
  EXPECT_EQ(library->Find("notes"), nullptr);
}

TEST(AssetLibrary, CorruptObjFailsNamingTheFile) {
  TempDir dir("gist_asset_corrupt");
  dir.Write("cart.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\nthis is not obj\n\x01\x02");
  auto library = AssetLibrary::LoadFolder(dir.path());
  ASSERT_FALSE(library.has_value());
  const std::string expected_prefix = (dir.path() / "cart.obj").string() + ": ";
  EXPECT_EQ(library.error().message.rfind(expected_prefix, 0), 0u)
      << library.error().message;
  EXPECT_NE(library.error().message.find("assimp"), std::string::npos)
      << library.error().message;
}

TEST(AssetLibrary, EmptyObjFailsNamingTheFile) {
  TempDir dir("gist_asset_empty");
  dir.Write("crate_stack.obj", "# nothing here\n");
  auto library = AssetLibrary::LoadFolder(dir.path());
  ASSERT_FALSE(library.has_value());
  EXPECT_NE(library.error().message.find("crate_stack.obj: assimp: "),
            std::string::npos)
      << library.error().message;
}

TEST(AssetLibrary, MissingFolderIsNotFound) {
  auto library = AssetLibrary::LoadFolder("/nonexistent/gist/assets/folder");
  ASSERT_FALSE(library.has_value());
  EXPECT_EQ(library.error().code, ErrorCode::kNotFound);
  EXPECT_NE(library.error().message.find("/nonexistent/gist/assets/folder"),
            std::string::npos);
}

}  // namespace
}  // namespace gist::generators
