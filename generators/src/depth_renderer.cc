// DepthRenderer over Embree 3, and LidarOptions.
//
// Rays: one per pixel centre (u + 0.5, v + 0.5), traced in packets of 16
// along a row: on paper-grocery, 2.9 ms of CPU per 256×192 frame against 3.5 ms
// for rtcIntersect8 and 8.9 ms for rtcIntersect1 (AVX-512 host; Embree splits
// 16-wide packets into native ones elsewhere). "Range" below is the Euclidean
// distance along the ray, which the LiDAR model uses for the range limit, noise
// and confidence; images store the z-depth (range · dir_camera.z).
//
// A strip is one pass: rows are traced into a ring of three and each row goes
// through the LiDAR model as soon as the row below it is traced, so the
// working set stays in L1 and the BVH keeps the rest of the cache. Ray
// directions come from a per-column table; a packet's constant fields are
// written once per strip. The per-packet and per-row loops are branch-free
// and vectorised (SSE2): depth + confidence cost ~8% more CPU than plain
// primary rays on paper-grocery.
//
// Determinism: pixel i's randomness is two 32-bit hashes of i keyed by the
// frame's noise_seed (see LidarModel), independent of every other pixel and
// of the order of the work, and the edge test of a strip traces one extra row
// above and below, so any row split (threads, RenderRows strips) gives the
// same image. Every operation is plain IEEE single precision (no FMA, no
// fast-math), so a build gives the same bytes on every run.
#include <embree3/rtcore.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gist/common/json_reader.h"
#include "gist/generators/renderer.h"

namespace gist::generators {
namespace {

// Acklam's rational approximation of the standard normal quantile (relative
// error < 1.2e-9); fills the table below once.
double NormalQuantile(double p) {
  // Acklam's rational approximation (relative error < 1.2e-9).
  static constexpr double a[] = {-3.969683028665376e+01,
                                 2.209460984245205e+02,
                                 -2.759285104469687e+02,
                                 1.383577518672690e+02,
                                 -3.066479806614716e+01,
                                 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01,
                                 1.615858368580409e+02,
                                 -1.556989798598866e+02,
                                 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03,
                                 -3.223964580411365e-01,
                                 -2.400758277161838e+00,
                                 -2.549732539343734e+00,
                                 4.374664141464968e+00,
                                 2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03,
                                 3.224671290700398e-01,
                                 2.445134137142996e+00,
                                 3.754408661907416e+00};
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q +
            c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - 0.02425) return -NormalQuantile(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) *
         q / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// The standard normal quantile at k / kNormalEntries, k = 0..kNormalEntries
// (the ends at 1e-6 and 1 − 1e-6: ±4.75 sd). Linear interpolation between
// entries is within 1e-6 sd of the true quantile for |x| < 2.5 and within
// 0.02 sd out to 3.5 sd; 16 KB, so it stays in L1 next to the rows.
constexpr int kNormalBits = 12;
constexpr int kNormalEntries = 1 << kNormalBits;
const float* NormalTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(kNormalEntries + 1);
    for (int k = 0; k <= kNormalEntries; ++k) {
      t[k] = static_cast<float>(NormalQuantile(
          std::clamp(static_cast<double>(k) / kNormalEntries, 1e-6, 1 - 1e-6)));
    }
    return t;
  }();
  return table.data();
}

// splitmix64's finaliser: a bijection of 64-bit words that passes BigCrush on
// a counter (Steele, Lea & Flood 2014).
inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A 32-bit integer hash with low bias ("lowbias32", Wellons' hash prospector):
// cheap enough to vectorise, unlike a 64-bit multiply.
inline uint32_t Hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7FEB352Du;
  x ^= x >> 15;
  x *= 0x846CA68Bu;
  x ^= x >> 16;
  return x;
}

// c ? x : y on the bits, which GCC vectorises (a ?: on floats that were
// computed for every lane is kept as control flow under -ftrapping-math).
// For the same reason the vectorised loops compare with the quiet
// std::isless & co., which equal < & co. on numbers.
inline float Blend(bool c, float x, float y) {
  const uint32_t m = c ? ~0u : 0u;
  return std::bit_cast<float>((std::bit_cast<uint32_t>(x) & m) |
                              (std::bit_cast<uint32_t>(y) & ~m));
}

// x[k] = sqrt(x[k]) for 16 floats, 16-byte aligned. The SSE instruction
// because -fmath-errno keeps GCC from vectorising std::sqrt; both are the
// correctly rounded IEEE square root, so the results are the same.
inline void Sqrt16(float* x) {
#if defined(__SSE2__)
  for (int k = 0; k < 16; k += 4) {
    _mm_store_ps(x + k, _mm_sqrt_ps(_mm_load_ps(x + k)));
  }
#else
  for (int k = 0; k < 16; ++k) x[k] = std::sqrt(x[k]);
#endif
}

// All returns are gone at this incidence angle (renderer.h).
constexpr double kGrazingEndDeg = 88.0;
constexpr int kPacket = 16;

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

Status CheckRange(const char* field, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    return InvalidArgument(std::string("LidarOptions::") + field + " = " +
                           Num(value) + ": must be in [" + Num(lo) + ", " +
                           Num(hi) + "]");
  }
  return Ok();
}

template <typename Visitor>
void VisitLidarFields(LidarOptions& o, Visitor visit) {
  visit("max_range_m", o.max_range_m);
  visit("noise_base_m", o.noise_base_m);
  visit("noise_per_m", o.noise_per_m);
  visit("grazing_start_deg", o.grazing_start_deg);
  visit("edge_jump_m", o.edge_jump_m);
  visit("edge_dropout", o.edge_dropout);
  visit("medium_range_m", o.medium_range_m);
  visit("low_range_m", o.low_range_m);
}

// Collects the first error Embree reports on a device.
struct EmbreeErrors {
  std::mutex mutex;
  std::string first;
  static void Callback(void* user, RTCError code, const char* message) {
    auto* self = static_cast<EmbreeErrors*>(user);
    std::lock_guard lock(self->mutex);
    if (self->first.empty()) {
      self->first = "Embree error " + std::to_string(static_cast<int>(code)) +
                    ": " + (message ? message : "");
    }
  }
};

// One traced row of a strip (the LiDAR model keeps three in a ring).
struct TracedRow {
  std::vector<float> z;              // z-depth, 0 = miss
  std::vector<float> range;          // distance along the ray, +inf = miss
  std::vector<float> z_per_range;    // z / range of the pixel's ray
  std::vector<float> cos_incidence;  // |cos| of the incidence angle, 0 = miss
  std::vector<float> lo, hi;  // min/max of z over each pixel's row neighbours
};

// Per-thread scratch, reused across frames (no allocation per frame).
struct StripScratch {
  std::vector<float> x_camera;        // per column, padded to whole packets
  TracedRow rows[3];                  // row v lives in rows[v % 3]
  std::vector<float> pad_lo, pad_hi;  // RowSpan's scratch
};

class EmbreeDepthRenderer final : public DepthRenderer {
 public:
  explicit EmbreeDepthRenderer(const LidarOptions& options)
      : options_(options), grazing_(options) {}
  ~EmbreeDepthRenderer() override {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }

  Status Build(const SceneMesh& mesh) {
    const size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
    for (size_t i = 0; i < nt; ++i) {
      const Eigen::Vector3i& t = mesh.triangles[i];
      if (t.minCoeff() < 0 || static_cast<size_t>(t.maxCoeff()) >= nv) {
        return InvalidArgument("DepthRenderer: triangle " + std::to_string(i) +
                               " indexes a vertex outside [0, " +
                               std::to_string(nv) + ")");
      }
    }
    device_ = rtcNewDevice(nullptr);
    if (!device_) {
      return FailedPrecondition(
          "DepthRenderer: rtcNewDevice failed (Embree error " +
          std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
    }
    rtcSetDeviceErrorFunction(device_, &EmbreeErrors::Callback, &errors_);
    // Padded copies: Embree reads the last element with a 16-byte load.
    vertices_.assign(3 * nv + 4, 0.0f);
    for (size_t i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k) vertices_[3 * i + k] = mesh.vertices[i][k];
    }
    indices_.assign(3 * nt + 4, 0u);
    for (size_t i = 0; i < nt; ++i) {
      for (int k = 0; k < 3; ++k) {
        indices_[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
      }
    }
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    if (nt > 0) {
      RTCGeometry geometry =
          rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
      rtcSetSharedGeometryBuffer(geometry,
                                 RTC_BUFFER_TYPE_VERTEX,
                                 0,
                                 RTC_FORMAT_FLOAT3,
                                 vertices_.data(),
                                 0,
                                 3 * sizeof(float),
                                 nv);
      rtcSetSharedGeometryBuffer(geometry,
                                 RTC_BUFFER_TYPE_INDEX,
                                 0,
                                 RTC_FORMAT_UINT3,
                                 indices_.data(),
                                 0,
                                 3 * sizeof(unsigned),
                                 nt);
      rtcCommitGeometry(geometry);
      rtcAttachGeometry(scene_, geometry);
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE ||
        !errors_.first.empty()) {
      return FailedPrecondition("DepthRenderer: building the BVH failed: " +
                                errors_.first);
    }
    return Ok();
  }

  void Render(const Eigen::Isometry3d& world_T_camera,
              const capture::Intrinsics& K,
              uint64_t noise_seed,
              cv::Mat* depth_mm,
              cv::Mat* confidence) const override {
    if (!Prepare(K, depth_mm, confidence)) return;
    const int split = K.height / 2;
    if (split == 0) {
      RenderRows(
          world_T_camera, K, noise_seed, 0, K.height, depth_mm, confidence);
      return;
    }
    // Two row strips; the outputs are preallocated so both write in place.
    std::thread lower([&] {
      RenderRows(
          world_T_camera, K, noise_seed, split, K.height, depth_mm, confidence);
    });
    RenderRows(world_T_camera, K, noise_seed, 0, split, depth_mm, confidence);
    lower.join();
  }

  void RenderRaw(const Eigen::Isometry3d& world_T_camera,
                 const capture::Intrinsics& K,
                 cv::Mat* depth_m) const override {
    if (!ValidIntrinsics(K)) {
      *depth_m = cv::Mat();
      return;
    }
    depth_m->create(K.height, K.width, CV_32FC1);
    thread_local StripScratch scratch;
    RowTracer tracer(scene_, world_T_camera, K, &scratch.x_camera);
    for (int v = 0; v < K.height; ++v) {
      tracer.Trace(v, depth_m->ptr<float>(v), nullptr, nullptr, nullptr);
    }
  }

  // One pass over the strip: each row is traced (with one extra row above
  // and below the strip for the 3×3 edge test) into a ring of three rows, and
  // row v − 1 goes through the LiDAR model as soon as row v is traced, so the
  // working set stays a few rows in L1 and the BVH keeps the rest of the
  // cache.
  void RenderRows(const Eigen::Isometry3d& world_T_camera,
                  const capture::Intrinsics& K,
                  uint64_t noise_seed,
                  int row_begin,
                  int row_end,
                  cv::Mat* depth_mm,
                  cv::Mat* confidence) const override {
    if (!Prepare(K, depth_mm, confidence)) return;
    const int W = K.width, H = K.height;
    row_begin = std::clamp(row_begin, 0, H);
    row_end = std::clamp(row_end, row_begin, H);
    if (row_begin == row_end) return;
    const int t0 = std::max(0, row_begin - 1), t1 = std::min(H, row_end + 1);
    thread_local StripScratch scratch;
    for (TracedRow& row : scratch.rows) {
      row.z.resize(static_cast<size_t>(W));
      row.range.resize(static_cast<size_t>(W));
      row.z_per_range.resize(static_cast<size_t>(W));
      row.cos_incidence.resize(static_cast<size_t>(W));
      row.lo.resize(static_cast<size_t>(W));
      row.hi.resize(static_cast<size_t>(W));
    }
    scratch.pad_lo.resize(static_cast<size_t>(W) + 2);
    scratch.pad_hi.resize(static_cast<size_t>(W) + 2);
    RowTracer tracer(scene_, world_T_camera, K, &scratch.x_camera);
    const LidarModel model(options_, grazing_, noise_seed, W, t0, t1);
    for (int v = t0; v < t1; ++v) {
      TracedRow& row = scratch.rows[v % 3];
      tracer.Trace(v,
                   row.z.data(),
                   row.range.data(),
                   row.z_per_range.data(),
                   row.cos_incidence.data());
      RowSpan(W,
              row.z.data(),
              scratch.pad_lo.data(),
              scratch.pad_hi.data(),
              row.lo.data(),
              row.hi.data());
      if (v - 1 >= row_begin) {
        model.Apply(v - 1, scratch.rows, depth_mm, confidence);
      }
    }
    // The image's last row has no row below to wait for.
    if (t1 == row_end) {
      model.Apply(row_end - 1, scratch.rows, depth_mm, confidence);
    }
  }

 private:
  // Traces whole rows in packets of 16 from one pose: ray directions from a
  // per-column table, the packet's constant fields written once.
  class RowTracer {
   public:
    RowTracer(RTCScene scene,
              const Eigen::Isometry3d& world_T_camera,
              const capture::Intrinsics& K,
              std::vector<float>* x_camera)
        : scene_(scene),
          R_(world_T_camera.rotation().cast<float>()),
          K_(K),
          x_camera_(*x_camera) {
      const int W = K.width;
      const int padded = (W + kPacket - 1) / kPacket * kPacket;
      x_camera_.resize(static_cast<size_t>(padded));
      for (int u = 0; u < padded; ++u) {
        // Lanes past the image repeat the last column (never traced).
        const int c = std::min(u, W - 1);
        x_camera_[static_cast<size_t>(u)] =
            static_cast<float>((c + 0.5 - K.cx) / K.fx);
      }
      rtcInitIntersectContext(&context_);
      context_.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      const Eigen::Vector3f origin = world_T_camera.translation().cast<float>();
      for (int k = 0; k < kPacket; ++k) {
        packet_.ray.org_x[k] = origin.x();
        packet_.ray.org_y[k] = origin.y();
        packet_.ray.org_z[k] = origin.z();
        packet_.ray.tnear[k] = 0.0f;
        packet_.ray.time[k] = 0.0f;
        packet_.ray.mask[k] = 0xFFFFFFFFu;
        packet_.ray.id[k] = static_cast<unsigned>(k);
        packet_.ray.flags[k] = 0;
      }
    }

    // Row v into z[0, width), and range, z_per_range and cos_incidence
    // unless range is null (all or none).
    void Trace(int v,
               float* z,
               float* range,
               float* z_per_range,
               float* cos_incidence) {
      const int W = K_.width;
      const float inf = std::numeric_limits<float>::infinity();
      const float yc = static_cast<float>((v + 0.5 - K_.cy) / K_.fy);
      const float yy1 = yc * yc;
      const Eigen::Matrix3f& R = R_;
      for (int u0 = 0; u0 < W; u0 += kPacket) {
        const float* xc = &x_camera_[static_cast<size_t>(u0)];
        // Plain 16-lane loops over the packet's SoA arrays (vectorised).
        alignas(16) float root[kPacket];
        for (int k = 0; k < kPacket; ++k) {
          root[k] = xc[k] * xc[k] + yy1 + 1.0f;
        }
        Sqrt16(root);
        for (int k = 0; k < kPacket; ++k) {
          valid_[k] = u0 + k < W ? -1 : 0;
          const float inv = 1.0f / root[k];
          const float a = xc[k] * inv, b = yc * inv;
          dir_cz_[k] = inv;
          packet_.ray.dir_x[k] = R(0, 0) * a + (R(0, 1) * b + R(0, 2) * inv);
          packet_.ray.dir_y[k] = R(1, 0) * a + (R(1, 1) * b + R(1, 2) * inv);
          packet_.ray.dir_z[k] = R(2, 0) * a + (R(2, 1) * b + R(2, 2) * inv);
          packet_.ray.tfar[k] = inf;
          packet_.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          packet_.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid_, scene_, &context_, &packet_);
        const int lanes = std::min(kPacket, W - u0);
        // Products computed for every lane and then selected, so the loops
        // have no branch and vectorise.
        alignas(64) float lane_z[kPacket];
        for (int k = 0; k < kPacket; ++k) {
          const bool hit = packet_.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
          const float zk = packet_.ray.tfar[k] * dir_cz_[k];
          lane_z[k] = hit ? zk : 0.0f;
        }
        std::copy_n(lane_z, lanes, z + u0);
        if (range == nullptr) continue;
        alignas(64) float lane_range[kPacket], lane_cos[kPacket];
        alignas(16) float norm[kPacket];
        for (int k = 0; k < kPacket; ++k) {
          const float nx = packet_.hit.Ng_x[k], ny = packet_.hit.Ng_y[k],
                      nz = packet_.hit.Ng_z[k];
          norm[k] = nx * nx + (ny * ny + nz * nz);
        }
        Sqrt16(norm);
        for (int k = 0; k < kPacket; ++k) {
          const bool hit = packet_.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
          const float t = packet_.ray.tfar[k];
          const float dot = packet_.hit.Ng_x[k] * packet_.ray.dir_x[k] +
                            (packet_.hit.Ng_y[k] * packet_.ray.dir_y[k] +
                             packet_.hit.Ng_z[k] * packet_.ray.dir_z[k]);
          const float nn = norm[k];
          const float c = std::abs(dot) / nn;
          lane_range[k] = Blend(hit, t, inf);
          lane_cos[k] = Blend(hit & std::isgreater(nn, 0.0f), c, 0.0f);
        }
        std::copy_n(lane_range, lanes, range + u0);
        std::copy_n(dir_cz_, lanes, z_per_range + u0);
        std::copy_n(lane_cos, lanes, cos_incidence + u0);
      }
    }

   private:
    RTCScene scene_;
    Eigen::Matrix3f R_;
    const capture::Intrinsics& K_;
    std::vector<float>& x_camera_;
    RTCIntersectContext context_;
    alignas(64) RTCRayHit16 packet_;
    alignas(64) int valid_[kPacket];
    float dir_cz_[kPacket];
  };

  // Min/max of z over each pixel's row neighbours; a miss poisons the span
  // (lo = −inf, hi = +inf), so any 3×3 window containing one is an edge.
  // `pad_lo` and `pad_hi` are scratch of W + 2 floats.
  static void RowSpan(int W,
                      const float* __restrict z,
                      float* __restrict pad_lo,
                      float* __restrict pad_hi,
                      float* __restrict lo,
                      float* __restrict hi) {
    const float inf = std::numeric_limits<float>::infinity();
    // Poisoned copies with the edge pixels repeated, so that the window
    // loop has no boundary case (both loops vectorise).
    for (int u = 0; u < W; ++u) {
      const bool hit = std::isgreater(z[u], 0.0f);
      pad_lo[u + 1] = Blend(hit, z[u], -inf);
      pad_hi[u + 1] = Blend(hit, z[u], inf);
    }
    pad_lo[0] = pad_lo[1];
    pad_hi[0] = pad_hi[1];
    pad_lo[W + 1] = pad_lo[W];
    pad_hi[W + 1] = pad_hi[W];
    for (int u = 0; u < W; ++u) {
      lo[u] = std::min(std::min(pad_lo[u], pad_lo[u + 1]), pad_lo[u + 2]);
      hi[u] = std::max(std::max(pad_hi[u], pad_hi[u + 1]), pad_hi[u + 2]);
    }
  }

  // Grazing dropout probability as a function of |cos incidence| in
  // [0, cos(grazing_start_deg)], tabulated (linear interpolation is within
  // 1e-7 of the exact value) so the model calls no acos.
  struct GrazingTable {
    static constexpr int kIntervals = 512;
    float cos_start = 0;  // cos(grazing_start_deg)
    float per_cos = 0;    // intervals per unit of cos
    std::vector<float> p;

    explicit GrazingTable(const LidarOptions& o) {
      const double cos0 = std::cos(o.grazing_start_deg * M_PI / 180);
      const double span = kGrazingEndDeg - o.grazing_start_deg;
      cos_start = static_cast<float>(cos0);
      per_cos = static_cast<float>(kIntervals / cos0);
      p.resize(kIntervals + 1);
      for (int j = 0; j <= kIntervals; ++j) {
        const double theta_deg = std::acos(cos0 * j / kIntervals) * 180 / M_PI;
        p[j] = static_cast<float>(std::clamp(
            span > 0 ? (theta_deg - o.grazing_start_deg) / span : 1.0,
            0.0,
            1.0));
      }
    }
    float operator()(float c) const {
      const float x = std::clamp(c, 0.0f, cos_start) * per_cos;
      const int j = std::min(kIntervals - 1, static_cast<int>(x));
      const float f = x - static_cast<float>(j);
      return p[j] + f * (p[j + 1] - p[j]);
    }
  };

  // The LiDAR model of one output row from the traced ring. Each pixel's
  // randomness is two counter-based 32-bit hashes of its index, keyed by the
  // frame's seed: the first gives the noise (12 bits of quantile-table index,
  // 20 of interpolation), the second the grazing-dropout uniform (high 16
  // bits) and the edge-dropout uniform (low 16 bits). No draw depends on
  // another or on a decision, so the loop is branch-free and vectorises
  // (table lookups included).
  class LidarModel {
   public:
    LidarModel(const LidarOptions& o,
               const GrazingTable& grazing,
               uint64_t noise_seed,
               int width,
               int t0,
               int t1)
        : grazing_(grazing),
          normal_(NormalTable()),
          W_(width),
          t0_(t0),
          t1_(t1),
          max_range_m_(static_cast<float>(o.max_range_m)),
          noise_base_m_(static_cast<float>(o.noise_base_m)),
          noise_per_m_(static_cast<float>(o.noise_per_m)),
          edge_jump_m_(static_cast<float>(o.edge_jump_m)),
          edge_dropout_(static_cast<float>(o.edge_dropout)),
          medium_range_m_(static_cast<float>(o.medium_range_m)),
          low_range_m_(static_cast<float>(o.low_range_m)) {
      const uint64_t key = Mix64(noise_seed ^ 0x5851F42D4C957F2Dull);
      noise_key_ = static_cast<uint32_t>(key);
      dropout_key_ = static_cast<uint32_t>(key >> 32);
    }

    void Apply(int v,
               const TracedRow (&rows)[3],
               cv::Mat* depth_mm,
               cv::Mat* confidence) const {
      const TracedRow& row = rows[v % 3];
      // The 3×3 span from the rows' spans (rows outside the image skipped).
      const int above = std::max(t0_, v - 1), below = std::min(t1_ - 1, v + 1);
      Row(static_cast<uint32_t>(v) * static_cast<uint32_t>(W_),
          row.z.data(),
          row.range.data(),
          row.z_per_range.data(),
          row.cos_incidence.data(),
          rows[above % 3].lo.data(),
          row.lo.data(),
          rows[below % 3].lo.data(),
          rows[above % 3].hi.data(),
          row.hi.data(),
          rows[below % 3].hi.data(),
          depth_mm->ptr<uint16_t>(v),
          confidence->ptr<uint8_t>(v));
    }

   private:
    void Row(uint32_t first_pixel,
             const float* __restrict z_row,
             const float* __restrict range_row,
             const float* __restrict z_per_range_row,
             const float* __restrict cos_row,
             const float* __restrict lo_a,
             const float* __restrict lo_c,
             const float* __restrict lo_b,
             const float* __restrict hi_a,
             const float* __restrict hi_c,
             const float* __restrict hi_b,
             uint16_t* __restrict out_d,
             uint8_t* __restrict out_c) const {
      const float* __restrict normal = normal_;
      const float* __restrict graze_p = grazing_.p.data();
      const float cos_start = grazing_.cos_start;
      const float per_cos = grazing_.per_cos;
      constexpr int kLastInterval = GrazingTable::kIntervals - 1;
      constexpr float kUnit16 = 0x1.0p-16f;
      constexpr float kUnit20 = 0x1.0p-20f;
      for (int u = 0; u < W_; ++u) {
        const float z = z_row[u];
        const float range = range_row[u];
        const float cos_inc = cos_row[u];
        const bool valid =
            std::isgreater(z, 0.0f) & std::islessequal(range, max_range_m_);
        // Depth edge: the 3×3 true depths span more than edge_jump_m (a miss
        // counts as an edge).
        const float lo = std::min(std::min(lo_a[u], lo_c[u]), lo_b[u]);
        const float hi = std::max(std::max(hi_a[u], hi_c[u]), hi_b[u]);
        const bool edge = !std::islessequal(hi - lo, edge_jump_m_);

        const uint32_t counter =
            (first_pixel + static_cast<uint32_t>(u)) * 0x9E3779B9u;
        const uint32_t h_noise = Hash32(counter ^ noise_key_);
        const uint32_t h_drop = Hash32(counter ^ dropout_key_);
        const uint32_t k = h_noise >> 20;
        const float f = static_cast<float>(h_noise & 0xFFFFFu) * kUnit20;
        const float n = normal[k] + f * (normal[k + 1] - normal[k]);

        // Grazing: the dropout probability rises linearly in the angle.
        const bool grazing = std::isless(cos_inc, cos_start);
        const float x = std::min(std::max(cos_inc, 0.0f), cos_start) * per_cos;
        const int j = std::min(kLastInterval, static_cast<int>(x));
        const float g = x - static_cast<float>(j);
        const float p_graze = graze_p[j] + g * (graze_p[j + 1] - graze_p[j]);
        const float u_graze = static_cast<float>(h_drop >> 16) * kUnit16;
        const float u_edge = static_cast<float>(h_drop & 0xFFFFu) * kUnit16;
        const bool dropped = (grazing & std::isless(u_graze, p_graze)) |
                             (edge & std::isless(u_edge, edge_dropout_));

        // z of the noisy range: z · (range + sd · n) / range, rounded half up.
        const float sd = noise_base_m_ + noise_per_m_ * range;
        const float mm = 1000.0f * (z + z_per_range_row[u] * (sd * n)) + 0.5f;
        const bool kept = valid & !dropped & std::isgreaterequal(mm, 1.0f);
        out_d[u] = static_cast<uint16_t>(
            static_cast<int>(Blend(kept, std::min(mm, 65535.0f), 0.0f)));
        const int level = std::isless(range, medium_range_m_) & !grazing
                              ? 2
                              : (std::isless(range, low_range_m_) ? 1 : 0);
        out_c[u] = static_cast<uint8_t>(kept & !edge ? level : 0);
      }
    }

    const GrazingTable& grazing_;
    const float* normal_;
    uint32_t noise_key_ = 0, dropout_key_ = 0;
    int W_, t0_, t1_;
    float max_range_m_, noise_base_m_, noise_per_m_, edge_jump_m_,
        edge_dropout_, medium_range_m_, low_range_m_;
  };

  static bool ValidIntrinsics(const capture::Intrinsics& K) {
    return K.width > 0 && K.height > 0 && K.fx > 0 && K.fy > 0 &&
           std::isfinite(K.cx) && std::isfinite(K.cy);
  }

  // Sizes the outputs (zeroing them when newly allocated); false, with empty
  // outputs, for unusable intrinsics.
  static bool Prepare(const capture::Intrinsics& K,
                      cv::Mat* depth_mm,
                      cv::Mat* confidence) {
    if (!ValidIntrinsics(K)) {
      *depth_mm = cv::Mat();
      *confidence = cv::Mat();
      return false;
    }
    if (depth_mm->rows != K.height || depth_mm->cols != K.width ||
        depth_mm->type() != CV_16UC1) {
      *depth_mm = cv::Mat::zeros(K.height, K.width, CV_16UC1);
    }
    if (confidence->rows != K.height || confidence->cols != K.width ||
        confidence->type() != CV_8UC1) {
      *confidence = cv::Mat::zeros(K.height, K.width, CV_8UC1);
    }
    return true;
  }

  LidarOptions options_;
  GrazingTable grazing_;
  EmbreeErrors errors_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<float> vertices_;
  std::vector<unsigned> indices_;
};

}  // namespace

Status LidarOptions::Validate() const {
  GIST_RETURN_IF_ERROR(CheckRange("max_range_m", max_range_m, 1e-3, 20));
  GIST_RETURN_IF_ERROR(CheckRange("noise_base_m", noise_base_m, 0, 1));
  GIST_RETURN_IF_ERROR(CheckRange("noise_per_m", noise_per_m, 0, 1));
  GIST_RETURN_IF_ERROR(CheckRange(
      "grazing_start_deg", grazing_start_deg, 0, kGrazingEndDeg - 1e-6));
  GIST_RETURN_IF_ERROR(CheckRange("edge_jump_m", edge_jump_m, 1e-3, 100));
  GIST_RETURN_IF_ERROR(CheckRange("edge_dropout", edge_dropout, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("medium_range_m", medium_range_m, 0, max_range_m));
  GIST_RETURN_IF_ERROR(
      CheckRange("low_range_m", low_range_m, medium_range_m, max_range_m));
  return Ok();
}

nlohmann::json ToJson(const LidarOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  LidarOptions copy = o;
  VisitLidarFields(copy, [&](const char* key, double& v) { j[key] = v; });
  return j;
}

Result<LidarOptions> LidarOptionsFromJson(const nlohmann::json& j,
                                          const std::string& path) {
  if (!j.is_object()) {
    return InvalidArgument((path.empty() ? std::string("LidarOptions") : path) +
                           ": must be an object");
  }
  LidarOptions o;
  JsonReader r(j, path);
  VisitLidarFields(o, [&](const char* key, double& v) { r.Optional(key, v); });
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s) {
    return std::unexpected(path.empty() ? s.error()
                                        : s.error().WithContext(path));
  }
  return o;
}

Result<std::unique_ptr<DepthRenderer>> DepthRenderer::Create(
    const SceneMesh& mesh, const LidarOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  auto renderer = std::make_unique<EmbreeDepthRenderer>(options);
  GIST_RETURN_IF_ERROR(renderer->Build(mesh));
  return std::unique_ptr<DepthRenderer>(std::move(renderer));
}

}  // namespace gist::generators
