// ColorRenderer: OSMesa (llvmpipe) rasterisation of a SceneMesh.
//
// GL path: GLSL 1.20 shaders over VBOs uploaded once at Create.
//  * Colour pass: an indexed vertex buffer (position, normal, uv) with the
//    triangles sorted by material (untextured first, with a shader that skips
//    the texture fetch), one glDrawElements per material; per-vertex
//    Lambert lighting from a fixed overhead key light and a fill light, times
//    material colour times texture.
//  * Id pass: a de-indexed copy (3 vertices per triangle) whose vertex colour
//    is the triangle's instance id as 24-bit RGB, drawn unlit, untextured,
//    without blending or dithering, so every covered pixel decodes exactly.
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
#include <cmath>
#include <cstdio>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "gist/common/json_reader.h"
#include "gist/generators/renderer.h"

namespace gist::generators {
namespace {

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

const char* const kColorVertexShader = R"(#version 120
uniform mat4 u_mvp;
uniform float u_ambient;
uniform vec3 u_key_dir;
uniform vec3 u_fill_dir;
uniform vec2 u_weights;
attribute vec3 a_position;
attribute vec3 a_normal;
attribute vec2 a_uv;
varying vec2 v_uv;
varying float v_light;
void main() {
  vec3 n = normalize(a_normal);
  float diffuse = u_weights.x * max(dot(n, u_key_dir), 0.0) +
                  u_weights.y * max(dot(n, u_fill_dir), 0.0);
  v_light = clamp(u_ambient + (1.0 - u_ambient) * diffuse, 0.0, 1.0);
  v_uv = a_uv;
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

const char* const kTexturedFragmentShader = R"(#version 120
uniform sampler2D u_texture;
uniform vec3 u_color;
varying vec2 v_uv;
varying float v_light;
void main() {
  gl_FragColor = vec4(u_color * texture2D(u_texture, v_uv).rgb * v_light, 1.0);
}
)";

// Untextured materials skip the texture fetch (most of the screen: floor,
// walls, fixtures), which llvmpipe pays for per fragment.
const char* const kPlainFragmentShader = R"(#version 120
uniform vec3 u_color;
varying vec2 v_uv;
varying float v_light;
void main() { gl_FragColor = vec4(u_color * v_light, 1.0); }
)";

const char* const kIdVertexShader = R"(#version 120
uniform mat4 u_mvp;
attribute vec3 a_position;
attribute vec4 a_id;
varying vec4 v_id;
void main() {
  v_id = a_id;
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

const char* const kIdFragmentShader = R"(#version 120
varying vec4 v_id;
void main() { gl_FragColor = v_id; }
)";

// Attribute locations (bound before linking).
constexpr GLuint kPositionAttrib = 0;
constexpr GLuint kNormalAttrib = 1;
constexpr GLuint kUvAttrib = 2;
constexpr GLuint kIdAttrib = 1;

struct ColorVertex {
  float position[3];
  float normal[3];
  float uv[2];
};
struct IdVertex {
  float position[3];
  uint8_t rgba[4];
};
static_assert(sizeof(ColorVertex) == 32);
static_assert(sizeof(IdVertex) == 16);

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
    if (version == nullptr || std::atoi(version) < 2) {
      return FailedPrecondition(
          std::string("ColorRenderer: OpenGL >= 2.0 needed, got ") +
          (version != nullptr ? version : "none"));
    }
    for (int textured = 0; textured < 2; ++textured) {
      GIST_ASSIGN_OR_RETURN(
          color_programs_[textured].program,
          LinkProgram(kColorVertexShader,
                      textured ? kTexturedFragmentShader : kPlainFragmentShader,
                      {{kPositionAttrib, "a_position"},
                       {kNormalAttrib, "a_normal"},
                       {kUvAttrib, "a_uv"}}));
      ColorProgram& p = color_programs_[textured];
      p.mvp = glGetUniformLocation(p.program, "u_mvp");
      p.color = glGetUniformLocation(p.program, "u_color");
      glUseProgram(p.program);
      if (textured)
        glUniform1i(glGetUniformLocation(p.program, "u_texture"), 0);
      glUniform1f(glGetUniformLocation(p.program, "u_ambient"),
                  static_cast<float>(options_.ambient));
      glUniform3fv(
          glGetUniformLocation(p.program, "u_key_dir"), 1, kKeyToLight.data());
      glUniform3fv(glGetUniformLocation(p.program, "u_fill_dir"),
                   1,
                   kFillToLight.data());
      glUniform2f(glGetUniformLocation(p.program, "u_weights"),
                  kKeyWeight,
                  kFillWeight);
    }
    GIST_ASSIGN_OR_RETURN(
        id_program_,
        LinkProgram(kIdVertexShader,
                    kIdFragmentShader,
                    {{kPositionAttrib, "a_position"}, {kIdAttrib, "a_id"}}));
    id_mvp_ = glGetUniformLocation(id_program_, "u_mvp");
    glUseProgram(0);
    GIST_RETURN_IF_ERROR(CheckGl("creating shaders"));

    GIST_RETURN_IF_ERROR(UploadTextures(mesh));
    GIST_RETURN_IF_ERROR(UploadGeometry(mesh));

    glDisable(GL_DITHER);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);  // meshes need not be closed or consistently wound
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
    GIST_RETURN_IF_ERROR(MakeCurrent());
    if (rgb != nullptr) {
      GIST_RETURN_IF_ERROR(
          RenderColor(previous_world_T_camera, world_T_camera, rgb));
    }
    if (instance_ids != nullptr) {
      GIST_RETURN_IF_ERROR(RenderIds(world_T_camera, instance_ids));
    }
    return Ok();
  }

 private:
  struct ColorProgram {
    GLuint program = 0;
    GLint mvp = -1;
    GLint color = -1;
  };
  struct Draw {
    float color[3];
    GLuint texture;  // 0: untextured
    GLsizei first;   // index offset
    GLsizei count;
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

  Status UploadTextures(const SceneMesh& mesh) {
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    textures_.assign(mesh.textures.size(), 0);
    if (!textures_.empty()) {
      glGenTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
    }
    for (size_t i = 0; i < mesh.textures.size(); ++i) {
      const cv::Mat& source = mesh.textures[i];
      if (source.cols > max_size || source.rows > max_size) {
        return InvalidArgument(
            "ColorRenderer: mesh.textures[" + std::to_string(i) + "]: " +
            std::to_string(source.cols) + "×" + std::to_string(source.rows) +
            " exceeds GL_MAX_TEXTURE_SIZE " + std::to_string(max_size));
      }
      const cv::Mat tex = source.isContinuous() ? source : source.clone();
      glBindTexture(GL_TEXTURE_2D, textures_[i]);
      glTexParameteri(
          GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      // Row 0 of the image is texture row t = 0, so uv (0, 0) is the image's
      // top-left corner; GL_BGR does the BGR → RGB swizzle.
      glTexImage2D(GL_TEXTURE_2D,
                   0,
                   GL_RGB8,
                   tex.cols,
                   tex.rows,
                   0,
                   GL_BGR,
                   GL_UNSIGNED_BYTE,
                   tex.data);
      glGenerateMipmap(GL_TEXTURE_2D);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    return CheckGl("uploading textures");
  }

  Status UploadGeometry(const SceneMesh& mesh) {
    const size_t nv = mesh.vertices.size();
    const size_t nt = mesh.triangles.size();
    std::vector<ColorVertex> vertices(nv);
    for (size_t v = 0; v < nv; ++v) {
      const Eigen::Vector3f& p = mesh.vertices[v];
      const Eigen::Vector3f& n = mesh.normals[v];
      const Eigen::Vector2f uv =
          mesh.uvs.empty() ? Eigen::Vector2f::Zero() : mesh.uvs[v];
      vertices[v] = {
          {p.x(), p.y(), p.z()}, {n.x(), n.y(), n.z()}, {uv.x(), uv.y()}};
    }

    // Triangles sorted by (textured, material): one program switch per
    // frame, one draw per material (stable: deterministic draw order).
    const auto key = [&](uint32_t t) {
      const uint16_t m = mesh.triangle_material[t];
      return std::pair(mesh.materials[m].texture >= 0, m);
    };
    std::vector<uint32_t> order(nt);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      return key(a) < key(b);
    });
    std::vector<uint32_t> indices;
    indices.reserve(nt * 3);
    draws_.clear();
    for (size_t k = 0; k < nt; ++k) {
      const uint32_t t = order[k];
      const uint16_t m = mesh.triangle_material[t];
      if (draws_.empty() || k == 0 ||
          mesh.triangle_material[order[k - 1]] != m) {
        const SceneMesh::Material& material = mesh.materials[m];
        Draw draw{};
        for (int c = 0; c < 3; ++c) {
          draw.color[c] = static_cast<float>(material.color[c]) / 255.0f;
        }
        draw.texture = material.texture >= 0
                           ? textures_[static_cast<size_t>(material.texture)]
                           : 0;
        draw.first = static_cast<GLsizei>(indices.size());
        draws_.push_back(draw);
      }
      for (int c = 0; c < 3; ++c) {
        indices.push_back(static_cast<uint32_t>(mesh.triangles[t][c]));
      }
      draws_.back().count += 3;
    }

    std::vector<IdVertex> id_vertices(nt * 3);
    for (size_t t = 0; t < nt; ++t) {
      const uint32_t id = mesh.triangle_instance[t];
      const uint8_t r = static_cast<uint8_t>((id >> 16) & 0xff);
      const uint8_t g = static_cast<uint8_t>((id >> 8) & 0xff);
      const uint8_t b = static_cast<uint8_t>(id & 0xff);
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3f& p = mesh.vertices[mesh.triangles[t][c]];
        id_vertices[t * 3 + c] = {{p.x(), p.y(), p.z()}, {r, g, b, 255}};
      }
    }
    id_vertex_count_ = static_cast<GLsizei>(id_vertices.size());

    GLuint buffers[3] = {};
    glGenBuffers(3, buffers);
    color_vbo_ = buffers[0];
    color_ibo_ = buffers[1];
    id_vbo_ = buffers[2];
    glBindBuffer(GL_ARRAY_BUFFER, color_vbo_);
    glBufferData(GL_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(vertices.size() * sizeof(ColorVertex)),
                 vertices.data(),
                 GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, color_ibo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)),
                 indices.data(),
                 GL_STATIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, id_vbo_);
    glBufferData(GL_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(id_vertices.size() * sizeof(IdVertex)),
                 id_vertices.data(),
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

  void DrawColor(const Eigen::Isometry3d& world_T_camera) {
    glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (draws_.empty()) return;
    const Eigen::Matrix4f mvp = Mvp(world_T_camera);
    for (const ColorProgram& p : color_programs_) {
      glUseProgram(p.program);
      glUniformMatrix4fv(p.mvp, 1, GL_FALSE, mvp.data());
    }
    glBindBuffer(GL_ARRAY_BUFFER, color_vbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, color_ibo_);
    const auto offset = [](size_t bytes) {
      return reinterpret_cast<const void*>(bytes);
    };
    glEnableVertexAttribArray(kPositionAttrib);
    glEnableVertexAttribArray(kNormalAttrib);
    glEnableVertexAttribArray(kUvAttrib);
    glVertexAttribPointer(kPositionAttrib,
                          3,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(ColorVertex),
                          offset(offsetof(ColorVertex, position)));
    glVertexAttribPointer(kNormalAttrib,
                          3,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(ColorVertex),
                          offset(offsetof(ColorVertex, normal)));
    glVertexAttribPointer(kUvAttrib,
                          2,
                          GL_FLOAT,
                          GL_FALSE,
                          sizeof(ColorVertex),
                          offset(offsetof(ColorVertex, uv)));
    glActiveTexture(GL_TEXTURE0);
    int current = -1;
    for (const Draw& draw : draws_) {
      const int textured = draw.texture != 0 ? 1 : 0;
      if (textured != current) {
        current = textured;
        glUseProgram(color_programs_[textured].program);
      }
      glUniform3fv(color_programs_[textured].color, 1, draw.color);
      if (textured) glBindTexture(GL_TEXTURE_2D, draw.texture);
      glDrawElements(
          GL_TRIANGLES,
          draw.count,
          GL_UNSIGNED_INT,
          offset(static_cast<size_t>(draw.first) * sizeof(uint32_t)));
    }
    glDisableVertexAttribArray(kUvAttrib);
    glDisableVertexAttribArray(kNormalAttrib);
    glDisableVertexAttribArray(kPositionAttrib);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    glUseProgram(0);
  }

  void DrawIds(const Eigen::Isometry3d& world_T_camera) {
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (id_vertex_count_ == 0) return;
    glUseProgram(id_program_);
    const Eigen::Matrix4f mvp = Mvp(world_T_camera);
    glUniformMatrix4fv(id_mvp_, 1, GL_FALSE, mvp.data());
    glBindBuffer(GL_ARRAY_BUFFER, id_vbo_);
    glEnableVertexAttribArray(kPositionAttrib);
    glEnableVertexAttribArray(kIdAttrib);
    glVertexAttribPointer(
        kPositionAttrib,
        3,
        GL_FLOAT,
        GL_FALSE,
        sizeof(IdVertex),
        reinterpret_cast<const void*>(offsetof(IdVertex, position)));
    glVertexAttribPointer(
        kIdAttrib,
        4,
        GL_UNSIGNED_BYTE,
        GL_TRUE,
        sizeof(IdVertex),
        reinterpret_cast<const void*>(offsetof(IdVertex, rgba)));
    glDrawArrays(GL_TRIANGLES, 0, id_vertex_count_);
    glDisableVertexAttribArray(kIdAttrib);
    glDisableVertexAttribArray(kPositionAttrib);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glUseProgram(0);
  }

  // Reads the framebuffer (bottom row first) into readback_ (RGBA).
  void ReadBack() {
    readback_.create(K_.height, K_.width, CV_8UC4);
    glReadPixels(
        0, 0, K_.width, K_.height, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data);
  }

  Status RenderColor(const Eigen::Isometry3d& previous_world_T_camera,
                     const Eigen::Isometry3d& world_T_camera,
                     cv::Mat* rgb) {
    const bool same_pose =
        (previous_world_T_camera.matrix() - world_T_camera.matrix())
            .cwiseAbs()
            .maxCoeff() <= 1e-12;
    const int samples = same_pose ? 1 : options_.blur_samples;
    if (samples == 1) {
      DrawColor(world_T_camera);
      ReadBack();
    } else {
      // Sub-frames at the midpoints of `samples` equal slices of the exposure
      // (previous → current), summed exactly in 16 bits, averaged with
      // rounding.
      const Eigen::Quaterniond q0(previous_world_T_camera.rotation());
      const Eigen::Quaterniond q1(world_T_camera.rotation());
      const Eigen::Vector3d t0 = previous_world_T_camera.translation();
      const Eigen::Vector3d t1 = world_T_camera.translation();
      accumulator_.create(K_.height, K_.width, CV_16UC4);
      accumulator_.setTo(cv::Scalar::all(0));
      for (int i = 0; i < samples; ++i) {
        const double s = (i + 0.5) / samples;
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = q0.slerp(s, q1).toRotationMatrix();
        pose.translation() = (1.0 - s) * t0 + s * t1;
        DrawColor(pose);
        ReadBack();
        cv::add(accumulator_, readback_, accumulator_, cv::noArray(), CV_16U);
      }
      accumulator_.convertTo(readback_, CV_8U, 1.0 / samples);
    }
    GIST_RETURN_IF_ERROR(CheckGl("rendering colour"));
    cv::cvtColor(readback_, converted_, cv::COLOR_RGBA2BGR);
    cv::flip(converted_, *rgb, 0);
    return Ok();
  }

  Status RenderIds(const Eigen::Isometry3d& world_T_camera,
                   cv::Mat* instance_ids) {
    DrawIds(world_T_camera);
    ReadBack();
    GIST_RETURN_IF_ERROR(CheckGl("rendering instance ids"));
    instance_ids->create(K_.height, K_.width, CV_32SC1);
    for (int row = 0; row < K_.height; ++row) {
      const uint8_t* in = readback_.ptr<uint8_t>(K_.height - 1 - row);
      int32_t* out = instance_ids->ptr<int32_t>(row);
      for (int col = 0; col < K_.width; ++col, in += 4) {
        out[col] = static_cast<int32_t>((uint32_t{in[0]} << 16) |
                                        (uint32_t{in[1]} << 8) | in[2]);
      }
    }
    return Ok();
  }

  capture::Intrinsics K_;
  ColorOptions options_;
  std::vector<uint8_t> framebuffer_;  // OSMesa's colour buffer, RGBA
  Eigen::Matrix4d projection_;
  OSMesaContext context_ = nullptr;

  ColorProgram color_programs_[2];  // [0] untextured, [1] textured
  GLuint id_program_ = 0;
  GLint id_mvp_ = -1;
  std::vector<GLuint> textures_;
  GLuint color_vbo_ = 0;
  GLuint color_ibo_ = 0;
  GLuint id_vbo_ = 0;
  GLsizei id_vertex_count_ = 0;
  std::vector<Draw> draws_;

  cv::Mat readback_;     // CV_8UC4, GL row order
  cv::Mat accumulator_;  // CV_16UC4 motion-blur sum
  cv::Mat converted_;    // CV_8UC3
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
  GIST_RETURN_IF_ERROR(renderer->Init(mesh));
  return std::unique_ptr<ColorRenderer>(std::move(renderer));
}

}  // namespace gist::generators
