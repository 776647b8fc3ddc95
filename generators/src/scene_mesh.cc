// BuildSceneMesh: the store as one flat-shaded triangle soup.
//
// Geometry is built in the plan frame (x, y on the floor, z up) and converted
// to the world frame with WorldFromPlan, a proper rotation, so windings and
// normals carry over. Every quad gets its own four vertices (flat shading).
//
// Texture coordinates: u runs left → right and v top → bottom of the texture
// as a cv::Mat stores it (v = 0 is row 0), as seen by a shopper facing the
// surface.
#include "gist/generators/scene_mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace gist::generators {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using scenes::Rgb;

// Front-label texture size (width × height pixels), one per placed SKU.
constexpr int kLabelWidthPx = 64;
constexpr int kLabelHeightPx = 96;

constexpr double kBoardThicknessM = 0.03;  // shelf boards
constexpr double kPanelThicknessM = 0.02;  // back and side panels
constexpr double kProductSetbackM = 0.01;  // product fronts behind the face
constexpr double kWallSectionGapM = 0.01;  // wall sections in front of walls
constexpr int kCylinderSides = 12;

Vector3d Plan3(const Vector2d& p, double z) { return {p.x(), p.y(), z}; }

class MeshBuilder {
 public:
  explicit MeshBuilder(SceneMesh& mesh) : mesh_(mesh) {}

  int Material(const Rgb& color, int texture = -1, float shininess = 0.0f) {
    const auto key = std::make_tuple(color, texture, shininess);
    auto it = material_index_.find(key);
    if (it != material_index_.end()) return it->second;
    const int index = static_cast<int>(mesh_.materials.size());
    mesh_.materials.push_back({color, texture, shininess});
    material_index_.emplace(key, index);
    return index;
  }

  // A planar polygon (3 or 4 corners, in plan coordinates) facing along
  // `normal_plan`; the winding is fixed up to be counter-clockwise seen from
  // that side. `uvs` per corner (may be null: all zero).
  void Polygon(const std::vector<Vector3d>& corners,
               const Vector3d& normal_plan,
               uint32_t instance,
               int material,
               const std::vector<Eigen::Vector2f>* uvs = nullptr) {
    const Vector3d n = normal_plan.normalized();
    const Vector3d cross =
        (corners[1] - corners[0]).cross(corners[2] - corners[0]);
    const bool flip = cross.dot(n) < 0;
    const int base = static_cast<int>(mesh_.vertices.size());
    const Vector3d nw = WorldFromPlan(n.x(), n.y(), n.z());
    for (size_t i = 0; i < corners.size(); ++i) {
      const Vector3d& c = corners[i];
      mesh_.vertices.push_back(
          WorldFromPlan(c.x(), c.y(), c.z()).cast<float>());
      mesh_.normals.push_back(nw.cast<float>());
      mesh_.uvs.push_back(uvs ? (*uvs)[i] : Eigen::Vector2f::Zero());
    }
    for (size_t i = 1; i + 1 < corners.size(); ++i) {
      const int a = base, b = base + static_cast<int>(i),
                c = base + static_cast<int>(i) + 1;
      mesh_.triangles.push_back(flip ? Eigen::Vector3i(a, c, b)
                                     : Eigen::Vector3i(a, b, c));
      mesh_.triangle_instance.push_back(instance);
      mesh_.triangle_material.push_back(static_cast<uint16_t>(material));
    }
  }

  // A box in the plan frame: centre `c` on the floor plane, unit axes e1, e2
  // (horizontal, orthogonal), half-extents h1, h2, heights [z0, z1]. The face
  // along +e2 uses `front_material` with a full [0,1]² texture mapping when
  // front_material >= 0.
  void Box(const Vector2d& c,
           const Vector2d& e1,
           const Vector2d& e2,
           double h1,
           double h2,
           double z0,
           double z1,
           uint32_t instance,
           int material,
           int front_material = -1) {
    auto corner = [&](double s1, double s2, double z) {
      return Plan3(c + s1 * h1 * e1 + s2 * h2 * e2, z);
    };
    const Vector3d up(0, 0, 1);
    const Vector3d a1 = Plan3(e1, 0), a2 = Plan3(e2, 0);
    // Front (+e2): seen from the front, +e1 is to the right when e2 × e1 is
    // up; otherwise −e1 is.
    const double right = (a2.cross(a1)).dot(up) > 0 ? 1.0 : -1.0;
    const std::vector<Vector3d> front = {corner(-right, 1, z1),
                                         corner(right, 1, z1),
                                         corner(right, 1, z0),
                                         corner(-right, 1, z0)};
    if (front_material >= 0) {
      const std::vector<Eigen::Vector2f> uv = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      Polygon(front, a2, instance, front_material, &uv);
    } else {
      Polygon(front, a2, instance, material);
    }
    Polygon({corner(-1, -1, z0),
             corner(1, -1, z0),
             corner(1, -1, z1),
             corner(-1, -1, z1)},
            -a2,
            instance,
            material);
    Polygon({corner(1, -1, z0),
             corner(1, 1, z0),
             corner(1, 1, z1),
             corner(1, -1, z1)},
            a1,
            instance,
            material);
    Polygon({corner(-1, -1, z0),
             corner(-1, 1, z0),
             corner(-1, 1, z1),
             corner(-1, -1, z1)},
            -a1,
            instance,
            material);
    Polygon({corner(-1, -1, z1),
             corner(1, -1, z1),
             corner(1, 1, z1),
             corner(-1, 1, z1)},
            up,
            instance,
            material);
    Polygon({corner(-1, -1, z0),
             corner(1, -1, z0),
             corner(1, 1, z0),
             corner(-1, 1, z0)},
            -up,
            instance,
            material);
  }

  // An axis-aligned plan box [lo, hi] × [z0, z1].
  void AlignedBox(const Vector2d& lo,
                  const Vector2d& hi,
                  double z0,
                  double z1,
                  uint32_t instance,
                  int material) {
    Box((lo + hi) / 2,
        Vector2d::UnitX(),
        Vector2d::UnitY(),
        (hi.x() - lo.x()) / 2,
        (hi.y() - lo.y()) / 2,
        z0,
        z1,
        instance,
        material);
  }

  // A vertical cylinder of `kCylinderSides` sides; the sides facing along
  // `front` get the texture projected flat across the diameter.
  void Cylinder(const Vector2d& c,
                const Vector2d& front,
                double radius,
                double z0,
                double z1,
                uint32_t instance,
                int material,
                int front_material) {
    const Vector2d right(-front.y(), front.x());
    std::array<Vector2d, kCylinderSides> ring;
    for (int i = 0; i < kCylinderSides; ++i) {
      // Offset by half a side so that one side faces `front` squarely.
      const double a = 2 * M_PI * (i + 0.5) / kCylinderSides;
      ring[i] = c + radius * (std::cos(a) * front + std::sin(a) * right);
    }
    for (int i = 0; i < kCylinderSides; ++i) {
      const Vector2d& p = ring[i];
      const Vector2d& q = ring[(i + 1) % kCylinderSides];
      const Vector2d mid = (p + q) / 2 - c;
      const Vector3d n = Plan3(mid.normalized(), 0);
      const std::vector<Vector3d> quad = {
          Plan3(p, z1), Plan3(q, z1), Plan3(q, z0), Plan3(p, z0)};
      if (mid.dot(front) > 1e-9 && front_material >= 0) {
        auto u = [&](const Vector2d& x) {
          return static_cast<float>(
              std::clamp(((x - c).dot(right) / radius + 1) / 2, 0.0, 1.0));
        };
        const std::vector<Eigen::Vector2f> uv = {
            {u(p), 0}, {u(q), 0}, {u(q), 1}, {u(p), 1}};
        Polygon(quad, n, instance, front_material, &uv);
      } else {
        Polygon(quad, n, instance, material);
      }
    }
    std::vector<Vector3d> top, bottom;
    for (const Vector2d& p : ring) {
      top.push_back(Plan3(p, z1));
      bottom.push_back(Plan3(p, z0));
    }
    // Caps as fans (convex).
    for (int i = 1; i + 1 < kCylinderSides; ++i) {
      Polygon(
          {top[0], top[i], top[i + 1]}, Vector3d::UnitZ(), instance, material);
      Polygon({bottom[0], bottom[i], bottom[i + 1]},
              -Vector3d::UnitZ(),
              instance,
              material);
    }
  }

  // A mesh in its own frame (x right, y up, z toward the viewer, 1 m
  // footprint) scaled and placed: asset x → plan (cos yaw, sin yaw), asset z →
  // plan (sin yaw, −cos yaw) (the world z = −plan y at yaw 0), asset y → up.
  void Asset(const AssetLibrary::Mesh& asset,
             const scenes::Clutter& item,
             uint32_t instance,
             int material) {
    const double cy = std::cos(item.yaw_rad), sy = std::sin(item.yaw_rad);
    const Vector3d ax(cy, sy, 0), ay(0, 0, 1), az(sy, -cy, 0);
    const Vector3d scale(item.size_m.x(), item.height_m, item.size_m.y());
    auto place = [&](const Eigen::Vector3f& v) {
      return Vector3d(Plan3(item.center_m, 0) + v.x() * scale.x() * ax +
                      v.y() * scale.y() * ay + v.z() * scale.z() * az);
    };
    auto place_normal = [&](const Eigen::Vector3f& n) {
      return Vector3d(n.x() / scale.x() * ax + n.y() / scale.y() * ay +
                      n.z() / scale.z() * az);
    };
    const int nv = static_cast<int>(asset.vertices.size());
    for (const Eigen::Vector3i& t : asset.triangles) {
      if (t.minCoeff() < 0 || t.maxCoeff() >= nv) continue;
      const Vector3d p0 = place(asset.vertices[t[0]]),
                     p1 = place(asset.vertices[t[1]]),
                     p2 = place(asset.vertices[t[2]]);
      Vector3d n = (p1 - p0).cross(p2 - p0);
      if (n.norm() < 1e-12) continue;  // degenerate after scaling
      // Trust the asset's winding unless its normals say otherwise.
      if (asset.normals.size() == asset.vertices.size()) {
        const Vector3d vn = place_normal(asset.normals[t[0]]) +
                            place_normal(asset.normals[t[1]]) +
                            place_normal(asset.normals[t[2]]);
        if (vn.dot(n) < 0) n = -n;
      }
      Polygon({p0, p1, p2}, n, instance, material);
    }
  }

 private:
  SceneMesh& mesh_;
  std::map<std::tuple<Rgb, int, float>, int> material_index_;
};

cv::Mat LabelTexture(const scenes::Sku& sku) {
  auto bgr = [](const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); };
  cv::Mat tex(kLabelHeightPx, kLabelWidthPx, CV_8UC3, bgr(sku.base_color));
  const int y0 = kLabelHeightPx * 3 / 10, y1 = kLabelHeightPx * 7 / 10;
  cv::rectangle(tex,
                cv::Rect(4, y0, kLabelWidthPx - 8, y1 - y0),
                bgr(sku.label_color),
                cv::FILLED);
  // Text in black or white, whichever contrasts with the label block.
  const auto& lc = sku.label_color;
  const double luma = 0.299 * lc[0] + 0.587 * lc[1] + 0.114 * lc[2];
  const cv::Scalar ink =
      luma > 128 ? cv::Scalar(20, 20, 20) : cv::Scalar(245, 245, 245);
  auto put = [&](const std::string& text, int baseline_y, double scale) {
    if (text.empty()) return;
    const std::string s = text.substr(0, 10);
    int base = 0;
    const cv::Size size =
        cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    const int x = std::max(1, (kLabelWidthPx - size.width) / 2);
    cv::putText(tex,
                s,
                {x, baseline_y},
                cv::FONT_HERSHEY_SIMPLEX,
                scale,
                ink,
                1,
                cv::LINE_AA);
  };
  const std::string brand = sku.brand.empty() ? sku.product_type : sku.brand;
  put(brand, y0 + 14, 0.38);
  // The name without the brand prefix, over up to two lines.
  std::string rest = sku.name;
  if (!sku.brand.empty() && rest.rfind(sku.brand, 0) == 0) {
    rest = rest.substr(sku.brand.size());
    rest.erase(0, rest.find_first_not_of(' '));
  }
  const size_t cut = rest.find(' ');
  if (cut != std::string::npos && rest.size() > 10) {
    put(rest.substr(0, cut), y0 + 25, 0.3);
    put(rest.substr(cut + 1), y0 + 35, 0.3);
  } else {
    put(rest, y0 + 27, 0.3);
  }
  return tex;
}

Rgb FixtureColor(scenes::FixtureType type) {
  using scenes::FixtureType;
  switch (type) {
    case FixtureType::kCooler:
    case FixtureType::kFreezer:
      return {215, 222, 228};
    case FixtureType::kCheckout:
      return {90, 90, 100};
    case FixtureType::kRail:
      return {160, 160, 165};
    case FixtureType::kProduceTable:
    case FixtureType::kProduceBin:
      return {140, 100, 60};
    case FixtureType::kRack:
      return {40, 80, 160};
    default:
      return {185, 185, 180};
  }
}

bool Tiered(scenes::FixtureType type) {
  return type == scenes::FixtureType::kProduceTable ||
         type == scenes::FixtureType::kProduceBin;
}

// How far behind the face a level's display surface starts: tiered produce
// displays step back one band per level; shelving is flush.
double LevelSetback(const scenes::Fixture& f, int face, int level) {
  if (!Tiered(f.type) || f.shelf_heights_m.empty()) return 0.0;
  const Vector2d& n = f.faces[face].normal;
  const double depth = std::abs(n.x()) > 0.5 ? f.max_m.x() - f.min_m.x()
                                             : f.max_m.y() - f.min_m.y();
  return depth * level / static_cast<double>(f.shelf_heights_m.size());
}

void AddFixture(MeshBuilder& b, const scenes::Fixture& f, uint32_t instance) {
  const Vector2d lo = f.min_m, hi = f.max_m;
  const Rgb color = FixtureColor(f.type);
  const bool cold = f.type == scenes::FixtureType::kCooler ||
                    f.type == scenes::FixtureType::kFreezer;
  // Coolers are open-front multidecks with a shiny body (no glass pane, so
  // both renderers see the stock).
  const int mat = b.Material(color, -1, cold ? 0.6f : 0.0f);
  if (f.faces.empty() || f.shelf_heights_m.empty()) {
    b.AlignedBox(lo, hi, 0, f.height_m, instance, mat);
    return;
  }
  const double d = kPanelThicknessM;
  if (Tiered(f.type)) {
    // Steps: level i spans a band of the depth from the face, up to its shelf
    // height (the first face defines the stepping direction).
    const Vector2d n = f.faces[0].normal;
    const int levels = static_cast<int>(f.shelf_heights_m.size());
    for (int i = 0; i < levels; ++i) {
      Vector2d blo = lo, bhi = hi;
      const double s0 = LevelSetback(f, 0, i), s1 = LevelSetback(f, 0, i + 1);
      if (n.x() > 0.5) {
        blo.x() = hi.x() - s1, bhi.x() = hi.x() - s0;
      } else if (n.x() < -0.5) {
        blo.x() = lo.x() + s0, bhi.x() = lo.x() + s1;
      } else if (n.y() > 0.5) {
        blo.y() = hi.y() - s1, bhi.y() = hi.y() - s0;
      } else {
        blo.y() = lo.y() + s0, bhi.y() = lo.y() + s1;
      }
      b.AlignedBox(blo, bhi, 0, f.shelf_heights_m[i], instance, mat);
    }
    return;
  }
  // Shelving: plinth up to the bottom level, thin boards at the other levels,
  // a top cap, back panels behind each face and side panels at the ends.
  b.AlignedBox(lo, hi, 0, f.shelf_heights_m[0], instance, mat);
  for (size_t i = 1; i < f.shelf_heights_m.size(); ++i) {
    const double h = f.shelf_heights_m[i];
    b.AlignedBox(lo, hi, h - kBoardThicknessM, h, instance, mat);
  }
  b.AlignedBox(
      lo, hi, f.height_m - kBoardThicknessM, f.height_m, instance, mat);
  // Back panels: midway between opposite faces, else along the far side.
  std::vector<std::pair<Vector2d, Vector2d>> panels;
  auto add_panel = [&](Vector2d plo, Vector2d phi) {
    for (const auto& [a, c] : panels) {
      if ((a - plo).norm() < 1e-6 && (c - phi).norm() < 1e-6) return;
    }
    panels.emplace_back(plo, phi);
    b.AlignedBox(plo, phi, 0, f.height_m, instance, mat);
  };
  for (const scenes::ShelfFace& face : f.faces) {
    const bool along_x = std::abs(face.normal.x()) > 0.5;  // face ⟂ x
    bool opposite = false;
    for (const scenes::ShelfFace& other : f.faces) {
      if (other.normal.dot(face.normal) < -0.5) opposite = true;
    }
    if (along_x) {
      const double x = opposite              ? (lo.x() + hi.x()) / 2
                       : face.normal.x() > 0 ? lo.x() + d / 2
                                             : hi.x() - d / 2;
      add_panel({x - d / 2, lo.y()}, {x + d / 2, hi.y()});
      add_panel({lo.x(), lo.y()}, {hi.x(), lo.y() + d});
      add_panel({lo.x(), hi.y() - d}, {hi.x(), hi.y()});
    } else {
      const double y = opposite              ? (lo.y() + hi.y()) / 2
                       : face.normal.y() > 0 ? lo.y() + d / 2
                                             : hi.y() - d / 2;
      add_panel({lo.x(), y - d / 2}, {hi.x(), y + d / 2});
      add_panel({lo.x(), lo.y()}, {lo.x() + d, hi.y()});
      add_panel({hi.x() - d, lo.y()}, {hi.x(), hi.y()});
    }
  }
}

}  // namespace

Result<SceneMesh> BuildSceneMesh(const scenes::Scene& scene,
                                 const scenes::Catalogue& catalogue,
                                 const AssetLibrary& assets) {
  if (scene.outline_m.size() < 3) {
    return InvalidArgument("BuildSceneMesh: scene outline has " +
                           std::to_string(scene.outline_m.size()) +
                           " points, needs at least 3");
  }
  SceneMesh mesh;
  MeshBuilder b(mesh);

  // Floor, ceiling and walls (the outline is convex: stores are rectangles).
  const double wall_h = scene.wall_height_m;
  const auto& outline = scene.outline_m;
  const int floor_mat = b.Material({170, 165, 155});
  const int wall_mat = b.Material({230, 228, 220});
  const int ceiling_mat = b.Material({240, 240, 240});
  std::vector<Vector3d> floor_poly, ceiling_poly;
  for (const Vector2d& p : outline) {
    floor_poly.push_back(Plan3(p, 0));
    ceiling_poly.push_back(Plan3(p, wall_h));
  }
  for (size_t i = 1; i + 1 < outline.size(); ++i) {
    b.Polygon({floor_poly[0], floor_poly[i], floor_poly[i + 1]},
              Vector3d::UnitZ(),
              kFloorId,
              floor_mat);
    b.Polygon({ceiling_poly[0], ceiling_poly[i], ceiling_poly[i + 1]},
              -Vector3d::UnitZ(),
              kCeilingId,
              ceiling_mat);
  }
  Vector2d centroid = Vector2d::Zero();
  for (const Vector2d& p : outline) centroid += p;
  centroid /= static_cast<double>(outline.size());
  for (size_t i = 0; i < outline.size(); ++i) {
    const Vector2d& p = outline[i];
    const Vector2d& q = outline[(i + 1) % outline.size()];
    Vector2d n(-(q - p).y(), (q - p).x());
    if (n.dot(centroid - p) < 0) n = -n;  // inward, whatever the orientation
    b.Polygon({Plan3(p, 0), Plan3(q, 0), Plan3(q, wall_h), Plan3(p, wall_h)},
              Plan3(n, 0),
              kWallId,
              wall_mat);
  }

  // Fixtures.
  for (size_t f = 0; f < scene.fixtures.size(); ++f) {
    AddFixture(b, scene.fixtures[f], kFixtureIdBase + static_cast<uint32_t>(f));
  }

  // Products: one solid per facing, textures and materials shared per SKU.
  std::map<std::string, size_t> fixture_index;
  for (size_t f = 0; f < scene.fixtures.size(); ++f) {
    fixture_index.emplace(scene.fixtures[f].id, f);
  }
  struct SkuLook {
    int body = 0;
    int front = 0;
  };
  std::map<std::string, SkuLook> looks;
  for (size_t pi = 0; pi < scene.placements.size(); ++pi) {
    const scenes::Placement& p = scene.placements[pi];
    const std::string where = "BuildSceneMesh: placement " +
                              std::to_string(pi) + " (" + p.sku_id + ")";
    const scenes::Sku* sku = catalogue.Find(p.sku_id);
    if (!sku) return NotFound(where + ": SKU not in the catalogue");
    auto fit = fixture_index.find(p.fixture_id);
    if (fit == fixture_index.end()) {
      return NotFound(where + ": unknown fixture \"" + p.fixture_id + "\"");
    }
    const scenes::Fixture& f = scene.fixtures[fit->second];
    if (p.face < 0 || p.face >= static_cast<int>(f.faces.size())) {
      return InvalidArgument(where + ": face " + std::to_string(p.face) +
                             " out of range");
    }
    if (p.level < 0 || p.level >= static_cast<int>(f.shelf_heights_m.size())) {
      return InvalidArgument(where + ": level " + std::to_string(p.level) +
                             " out of range");
    }
    auto look = looks.find(sku->id);
    if (look == looks.end()) {
      const int tex = static_cast<int>(mesh.textures.size());
      mesh.textures.push_back(LabelTexture(*sku));
      // The texture carries the colours; white leaves them unchanged.
      look = looks
                 .emplace(sku->id,
                          SkuLook{b.Material(sku->base_color),
                                  b.Material({255, 255, 255}, tex)})
                 .first;
    }
    const scenes::ShelfFace& face = f.faces[p.face];
    const Vector2d t = (face.b - face.a).normalized();
    const Vector2d n = face.normal.normalized();
    const uint32_t instance = 1 + static_cast<uint32_t>(pi);
    const double z0 = f.shelf_heights_m[p.level];
    const double setback = kProductSetbackM + LevelSetback(f, p.face, p.level);
    const double w = sku->width_m, h = sku->height_m, dep = sku->depth_m;
    for (int k = 0; k < p.facings; ++k) {
      const Vector2d front_c =
          face.a + (p.offset_m + (k + 0.5) * w) * t - setback * n;
      const Vector2d c = front_c - dep / 2 * n;
      switch (sku->packaging) {
        case scenes::Packaging::kCan:
        case scenes::Packaging::kJar:
        case scenes::Packaging::kBottle: {
          const double r = std::min(w, dep) / 2;
          b.Cylinder(front_c - r * n,
                     n,
                     r,
                     z0,
                     z0 + h,
                     instance,
                     look->second.body,
                     look->second.front);
          break;
        }
        case scenes::Packaging::kLoose:
          // A low heap: a squashed base with a smaller mound on top.
          b.Box(c,
                t,
                n,
                w / 2,
                dep / 2,
                z0,
                z0 + 0.6 * h,
                instance,
                look->second.body,
                look->second.front);
          b.Box(c - 0.1 * dep * n,
                t,
                n,
                0.35 * w,
                0.35 * dep,
                z0 + 0.6 * h,
                z0 + h,
                instance,
                look->second.body);
          break;
        default:
          b.Box(c,
                t,
                n,
                w / 2,
                dep / 2,
                z0,
                z0 + h,
                instance,
                look->second.body,
                look->second.front);
      }
    }
  }

  // Clutter.
  for (size_t ci = 0; ci < scene.clutter.size(); ++ci) {
    const scenes::Clutter& c = scene.clutter[ci];
    const uint32_t instance = kClutterIdBase + static_cast<uint32_t>(ci);
    const int mat = b.Material(c.color);
    if (c.type == scenes::ClutterType::kWallSection) {
      const Vector2d along(std::cos(c.yaw_rad), std::sin(c.yaw_rad));
      Vector2d n(-along.y(), along.x());
      if (n.dot(centroid - c.center_m) < 0) n = -n;
      const Vector2d o = c.center_m + kWallSectionGapM * n;
      const Vector2d half = c.size_m.x() / 2 * along;
      const double top = std::min(c.height_m, wall_h);
      b.Polygon({Plan3(o - half, 0),
                 Plan3(o + half, 0),
                 Plan3(o + half, top),
                 Plan3(o - half, top)},
                Plan3(n, 0),
                instance,
                mat);
      continue;
    }
    const AssetLibrary::Mesh* asset =
        assets.Find(std::string(scenes::ClutterTypeName(c.type)));
    if (asset && !asset->triangles.empty()) {
      b.Asset(*asset, c, instance, mat);
    } else {
      const Vector2d e1(std::cos(c.yaw_rad), std::sin(c.yaw_rad));
      b.Box(c.center_m,
            e1,
            Vector2d(-e1.y(), e1.x()),
            c.size_m.x() / 2,
            c.size_m.y() / 2,
            0,
            c.height_m,
            instance,
            mat);
    }
  }

  if (mesh.materials.size() > 65535) {
    return FailedPrecondition(
        "BuildSceneMesh: " + std::to_string(mesh.materials.size()) +
        " materials exceed the uint16 material index");
  }
  return mesh;
}

}  // namespace gist::generators
