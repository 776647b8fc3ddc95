// ColorRenderer: OSMesa (llvmpipe) rasterisation of a SceneMesh.
//
// Everything the GL needs is built once at Create, so a frame is ONE pass of
// a handful of draw calls whatever the number of materials and textures:
//  * Geometry: an indexed vertex buffer (position, uv, shade, id) with one
//    vertex per (mesh vertex, material, instance). The lighting is static in
//    the world (Lambert from a fixed overhead key light and a fill light, plus
//    ambient), so each vertex's shade = material colour × light is baked on
//    the CPU (float) and interpolated.
//  * Draws: all untextured triangles in one draw (a shader without texture
//    fetch: floor, walls, fixtures, most of the screen), then one draw per
//    texture atlas, each split in two: products and fixtures with back faces
//    culled (closed solids, see CullsBackFaces), structure and clutter
//    two-sided. Each draw is cut into runs of 128 triangles with their
//    bounding boxes; per frame one glMultiDrawElements issues the runs whose
//    box meets the view frustum (a skipped run has no fragment, so the image
//    does not change), and llvmpipe shades only their vertices. The label
//    textures are shelf-packed into a few 2048×2048 RGB atlases (672 tiles of
//    64×96 each); a textured vertex's uv is remapped into its tile with a
//    half-texel inset (uv 0 / 1 land on the centres of the tile's edge texels),
//    which with GL_LINEAR and no mipmaps reproduces clamp-to-edge and never
//    samples a neighbouring tile.
//  * Ids: the same pass writes, through a second colour attachment of an FBO
//    (colour RGBA8, ids RGBA8, depth 24), the instance id as 24-bit RGB,
//    unlit, without blending or dithering, so every covered pixel decodes
//    exactly and ids always agree with the colour's visibility.
//  * Motion blur (image space, not N re-renders): the sharp colour and the
//    depth buffer (converted to metric z with the projection's near/far) are
//    read back. Each pixel is unprojected with K and z, carried by
//    previous_T_current into the previous camera and projected with K: that
//    is where its point was at the start of the exposure; motion = current −
//    previous position. Background pixels (nothing drawn) take the motion of
//    the nearest drawn pixel in their row (left on ties; zero if the row is
//    empty), points behind the previous camera get zero. A gather has to tap
//    along +motion: at exposure time s (0 = now, 1 = start) pixel x shows
//    what the sharp image now has at x + s·motion (for locally uniform
//    motion). Tapping towards the previous position instead would mirror the
//    streaks. The output averages blur_samples nearest taps (rounded,
//    clamped to the image) at the midpoints of equal slices of the exposure,
//    s = (i + 0.5) / blur_samples, summed in integers and rounded: it is
//    deterministic, and a pixel moving less than half a pixel is reproduced
//    exactly. blur_samples = 1 or identical poses return the sharp image
//    itself. Single-threaded (the caller runs one renderer per thread), but
//    branch-free where it can be so GCC vectorises it: the motion field, and
//    per row and tap slice the tap positions and the sums, with only the
//    gather scalar; the average is a multiply by the exact reciprocal.
//
// The projection reproduces the pinhole K exactly: a camera point (x, y, z)
// (OpenCV axes) lands on the centre of pixel (fx·x/z + cx, fy·y/z + cy) of the
// returned image (row 0 = top).

// The GL 2.0+ entry points (shaders, buffers) are exported by libOSMesa.
// osmesa.h includes GL/gl.h, which must precede GL/glext.h.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
// (keep this order)
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "gist/common/json_reader.h"
#include "gist/generators/renderer.h"

namespace gist::generators {
namespace {

// Mesa's global state (dispatch tables, the llvmpipe screen) is touched when a
// context is created, made current, draws and is destroyed: those steps run
// one thread at a time (`gist render` has a renderer per worker).
std::mutex& MesaGlobalMutex() {
  static std::mutex mu;
  return mu;
}

constexpr double kNearM = 0.05;
constexpr double kFarM = 50.0;
constexpr int kMaxBlurSamples = 64;
constexpr int kMaxImageSide = 16384;
constexpr uint32_t kMaxInstanceId = (1u << 24) - 1;

// Light directions in the world (+y up), pointing toward the light. The key
// light hangs overhead (light travelling along world −y); the fill comes from
// above and to the side so that vertical faces (product fronts) facing it are
// lit beyond ambient. Weights sum to 1 so a surface never exceeds its colour.
constexpr float kKeyWeight = 0.6f;
constexpr float kFillWeight = 0.4f;
const Eigen::Vector3f kKeyToLight(0.0f, 1.0f, 0.0f);
const Eigen::Vector3f kFillToLight =
    Eigen::Vector3f(0.35f, 0.45f, 0.82f).normalized();

constexpr int kAtlasSide = 2048;
// Triangles per frustum-culling chunk (see Draw).
constexpr size_t kChunkTriangles = 128;

// One pass writes both images (two colour attachments of an FBO): the shaded
// colour to gl_FragData[0] and the instance id as 24-bit RGB to
// gl_FragData[1].
const char* const kVertexShader = R"(#version 120
uniform mat4 u_mvp;
attribute vec3 a_position;
attribute vec2 a_uv;
attribute vec3 a_shade;
attribute vec4 a_id;
varying vec2 v_uv;
varying vec3 v_shade;
varying vec4 v_id;
void main() {
  v_uv = a_uv;
  v_shade = a_shade;
  v_id = a_id;
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

const char* const kTexturedFragmentShader = R"(#version 120
uniform sampler2D u_texture;
varying vec2 v_uv;
varying vec3 v_shade;
varying vec4 v_id;
void main() {
  gl_FragData[0] = vec4(v_shade * texture2D(u_texture, v_uv).rgb, 1.0);
  gl_FragData[1] = v_id;
}
)";

// Untextured materials skip the texture fetch (most of the screen: floor,
// walls, fixtures), which llvmpipe pays for per fragment.
const char* const kPlainFragmentShader = R"(#version 120
varying vec2 v_uv;
varying vec3 v_shade;
varying vec4 v_id;
void main() {
  gl_FragData[0] = vec4(v_shade, 1.0);
  gl_FragData[1] = v_id;
}
)";

// Attribute locations (bound before linking).
constexpr GLuint kPositionAttrib = 0;
constexpr GLuint kUvAttrib = 1;
constexpr GLuint kShadeAttrib = 2;
constexpr GLuint kIdAttrib = 3;

struct Vertex {
  float position[3];
  float uv[2];     // atlas coordinates (0 when untextured)
  float shade[3];  // material colour × light, RGB in [0, 1]
  uint8_t id[4];  // instance id: R = bits 16–23, G = 8–15, B = 0–7; A = 255
};
static_assert(sizeof(Vertex) == 36);
// The blur reads RGBA pixels as little-endian 32-bit words (R in bits 0–7).
static_assert(std::endian::native == std::endian::little);

// c ? x : y on the bits, which GCC vectorises (a ?: on floats that were
// computed for every lane is kept as control flow under -ftrapping-math).
// For the same reason the vectorised loops compare with the quiet
// std::isgreater & co., which equal > & co. on numbers.
inline float Blend(bool c, float x, float y) {
  const uint32_t m = c ? ~0u : 0u;
  return std::bit_cast<float>((std::bit_cast<uint32_t>(x) & m) |
                              (std::bit_cast<uint32_t>(y) & ~m));
}

// A vertex of the buffer: a mesh vertex as used by one material and instance.
struct VertexKey {
  uint32_t vertex;
  uint32_t instance;
  uint16_t material;
  bool operator==(const VertexKey&) const = default;
};
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    uint64_t h =
        (uint64_t{k.vertex} << 32) ^ (uint64_t{k.instance} << 8) ^ k.material;
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    return static_cast<size_t>(h);
  }
};

// Where a texture lives in the atlases.
struct AtlasTile {
  int atlas = 0;
  int x = 0;  // top-left texel
  int y = 0;
  int width = 0;
  int height = 0;
};

// Shelf packing in texture order (deterministic): tiles left to right on a
// shelf as tall as its tallest tile, shelves top to bottom, a new atlas when
// one is full. A texture larger than `side` gets an atlas of its own.
// Returns the tiles and each atlas's used size.
void PackAtlases(const std::vector<cv::Mat>& textures,
                 int side,
                 std::vector<AtlasTile>* tiles,
                 std::vector<cv::Size>* atlas_sizes) {
  tiles->assign(textures.size(), AtlasTile{});
  atlas_sizes->clear();
  int shelf_x = 0, shelf_y = 0, shelf_h = 0;
  int current = -1;  // atlas being filled
  for (size_t i = 0; i < textures.size(); ++i) {
    const int w = textures[i].cols;
    const int h = textures[i].rows;
    AtlasTile& tile = (*tiles)[i];
    tile.width = w;
    tile.height = h;
    if (w > side || h > side) {
      tile.atlas = static_cast<int>(atlas_sizes->size());
      atlas_sizes->emplace_back(w, h);
      continue;  // `current` keeps filling
    }
    if (current >= 0 && shelf_x + w > side) {  // next shelf
      shelf_y += shelf_h;
      shelf_x = 0;
      shelf_h = 0;
    }
    if (current < 0 || shelf_y + h > side) {  // next atlas
      current = static_cast<int>(atlas_sizes->size());
      atlas_sizes->emplace_back(0, 0);
      shelf_x = shelf_y = shelf_h = 0;
    }
    tile.atlas = current;
    tile.x = shelf_x;
    tile.y = shelf_y;
    shelf_x += w;
    shelf_h = std::max(shelf_h, h);
    cv::Size& used = (*atlas_sizes)[static_cast<size_t>(current)];
    used.width = std::max(used.width, shelf_x);
    used.height = std::max(used.height, shelf_y + h);
  }
}

std::string Hex(unsigned value) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "0x%04x", value);
  return buffer;
}

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", v);
  return buffer;
}

Status CheckGl(const char* what) {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return Ok();
  // Drain the remaining flags so the next check starts clean.
  while (glGetError() != GL_NO_ERROR) {
  }
  return FailedPrecondition(std::string("ColorRenderer: GL error ") +
                            Hex(error) + " " + what);
}

Result<GLuint> CompileShader(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  if (shader == 0) return FailedPrecondition("ColorRenderer: glCreateShader");
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    return FailedPrecondition(std::string("ColorRenderer: shader: ") + log);
  }
  return shader;
}

Result<GLuint> LinkProgram(
    const char* vertex_source,
    const char* fragment_source,
    const std::vector<std::pair<GLuint, const char*>>& attributes) {
  GIST_ASSIGN_OR_RETURN(GLuint vs,
                        CompileShader(GL_VERTEX_SHADER, vertex_source));
  auto fs = CompileShader(GL_FRAGMENT_SHADER, fragment_source);
  if (!fs) {
    glDeleteShader(vs);
    return std::unexpected(fs.error());
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, *fs);
  for (const auto& [location, name] : attributes) {
    glBindAttribLocation(program, location, name);
  }
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(*fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    glDeleteProgram(program);
    return FailedPrecondition(std::string("ColorRenderer: link: ") + log);
  }
  return program;
}

Status ValidateIntrinsics(const capture::Intrinsics& K) {
  const auto fail = [](const std::string& field, double v, const char* what) {
    return InvalidArgument("ColorRenderer: intrinsics." + field + " = " +
                           Num(v) + ": " + what);
  };
  if (K.width < 1 || K.width > kMaxImageSide) {
    return fail("width", K.width, "must be in [1, 16384]");
  }
  if (K.height < 1 || K.height > kMaxImageSide) {
    return fail("height", K.height, "must be in [1, 16384]");
  }
  if (!(std::isfinite(K.fx) && K.fx > 0)) {
    return fail("fx", K.fx, "must be > 0");
  }
  if (!(std::isfinite(K.fy) && K.fy > 0)) {
    return fail("fy", K.fy, "must be > 0");
  }
  if (!std::isfinite(K.cx)) return fail("cx", K.cx, "must be finite");
  if (!std::isfinite(K.cy)) return fail("cy", K.cy, "must be finite");
  return Ok();
}

Status ValidateMesh(const SceneMesh& mesh) {
  const size_t nv = mesh.vertices.size();
  const size_t nt = mesh.triangles.size();
  const auto fail = [](const std::string& what) {
    return InvalidArgument("ColorRenderer: mesh." + what);
  };
  if (mesh.normals.size() != nv) {
    return fail("normals: " + std::to_string(mesh.normals.size()) + " for " +
                std::to_string(nv) + " vertices");
  }
  if (!mesh.uvs.empty() && mesh.uvs.size() != nv) {
    return fail("uvs: " + std::to_string(mesh.uvs.size()) + " for " +
                std::to_string(nv) + " vertices (must match or be empty)");
  }
  if (mesh.triangle_instance.size() != nt) {
    return fail(
        "triangle_instance: " + std::to_string(mesh.triangle_instance.size()) +
        " for " + std::to_string(nt) + " triangles");
  }
  if (mesh.triangle_material.size() != nt) {
    return fail(
        "triangle_material: " + std::to_string(mesh.triangle_material.size()) +
        " for " + std::to_string(nt) + " triangles");
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!mesh.vertices[v].allFinite()) {
      return fail("vertices[" + std::to_string(v) + "]: not finite");
    }
  }
  for (size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] < 0 || static_cast<size_t>(tri[k]) >= nv) {
        return fail("triangles[" + std::to_string(t) + "] = vertex " +
                    std::to_string(tri[k]) + ": out of range (" +
                    std::to_string(nv) + " vertices)");
      }
    }
    if (mesh.triangle_material[t] >= mesh.materials.size()) {
      return fail("triangle_material[" + std::to_string(t) +
                  "] = " + std::to_string(mesh.triangle_material[t]) +
                  ": out of range (" + std::to_string(mesh.materials.size()) +
                  " materials)");
    }
    if (mesh.triangle_instance[t] > kMaxInstanceId) {
      return fail("triangle_instance[" + std::to_string(t) +
                  "] = " + std::to_string(mesh.triangle_instance[t]) +
                  ": does not fit in 24 bits");
    }
  }
  for (size_t m = 0; m < mesh.materials.size(); ++m) {
    const int texture = mesh.materials[m].texture;
    if (texture < -1 || texture >= static_cast<int>(mesh.textures.size())) {
      return fail("materials[" + std::to_string(m) + "].texture = " +
                  std::to_string(texture) + ": out of range (" +
                  std::to_string(mesh.textures.size()) + " textures)");
    }
    if (texture >= 0 && mesh.uvs.empty()) {
      return fail("materials[" + std::to_string(m) +
                  "] is textured but the mesh has no uvs");
    }
  }
  for (size_t i = 0; i < mesh.textures.size(); ++i) {
    const cv::Mat& tex = mesh.textures[i];
    if (tex.empty() || tex.type() != CV_8UC3) {
      return fail("textures[" + std::to_string(i) +
                  "]: must be a non-empty CV_8UC3 image");
    }
  }
  return Ok();
}

// OpenGL projection from pinhole intrinsics (see the file comment). Acts on
// GL camera coordinates (x right, y up, looking along −z).
Eigen::Matrix4d ProjectionFromIntrinsics(const capture::Intrinsics& K) {
  const double w = K.width;
  const double h = K.height;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  // Pixel u's centre is at window x = u + 0.5; the image row v is GL row
  // h − 1 − v (the read-back is flipped), whose centre is at y = h − v − 0.5.
  P(0, 0) = 2.0 * K.fx / w;
  P(0, 2) = 1.0 - 2.0 * (K.cx + 0.5) / w;
  P(1, 1) = 2.0 * K.fy / h;
  P(1, 2) = 2.0 * (K.cy + 0.5) / h - 1.0;
  P(2, 2) = -(kFarM + kNearM) / (kFarM - kNearM);
  P(2, 3) = -2.0 * kFarM * kNearM / (kFarM - kNearM);
  P(3, 2) = -1.0;
  return P;
}

// Products and fixtures are closed solids wound counter-clockwise seen from
// outside (scene_mesh.h), so their back faces are never visible and are
// culled: on paper-grocery that halves the fragments llvmpipe rasterises and
// depth-tests (depth complexity 5.5–9.5 → 3.2–5.3 per pixel along the walk).
// Structure and clutter (assets need not be closed) stay two-sided.
bool CullsBackFaces(uint32_t instance_id) {
  return instance_id >= 1 && instance_id < kClutterIdBase;
}

bool IsFinite(const Eigen::Isometry3d& pose) {
  return pose.matrix().allFinite();
}

class OsMesaColorRenderer final : public ColorRenderer {
 public:
  OsMesaColorRenderer(const capture::Intrinsics& K, const ColorOptions& options)
      : K_(K),
        options_(options),
        framebuffer_(static_cast<size_t>(K.width) * K.height * 4),
        projection_(ProjectionFromIntrinsics(K)) {}

  ~OsMesaColorRenderer() override {
    if (context_ == nullptr) return;
    std::lock_guard lock(MesaGlobalMutex());
    // Objects die with the (unshared) context; unbind first if it is current
    // on this thread so no dangling current context remains.
    if (OSMesaGetCurrentContext() == context_) {
      OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    }
    OSMesaDestroyContext(context_);
  }

  Status Init(const SceneMesh& mesh) {
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (context_ == nullptr) {
      return FailedPrecondition("ColorRenderer: OSMesaCreateContextExt failed");
    }
    GIST_RETURN_IF_ERROR(MakeCurrent());
    const char* version =
        reinterpret_cast<const char*>(glGetString(GL_VERSION));
    if (version == nullptr || std::atoi(version) < 3) {
      return FailedPrecondition(
          std::string("ColorRenderer: OpenGL >= 3.0 needed, got ") +
          (version != nullptr ? version : "none"));
    }
    for (int textured = 0; textured < 2; ++textured) {
      GIST_ASSIGN_OR_RETURN(
          programs_[textured].program,
          LinkProgram(kVertexShader,
                      textured ? kTexturedFragmentShader : kPlainFragmentShader,
                      {{kPositionAttrib, "a_position"},
                       {kUvAttrib, "a_uv"},
                       {kShadeAttrib, "a_shade"},
                       {kIdAttrib, "a_id"}}));
      Program& p = programs_[textured];
      p.mvp = glGetUniformLocation(p.program, "u_mvp");
      if (textured) {
        glUseProgram(p.program);
        glUniform1i(glGetUniformLocation(p.program, "u_texture"), 0);
      }
    }
    glUseProgram(0);
    GIST_RETURN_IF_ERROR(CheckGl("creating shaders"));

    GIST_RETURN_IF_ERROR(CreateFramebuffer());
    std::vector<AtlasTile> tiles;
    GIST_RETURN_IF_ERROR(UploadAtlases(mesh, &tiles));
    GIST_RETURN_IF_ERROR(UploadGeometry(mesh, tiles));

    glDisable(GL_DITHER);
    glDisable(GL_BLEND);
    glCullFace(GL_BACK);  // enabled per draw (see CullsBackFaces)
    glFrontFace(GL_CCW);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glViewport(0, 0, K_.width, K_.height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    return CheckGl("setting up state");
  }

  Status Render(const Eigen::Isometry3d& previous_world_T_camera,
                const Eigen::Isometry3d& world_T_camera,
                cv::Mat* rgb,
                cv::Mat* instance_ids) override {
    if (!IsFinite(previous_world_T_camera) || !IsFinite(world_T_camera)) {
      return InvalidArgument("ColorRenderer::Render: pose is not finite");
    }
    if (rgb == nullptr && instance_ids == nullptr) return Ok();
    // One thread draws at a time. Two contexts drawing at once on
    // different threads crashed inside llvmpipe (Debian 12's Mesa 22.3),
    // now and then and only under load: a core dump of
    // `gist bench --preset ci-small --every 60 --stop-after render` had one
    // worker faulting in OSMesa's draw while the other waited on a Mesa
    // lock (2 crashes in 18 runs, three benches at once on 2 cores).
    // llvmpipe rasterises on its own threads, so colour still uses the
    // cores; depth (Embree) still runs on every worker at once.
    std::lock_guard lock(MesaGlobalMutex());
    GIST_RETURN_IF_ERROR(MakeCurrent());
    const bool same_pose =
        (previous_world_T_camera.matrix() - world_T_camera.matrix())
            .cwiseAbs()
            .maxCoeff() <= 1e-12;
    const int samples = same_pose ? 1 : options_.blur_samples;
    // One pass at the current pose gives the sharp colour, the ids and the
    // depth the blur needs.
    Draw(world_T_camera);
    if (rgb != nullptr) {
      ReadBack(GL_COLOR_ATTACHMENT0, &color_readback_);
      if (samples > 1) ReadDepth();
    }
    if (instance_ids != nullptr) {
      ReadBack(GL_COLOR_ATTACHMENT1, &id_readback_);
    }
    GIST_RETURN_IF_ERROR(CheckGl("rendering"));
    if (rgb != nullptr) {
      if (samples == 1) {
        cv::cvtColor(color_readback_, converted_, cv::COLOR_RGBA2BGR);
        cv::flip(converted_, *rgb, 0);
      } else {
        Blur(previous_world_T_camera, world_T_camera, samples, rgb);
      }
    }
    if (instance_ids != nullptr) DecodeIds(instance_ids);
    return Ok();
  }

 private:
  struct Program {
    GLuint program = 0;
    GLint mvp = -1;
  };
  struct DrawCall {
    GLuint texture = 0;                       // 0: untextured
    bool cull = false;                        // back faces culled
    size_t first_chunk = 0, chunk_count = 0;  // in chunks_
  };
  // A run of triangles of one draw and its bounding box (world frame).
  struct Chunk {
    Eigen::AlignedBox3f box;
    size_t first = 0;  // index offset
    GLsizei count = 0;
  };

  Status MakeCurrent() {
    if (!OSMesaMakeCurrent(context_,
                           framebuffer_.data(),
                           GL_UNSIGNED_BYTE,
                           K_.width,
                           K_.height)) {
      return FailedPrecondition("ColorRenderer: OSMesaMakeCurrent failed");
    }
    return Ok();
  }

  // The render target: colour (RGBA8), ids (RGBA8) and depth (24 bit)
  // renderbuffers of K's size, bound for the context's lifetime.
  Status CreateFramebuffer() {
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    if (K_.width > max_size || K_.height > max_size) {
      return InvalidArgument(
          "ColorRenderer: image " + std::to_string(K_.width) + "×" +
          std::to_string(K_.height) + " exceeds GL_MAX_RENDERBUFFER_SIZE " +
          std::to_string(max_size));
    }
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenRenderbuffers(3, renderbuffers_);
    const GLenum formats[3] = {GL_RGBA8, GL_RGBA8, GL_DEPTH_COMPONENT24};
    const GLenum attachments[3] = {
        GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_DEPTH_ATTACHMENT};
    for (int i = 0; i < 3; ++i) {
      glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[i]);
      glRenderbufferStorage(GL_RENDERBUFFER, formats[i], K_.width, K_.height);
      glFramebufferRenderbuffer(
          GL_FRAMEBUFFER, attachments[i], GL_RENDERBUFFER, renderbuffers_[i]);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, 0);
    glDrawBuffers(2, attachments);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      return FailedPrecondition("ColorRenderer: framebuffer incomplete: " +
                                Hex(status));
    }
    return CheckGl("creating the framebuffer");
  }

  // Packs the label textures into atlases (see the file comment) and uploads
  // them; `tiles` says where each texture went.
  Status UploadAtlases(const SceneMesh& mesh, std::vector<AtlasTile>* tiles) {
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    for (size_t i = 0; i < mesh.textures.size(); ++i) {
      const cv::Mat& source = mesh.textures[i];
      if (source.cols > max_size || source.rows > max_size) {
        return InvalidArgument(
            "ColorRenderer: mesh.textures[" + std::to_string(i) + "]: " +
            std::to_string(source.cols) + "×" + std::to_string(source.rows) +
            " exceeds GL_MAX_TEXTURE_SIZE " + std::to_string(max_size));
      }
    }
    PackAtlases(
        mesh.textures, std::min(kAtlasSide, max_size), tiles, &atlas_sizes_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    atlases_.assign(atlas_sizes_.size(), 0);
    if (!atlases_.empty()) {
      glGenTextures(static_cast<GLsizei>(atlases_.size()), atlases_.data());
    }
    for (size_t a = 0; a < atlas_sizes_.size(); ++a) {
      cv::Mat atlas(atlas_sizes_[a], CV_8UC3, cv::Scalar::all(0));
      for (size_t i = 0; i < mesh.textures.size(); ++i) {
        const AtlasTile& t = (*tiles)[i];
        if (static_cast<size_t>(t.atlas) != a) continue;
        mesh.textures[i].copyTo(atlas(cv::Rect(t.x, t.y, t.width, t.height)));
      }
      glBindTexture(GL_TEXTURE_2D, atlases_[a]);
      // No mipmaps: their box filter would mix neighbouring tiles beyond the
      // half-texel inset.
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      // Row 0 of the image is texture row t = 0, so uv (0, 0) is the image's
      // top-left corner; GL_BGR does the BGR → RGB swizzle.
      glTexImage2D(GL_TEXTURE_2D,
                   0,
                   GL_RGB8,
                   atlas.cols,
                   atlas.rows,
                   0,
                   GL_BGR,
                   GL_UNSIGNED_BYTE,
                   atlas.data);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    return CheckGl("uploading texture atlases");
  }

  Status UploadGeometry(const SceneMesh& mesh,
                        const std::vector<AtlasTile>& tiles) {
    const size_t nv = mesh.vertices.size();
    const size_t nt = mesh.triangles.size();
    const float ambient = static_cast<float>(options_.ambient);
    std::vector<float> light(nv);
    for (size_t v = 0; v < nv; ++v) {
      const Eigen::Vector3f& raw = mesh.normals[v];
      const float norm = raw.norm();
      const Eigen::Vector3f n =
          norm > 0.0f ? Eigen::Vector3f(raw / norm) : Eigen::Vector3f::Zero();
      const float diffuse = kKeyWeight * std::max(n.dot(kKeyToLight), 0.0f) +
                            kFillWeight * std::max(n.dot(kFillToLight), 0.0f);
      light[v] = std::clamp(ambient + (1.0f - ambient) * diffuse, 0.0f, 1.0f);
    }

    // Groups: 2 · (0 = untextured, 1 + a = atlas a) + (0: back faces culled,
    // 1: two-sided; see CullsBackFaces). Within a group triangles keep the
    // mesh order (deterministic).
    const size_t groups = 2 * (1 + atlases_.size());
    std::vector<std::vector<uint32_t>> group_indices(groups);
    std::vector<Vertex> vertices;
    vertices.reserve(nv);
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> index_of;
    index_of.reserve(nv * 2);
    for (size_t t = 0; t < nt; ++t) {
      const uint16_t m = mesh.triangle_material[t];
      const uint32_t id = mesh.triangle_instance[t];
      const SceneMesh::Material& material = mesh.materials[m];
      const AtlasTile* tile =
          material.texture >= 0 ? &tiles[static_cast<size_t>(material.texture)]
                                : nullptr;
      const size_t texture_group =
          tile != nullptr ? 1 + static_cast<size_t>(tile->atlas) : 0;
      std::vector<uint32_t>& out =
          group_indices[2 * texture_group + (CullsBackFaces(id) ? 0 : 1)];
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = static_cast<uint32_t>(mesh.triangles[t][c]);
        const auto [it, inserted] = index_of.try_emplace(
            VertexKey{v, id, m}, static_cast<uint32_t>(vertices.size()));
        if (inserted) {
          const Eigen::Vector3f& p = mesh.vertices[v];
          Vertex vertex{{p.x(), p.y(), p.z()},
                        {0.0f, 0.0f},
                        {},
                        {static_cast<uint8_t>((id >> 16) & 0xff),
                         static_cast<uint8_t>((id >> 8) & 0xff),
                         static_cast<uint8_t>(id & 0xff),
                         255}};
          for (int k = 0; k < 3; ++k) {
            vertex.shade[k] =
                static_cast<float>(material.color[k]) / 255.0f * light[v];
          }
          if (tile != nullptr) {
            // Half-texel inset: uv 0 → centre of the tile's first texel, uv 1
            // → centre of its last (clamp-to-edge within the tile).
            const cv::Size size =
                atlas_sizes_[static_cast<size_t>(tile->atlas)];
            const Eigen::Vector2f uv =
                mesh.uvs[v].cwiseMax(0.0f).cwiseMin(1.0f);
            vertex.uv[0] = (static_cast<float>(tile->x) + 0.5f +
                            uv.x() * static_cast<float>(tile->width - 1)) /
                           static_cast<float>(size.width);
            vertex.uv[1] = (static_cast<float>(tile->y) + 0.5f +
                            uv.y() * static_cast<float>(tile->height - 1)) /
                           static_cast<float>(size.height);
          }
          vertices.push_back(vertex);
        }
        out.push_back(it->second);
      }
    }
    std::vector<uint32_t> indices;
    indices.reserve(nt * 3);
    draws_.clear();
    chunks_.clear();
    for (size_t g = 0; g < groups; ++g) {
      const std::vector<uint32_t>& group = group_indices[g];
      if (group.empty()) continue;
      const size_t texture_group = g / 2;
      DrawCall draw;
      draw.texture = texture_group == 0 ? 0 : atlases_[texture_group - 1];
      draw.cull = g % 2 == 0;
      draw.first_chunk = chunks_.size();
      // Runs of kChunkTriangles consecutive triangles (the mesh is built
      // object by object, so a run is compact in space) with their boxes.
      for (size_t i = 0; i < group.size(); i += 3 * kChunkTriangles) {
        const size_t end = std::min(group.size(), i + 3 * kChunkTriangles);
        Chunk chunk;
        chunk.first = indices.size() + i;
        chunk.count = static_cast<GLsizei>(end - i);
        for (size_t k = i; k < end; ++k) {
          chunk.box.extend(Eigen::Vector3f(vertices[group[k]].position));
        }
        chunks_.push_back(chunk);
      }
      draw.chunk_count = chunks_.size() - draw.first_chunk;
      draws_.push_back(draw);
      indices.insert(indices.end(), group.begin(), group.end());
    }

    GLuint buffers[2] = {};
    glGenBuffers(2, buffers);
    vbo_ = buffers[0];
    ibo_ = buffers[1];
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(vertices.size() * sizeof(Vertex)),
                 vertices.data(),
                 GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)),
                 indices.data(),
                 GL_STATIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    return CheckGl("uploading geometry");
  }

  Eigen::Matrix4f Mvp(const Eigen::Isometry3d& world_T_camera) const {
    // OpenCV camera (x right, y down, z forward) → GL camera (y up, −z fwd).
    const Eigen::Matrix4d cv_to_gl =
        Eigen::Vector4d(1.0, -1.0, -1.0, 1.0).asDiagonal();
    const Eigen::Matrix4d camera_T_world = world_T_camera.inverse().matrix();
    return (projection_ * cv_to_gl * camera_T_world).cast<float>();
  }

  static const void* Offset(size_t bytes) {
    return reinterpret_cast<const void*>(bytes);
  }

  // False only if the box is certainly outside the clip volume: all eight
  // corners beyond one of its planes (with a relative margin of 1e-4 for
  // rounding), which the convex box then is as a whole.
  static bool InFrustum(const Eigen::Matrix4f& mvp,
                        const Eigen::AlignedBox3f& box) {
    unsigned outside_all = 0x3f;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3f p =
          box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(corner));
      const Eigen::Vector4f c = mvp * p.homogeneous();
      const float w = c.w() + 1e-4f * std::abs(c.w());
      const unsigned out = (c.x() < -w ? 1u : 0u) | (c.x() > w ? 2u : 0u) |
                           (c.y() < -w ? 4u : 0u) | (c.y() > w ? 8u : 0u) |
                           (c.z() < -w ? 16u : 0u) | (c.z() > w ? 32u : 0u);
      outside_all &= out;
      if (outside_all == 0) return true;
    }
    return false;
  }

  // Colour and ids in one pass: the untextured draw, then one per atlas.
  void Draw(const Eigen::Isometry3d& world_T_camera) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);  // black, id 0
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (draws_.empty()) return;
    const Eigen::Matrix4f mvp = Mvp(world_T_camera);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
    const GLuint attribs[4] = {
        kPositionAttrib, kUvAttrib, kShadeAttrib, kIdAttrib};
    for (GLuint a : attribs) glEnableVertexAttribArray(a);
    glVertexAttribPointer(kPositionAttrib,
                          3,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(Vertex),
                          Offset(offsetof(Vertex, position)));
    glVertexAttribPointer(kUvAttrib,
                          2,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(Vertex),
                          Offset(offsetof(Vertex, uv)));
    glVertexAttribPointer(kShadeAttrib,
                          3,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(Vertex),
                          Offset(offsetof(Vertex, shade)));
    glVertexAttribPointer(kIdAttrib,
                          4,
                          GL_UNSIGNED_BYTE,
                          GL_TRUE,
                          sizeof(Vertex),
                          Offset(offsetof(Vertex, id)));
    glActiveTexture(GL_TEXTURE0);
    int current = -1;
    for (const DrawCall& draw : draws_) {
      if (draw.cull) {
        glEnable(GL_CULL_FACE);
      } else {
        glDisable(GL_CULL_FACE);
      }
      const int textured = draw.texture != 0 ? 1 : 0;
      if (textured != current) {
        current = textured;
        glUseProgram(programs_[textured].program);
        glUniformMatrix4fv(programs_[textured].mvp, 1, GL_FALSE, mvp.data());
      }
      if (textured) glBindTexture(GL_TEXTURE_2D, draw.texture);
      // The chunks whose box is in the view frustum, adjacent ones merged,
      // in one call. A skipped chunk has no fragment, so the image is the
      // same; llvmpipe then shades only the vertices of visible chunks.
      range_offsets_.clear();
      range_counts_.clear();
      size_t run_end = 0;
      for (size_t c = draw.first_chunk; c < draw.first_chunk + draw.chunk_count;
           ++c) {
        const Chunk& chunk = chunks_[c];
        if (!InFrustum(mvp, chunk.box)) continue;
        if (!range_counts_.empty() && run_end == chunk.first) {
          range_counts_.back() += chunk.count;
        } else {
          range_offsets_.push_back(Offset(chunk.first * sizeof(uint32_t)));
          range_counts_.push_back(chunk.count);
        }
        run_end = chunk.first + static_cast<size_t>(chunk.count);
      }
      if (range_counts_.empty()) continue;
      glMultiDrawElements(GL_TRIANGLES,
                          range_counts_.data(),
                          GL_UNSIGNED_INT,
                          range_offsets_.data(),
                          static_cast<GLsizei>(range_counts_.size()));
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    for (GLuint a : attribs) glDisableVertexAttribArray(a);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    glUseProgram(0);
  }

  // Reads a colour attachment (bottom row first) as RGBA.
  void ReadBack(GLenum attachment, cv::Mat* out) {
    out->create(K_.height, K_.width, CV_8UC4);
    glReadBuffer(attachment);
    glReadPixels(
        0, 0, K_.width, K_.height, GL_RGBA, GL_UNSIGNED_BYTE, out->data);
  }

  // Reads the depth buffer (bottom row first) into depth_ as metric z along
  // the optical axis; pixels where nothing was drawn (window depth 1) get 0.
  void ReadDepth() {
    depth_.create(K_.height, K_.width, CV_32FC1);
    glReadPixels(
        0, 0, K_.width, K_.height, GL_DEPTH_COMPONENT, GL_FLOAT, depth_.data);
    // Window depth d → NDC z_n = 2d − 1 → eye z = 2fn / (f + n − z_n (f − n))
    // (the inverse of ProjectionFromIntrinsics).
    const float n = static_cast<float>(kNearM);
    const float f = static_cast<float>(kFarM);
    float* __restrict z = depth_.ptr<float>(0);
    const size_t count = depth_.total();
    for (size_t i = 0; i < count; ++i) {
      const float d = z[i];
      const float eye_z = 2.0f * f * n / (f + n - (2.0f * d - 1.0f) * (f - n));
      z[i] = Blend(std::isgreaterequal(d, 1.0f), 0.0f, eye_z);
    }
  }

  // Image-space motion blur of color_readback_ (sharp RGBA, GL rows) into
  // `rgb` (BGR, image rows) using depth_; see the file comment.
  void Blur(const Eigen::Isometry3d& previous_world_T_camera,
            const Eigen::Isometry3d& world_T_camera,
            int samples,
            cv::Mat* rgb) {
    const int w = K_.width;
    const int h = K_.height;
    const Eigen::Isometry3d previous_T_current =
        previous_world_T_camera.inverse() * world_T_camera;
    const Eigen::Matrix3f R = previous_T_current.linear().cast<float>();
    const Eigen::Vector3f t = previous_T_current.translation().cast<float>();
    const float fx = static_cast<float>(K_.fx);
    const float fy = static_cast<float>(K_.fy);
    const float cx = static_cast<float>(K_.cx);
    const float cy = static_cast<float>(K_.cy);
    const float min_z = static_cast<float>(kNearM);

    // 1. Motion per pixel: current position − position at the exposure start
    // (the direction the content moves); background and points behind the
    // previous camera get none here. Computed for every pixel and selected,
    // so the loop is branch-free and vectorises.
    const size_t pixels = static_cast<size_t>(w) * h;
    motion_x_.resize(pixels);
    motion_y_.resize(pixels);
    x_normalised_.resize(static_cast<size_t>(w));
    for (int u = 0; u < w; ++u) {
      x_normalised_[static_cast<size_t>(u)] = (static_cast<float>(u) - cx) / fx;
    }
    drawn_.resize(static_cast<size_t>(w));
    for (int v = 0; v < h; ++v) {
      const float* __restrict z_row = depth_.ptr<float>(h - 1 - v);
      const float* __restrict xn = x_normalised_.data();
      float* __restrict mx = &motion_x_[static_cast<size_t>(v) * w];
      float* __restrict my = &motion_y_[static_cast<size_t>(v) * w];
      const float fv = static_cast<float>(v);
      const float yn = (fv - cy) / fy;
      int drawn_count = 0;
      for (int u = 0; u < w; ++u) {
        const float z = z_row[u];
        const float px = xn[u] * z, py = yn * z;
        // q = R p + t, in Eigen's order of operations.
        const float qx = R(0, 0) * px + (R(0, 1) * py + R(0, 2) * z) + t.x();
        const float qy = R(1, 0) * px + (R(1, 1) * py + R(1, 2) * z) + t.y();
        const float qz = R(2, 0) * px + (R(2, 1) * py + R(2, 2) * z) + t.z();
        const bool drawn = std::isgreater(z, 0.0f);
        const bool moved = drawn & std::isgreater(qz, min_z);
        const float ex = static_cast<float>(u) - (fx * qx / qz + cx);
        const float ey = fv - (fy * qy / qz + cy);
        mx[u] = Blend(moved, ex, 0.0f);
        my[u] = Blend(moved, ey, 0.0f);
        drawn_count += drawn ? 1 : 0;
      }
      // Background pixels take the motion of the nearest drawn pixel in their
      // row (the left one on ties), so foreground edges smear over them.
      if (drawn_count == 0 || drawn_count == w) continue;
      drawn_count = 0;
      for (int u = 0; u < w; ++u) {
        if (z_row[u] > 0.0f) drawn_[static_cast<size_t>(drawn_count++)] = u;
      }
      int k = 0;  // drawn_[k] is the first drawn pixel at or right of u
      for (int u = 0; u < w; ++u) {
        while (k < drawn_count && drawn_[static_cast<size_t>(k)] < u) ++k;
        if (k < drawn_count && drawn_[static_cast<size_t>(k)] == u) continue;
        int nearest;
        if (k == 0) {
          nearest = drawn_[0];
        } else if (k == drawn_count) {
          nearest = drawn_[static_cast<size_t>(k - 1)];
        } else {
          const int left = drawn_[static_cast<size_t>(k - 1)];
          const int right = drawn_[static_cast<size_t>(k)];
          nearest = (u - left <= right - u) ? left : right;
        }
        mx[u] = mx[nearest];
        my[u] = my[nearest];
      }
    }

    // 2. Taps of the sharp image at the midpoints of `samples` equal slices of
    // the exposure: at time s (0 = now, 1 = exposure start) pixel x shows what
    // is now at x + s·motion (for locally uniform motion). Per row, one pass
    // per tap over the pixels (nearest taps, rounded and clamped to the
    // image), RGBA summed in 16-bit lanes (≤ 64 · 255), then the rounded
    // average by a multiply with the exact reciprocal.
    const uint32_t* sharp =
        reinterpret_cast<const uint32_t*>(color_readback_.ptr<uint8_t>(0));
    const float max_u = static_cast<float>(w - 1);
    const float max_v = static_cast<float>(h - 1);
    const uint32_t n = static_cast<uint32_t>(samples);
    // ceil(2^32 / n): (x · reciprocal) >> 32 = x / n for every x here
    // (x ≤ 64 · 255 + 32, n ≤ 64; checked exhaustively).
    const uint64_t reciprocal = ((uint64_t{1} << 32) + n - 1) / n;
    fractions_.resize(static_cast<size_t>(samples));
    for (int i = 0; i < samples; ++i) {
      fractions_[static_cast<size_t>(i)] =
          (static_cast<float>(i) + 0.5f) / static_cast<float>(samples);
    }
    const float s_max = fractions_.back();
    sum_rb_.resize(static_cast<size_t>(w));
    sum_ga_.resize(static_cast<size_t>(w));
    tap_index_.resize(static_cast<size_t>(w));
    tap_.resize(static_cast<size_t>(w));
    rgb->create(h, w, CV_8UC3);
    for (int v = 0; v < h; ++v) {
      const float* __restrict mx = &motion_x_[static_cast<size_t>(v) * w];
      const float* __restrict my = &motion_y_[static_cast<size_t>(v) * w];
      uint32_t* __restrict sum_rb = sum_rb_.data();
      uint32_t* __restrict sum_ga = sum_ga_.data();
      const float fv = static_cast<float>(v);
      std::fill_n(sum_rb, w, 0u);
      std::fill_n(sum_ga, w, 0u);
      uint32_t* __restrict index = tap_index_.data();
      uint32_t* __restrict tap = tap_.data();
      for (const float s : fractions_) {
        // Tap positions (vectorised), the gather (scalar), the sums
        // (vectorised).
        for (int u = 0; u < w; ++u) {
          const float x = static_cast<float>(u) + s * mx[u];
          const float y = fv + s * my[u];
          const int tu =
              static_cast<int>(std::min(std::max(x, 0.0f), max_u) + 0.5f);
          const int tv =
              static_cast<int>(std::min(std::max(y, 0.0f), max_v) + 0.5f);
          index[u] = static_cast<uint32_t>((h - 1 - tv) * w + tu);
        }
        for (int u = 0; u < w; ++u) tap[u] = sharp[index[u]];
        for (int u = 0; u < w; ++u) {
          sum_rb[u] += tap[u] & 0x00ff00ffu;
          sum_ga[u] += (tap[u] >> 8) & 0x00ff00ffu;
        }
      }
      const uint32_t* __restrict sharp_row =
          sharp + static_cast<size_t>(h - 1 - v) * w;
      uint8_t* __restrict out = rgb->ptr<uint8_t>(v);
      const auto average = [&](uint32_t sum) {
        return static_cast<uint32_t>(((sum + n / 2) * reciprocal) >> 32);
      };
      for (int u = 0; u < w; ++u) {
        uint32_t pixel;
        // Every tap rounds back to (u, v) when the motion over the exposure
        // is under half a pixel: the sharp pixel, exactly (and the same test
        // as before the taps were batched, so the bytes do not change).
        if (std::abs(mx[u]) * s_max < 0.5f && std::abs(my[u]) * s_max < 0.5f) {
          pixel = sharp_row[u];
        } else {
          const uint32_t r = average(sum_rb[u] & 0xffffu);
          const uint32_t b = average(sum_rb[u] >> 16);
          const uint32_t g = average(sum_ga[u] & 0xffffu);
          pixel = r | (g << 8) | (b << 16);
        }
        out[3 * u + 0] = static_cast<uint8_t>(pixel >> 16);  // B
        out[3 * u + 1] = static_cast<uint8_t>(pixel >> 8);   // G
        out[3 * u + 2] = static_cast<uint8_t>(pixel);        // R
      }
    }
  }

  void DecodeIds(cv::Mat* instance_ids) {
    const int w = K_.width, h = K_.height;
    instance_ids->create(h, w, CV_32SC1);
    for (int row = 0; row < h; ++row) {
      const uint8_t* __restrict in = id_readback_.ptr<uint8_t>(h - 1 - row);
      int32_t* __restrict out = instance_ids->ptr<int32_t>(row);
      for (int col = 0; col < w; ++col) {
        out[col] = static_cast<int32_t>((uint32_t{in[4 * col]} << 16) |
                                        (uint32_t{in[4 * col + 1]} << 8) |
                                        in[4 * col + 2]);
      }
    }
  }

  capture::Intrinsics K_;
  ColorOptions options_;
  std::vector<uint8_t> framebuffer_;  // OSMesa's default buffer (unused)
  Eigen::Matrix4d projection_;
  OSMesaContext context_ = nullptr;

  Program programs_[2];  // [0] untextured, [1] textured
  GLuint fbo_ = 0;
  GLuint renderbuffers_[3] = {};  // colour, ids, depth
  std::vector<GLuint> atlases_;
  std::vector<cv::Size> atlas_sizes_;
  GLuint vbo_ = 0;
  GLuint ibo_ = 0;
  std::vector<DrawCall> draws_;  // untextured first, then one per atlas
  std::vector<Chunk> chunks_;    // of all draws, in index order
  std::vector<const void*> range_offsets_;  // one draw's visible runs
  std::vector<GLsizei> range_counts_;

  // Per-frame scratch, kept to avoid reallocations.
  cv::Mat color_readback_;  // CV_8UC4 RGBA, GL row order
  cv::Mat id_readback_;     // CV_8UC4 RGBA, GL row order
  cv::Mat depth_;      // CV_32FC1 metric z (0 = nothing drawn), GL row order
  cv::Mat converted_;  // CV_8UC3
  std::vector<float> motion_x_, motion_y_;  // per pixel, image rows
  std::vector<float> x_normalised_;         // (u − cx) / fx per column
  std::vector<int> drawn_;                  // drawn columns of one row
  std::vector<uint32_t> sum_rb_, sum_ga_;   // one row's tap sums
  std::vector<uint32_t> tap_index_, tap_;   // one row's taps of one slice
  std::vector<float> fractions_;            // tap positions along the motion
};

Status ValidateColorFields(const std::string& prefix,
                           int64_t blur_samples,
                           double exposure_s,
                           double ambient) {
  if (blur_samples < 1 || blur_samples > kMaxBlurSamples) {
    return InvalidArgument(prefix +
                           "blur_samples = " + std::to_string(blur_samples) +
                           ": must be in [1, 64]");
  }
  if (!(std::isfinite(exposure_s) && exposure_s >= 0 && exposure_s <= 1)) {
    return InvalidArgument(prefix + "exposure_s = " + Num(exposure_s) +
                           ": must be in [0, 1]");
  }
  if (!(std::isfinite(ambient) && ambient >= 0 && ambient <= 1)) {
    return InvalidArgument(prefix + "ambient = " + Num(ambient) +
                           ": must be in [0, 1]");
  }
  return Ok();
}

}  // namespace

Status ColorOptions::Validate() const {
  return ValidateColorFields(
      "ColorOptions::", blur_samples, exposure_s, ambient);
}

nlohmann::json ToJson(const ColorOptions& o) {
  return nlohmann::json{{"blur_samples", o.blur_samples},
                        {"exposure_s", o.exposure_s},
                        {"ambient", o.ambient}};
}

Result<ColorOptions> ColorOptionsFromJson(const nlohmann::json& j,
                                          const std::string& path) {
  ColorOptions o;
  int64_t blur_samples = o.blur_samples;
  JsonReader r(j, path);
  r.Optional("blur_samples", blur_samples);
  r.Optional("exposure_s", o.exposure_s);
  r.Optional("ambient", o.ambient);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateColorFields(
      path.empty() ? "" : path + ".", blur_samples, o.exposure_s, o.ambient));
  o.blur_samples = static_cast<int>(blur_samples);
  return o;
}

Result<std::unique_ptr<ColorRenderer>> ColorRenderer::Create(
    const SceneMesh& mesh,
    const capture::Intrinsics& K,
    const ColorOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_RETURN_IF_ERROR(ValidateIntrinsics(K));
  GIST_RETURN_IF_ERROR(ValidateMesh(mesh));
  auto renderer = std::make_unique<OsMesaColorRenderer>(K, options);
  Status init;
  {
    // Released before `renderer` can be destroyed (its destructor locks too).
    std::lock_guard lock(MesaGlobalMutex());
    init = renderer->Init(mesh);
    // Not left current on the creating thread: Render makes it current on
    // whichever thread renders (a renderer may be made on one thread and
    // used on another, never on two at once).
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  }
  GIST_RETURN_IF_ERROR(init);
  return std::unique_ptr<ColorRenderer>(std::move(renderer));
}

}  // namespace gist::generators
