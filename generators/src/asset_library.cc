// AssetLibrary: clutter meshes from OBJ files, parsed with assimp from memory
// and normalised to the frame documented in scene_mesh.h.
#include <algorithm>
#include <array>
#include <cctype>
#include <exception>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string_view>
#include <system_error>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wshadow"
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#pragma GCC diagnostic pop

#include "gist/generators/scene_mesh.h"
#include "gist/io/bounded_read.h"
#include "gist/scenes/embedded_data.h"

namespace gist::generators {
namespace {

using Mesh = AssetLibrary::Mesh;

// The embedded assets, by clutter type name (scenes::ClutterTypeName).
constexpr std::array<std::string_view, 3> kEmbeddedNames = {
    "cart", "crate_stack", "promo_display"};

// Appends the meshes under `node` (with its accumulated transform) to `out`.
void AppendNode(const aiScene& scene,
                const aiNode& node,
                const aiMatrix4x4& parent_T_world,
                Mesh& out) {
  const aiMatrix4x4 transform = parent_T_world * node.mTransformation;
  // Normals transform with the inverse transpose of the linear part.
  aiMatrix3x3 normal_transform(transform);
  normal_transform.Inverse().Transpose();
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const auto base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out.vertices.emplace_back(p.x, p.y, p.z);
      Eigen::Vector3f n = Eigen::Vector3f::UnitY();
      if (mesh.mNormals != nullptr) {
        const aiVector3D q = normal_transform * mesh.mNormals[v];
        n = Eigen::Vector3f(q.x, q.y, q.z);
      }
      out.normals.push_back(n);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                 base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    AppendNode(scene, *node.mChildren[c], transform, out);
  }
}

// Scales and shifts so that x, z span [-0.5, 0.5] and y spans [0, 1].
Status Normalise(Mesh& mesh) {
  Eigen::Vector3f lo =
      Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3f& p : mesh.vertices) {
    if (!p.allFinite()) return ParseError("vertex is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f extent = hi - lo;
  if ((extent.array() <= 1e-9f).any()) {
    return ParseError("mesh is flat (zero extent along an axis)");
  }
  const Eigen::Vector3f scale = extent.cwiseInverse();
  const Eigen::Vector3f offset(-0.5f, 0.0f, -0.5f);
  for (Eigen::Vector3f& p : mesh.vertices) {
    p = (p - lo).cwiseProduct(scale) + offset;
  }
  // A non-uniform scale S maps normals by S⁻¹.
  for (Eigen::Vector3f& n : mesh.normals) {
    const Eigen::Vector3f m = n.cwiseProduct(extent);
    n = m.norm() > 0 ? Eigen::Vector3f(m.normalized())
                     : Eigen::Vector3f::UnitY();
  }
  return Ok();
}

// Parses OBJ text into one normalised mesh; `label` names the source in
// errors ("dir/cart.obj: assimp: ...").
Result<Mesh> ParseObj(std::string_view text, const std::string& label) {
  Mesh mesh;
  try {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFileFromMemory(
        text.data(),
        text.size(),
        aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
            aiProcess_GenNormals,
        "obj");
    if (scene == nullptr) {
      return ParseError(label + ": assimp: " + importer.GetErrorString());
    }
    if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 ||
        scene->mRootNode == nullptr) {
      return ParseError(label + ": assimp: incomplete scene");
    }
    AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), mesh);
  } catch (const std::exception& e) {
    return ParseError(label + ": assimp: " + e.what());
  }
  if (mesh.triangles.empty()) {
    return ParseError(label + ": assimp: no triangles");
  }
  if (Status s = Normalise(mesh); !s) {
    return std::unexpected(s.error().WithContext(label));
  }
  return mesh;
}

bool IsObjFile(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) {
    return static_cast<char>(std::tolower(c));
  });
  return ext == ".obj";
}

}  // namespace

Result<AssetLibrary> AssetLibrary::LoadEmbedded() {
  AssetLibrary library;
  for (std::string_view name : kEmbeddedNames) {
    const std::string path = "assets/" + std::string(name) + ".obj";
    std::optional<std::string_view> text = scenes::EmbeddedFile(path);
    if (!text) return NotFound(path + ": embedded asset not found");
    GIST_ASSIGN_OR_RETURN(Mesh mesh, ParseObj(*text, path));
    library.meshes_.emplace_back(std::string(name), std::move(mesh));
  }
  return library;
}

Result<AssetLibrary> AssetLibrary::LoadFolder(
    const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return NotFound(dir.string() + ": not a directory");
  }
  std::vector<std::filesystem::path> files;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (it->is_regular_file(ec) && IsObjFile(it->path())) {
      files.push_back(it->path());
    }
  }
  if (ec) return IoError(dir.string() + ": cannot list: " + ec.message());
  std::sort(files.begin(), files.end());  // deterministic order

  AssetLibrary library;
  for (const std::filesystem::path& file : files) {
    const std::string label = file.string();
    GIST_ASSIGN_OR_RETURN(const std::string text,
                          io::ReadFileBounded(file, 256 << 20, "an OBJ mesh"));
    GIST_ASSIGN_OR_RETURN(Mesh mesh, ParseObj(text, label));
    library.meshes_.emplace_back(file.stem().string(), std::move(mesh));
  }
  return library;
}

const AssetLibrary::Mesh* AssetLibrary::Find(const std::string& name) const {
  for (const auto& [mesh_name, mesh] : meshes_) {
    if (mesh_name == name) return &mesh;
  }
  return nullptr;
}

}  // namespace gist::generators
