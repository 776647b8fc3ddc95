#include "gist/map/occupancy_builder.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gist/common/json_reader.h"

namespace gist::map {
namespace {

// The floor is searched for between these heights below the median camera:
// a handheld phone is carried between 0.3 m (waist, crouched) and 3 m (a pole
// or a tall person's raised arm) above the floor.
constexpr double kMinCameraHeightM = 0.3;
constexpr double kMaxCameraHeightM = 3.0;
// Floor histogram: 5 mm bins; a mode is found on a 5-bin (2.5 cm) window and
// refined as the mean over ±3 cm around it.
constexpr double kFloorBinM = 0.005;
constexpr int kFloorWindowHalfBins = 2;
constexpr int kFloorRefineHalfBins = 6;
// The floor is the lowest window holding at least this share of the fullest
// one: the floor dominates the points below the camera of a walk, but a large
// low table or shelf level seen from close can outnumber it, and it is always
// the lowest of them.
constexpr double kFloorModeShare = 0.25;
// A segment's own floor estimate is kept when its mode window holds this many
// points (a few sampled frames that see the floor) and it lies within
// kMaxFloorDriftM of the whole walk's floor (beyond that the segment more
// likely saw no floor and found a low shelf); else it takes the walk's.
constexpr int64_t kMinFloorPoints = 2000;
// Sampled frames per segment at least (more than floor_sample_frames when the
// walk has many segments).
constexpr int kMinFloorSamplesPerSegment = 30;
constexpr double kMaxFloorDriftM = 0.3;
// Evidence beyond this many (band, cell) entries (12 bytes each per worker)
// means poses far apart (a tracking glitch) rather than a building: with the
// default 8 bands, 2^25 is 100 m × 100 m at 5 cm.
constexpr int64_t kMaxCounters = int64_t{1} << 25;

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string Field(std::string_view prefix, std::string_view name) {
  if (prefix.empty()) return std::string(name);
  return std::string(prefix) + "." + std::string(name);
}

Status ValidateFields(std::string_view prefix, const OccupancyOptions& o) {
  auto in = [&](const char* name, double v, double lo, double hi) -> Status {
    if (!(v >= lo && v <= hi)) {
      return InvalidArgument(Field(prefix, name) + " = " + Num(v) +
                             ": must be in [" + Num(lo) + ", " + Num(hi) + "]");
    }
    return Ok();
  };
  GIST_RETURN_IF_ERROR(in("resolution_m", o.resolution_m, 0.01, 1));
  GIST_RETURN_IF_ERROR(in("min_confidence", o.min_confidence, 0, 2));
  if (!(o.max_range_m > 0 && o.max_range_m <= 20)) {
    return InvalidArgument(Field(prefix, "max_range_m") + " = " +
                           Num(o.max_range_m) + ": must be in (0, 20]");
  }
  GIST_RETURN_IF_ERROR(in("pixel_stride", o.pixel_stride, 1, 16));
  GIST_RETURN_IF_ERROR(in("frame_stride", o.frame_stride, 1, 1000));
  GIST_RETURN_IF_ERROR(in("slice_min_height_m", o.slice_min_height_m, 0.02, 1));
  if (!(o.slice_max_height_m > o.slice_min_height_m &&
        o.slice_max_height_m <= 5)) {
    return InvalidArgument(Field(prefix, "slice_max_height_m") + " = " +
                           Num(o.slice_max_height_m) + ": must be in (" +
                           Num(o.slice_min_height_m) +
                           " (slice_min_height_m), 5]");
  }
  GIST_RETURN_IF_ERROR(in("band_height_m", o.band_height_m, 0.05, 5));
  GIST_RETURN_IF_ERROR(
      in("occupied_min_frames", o.occupied_min_frames, 1, 1e6));
  GIST_RETURN_IF_ERROR(
      in("occupied_min_hit_fraction", o.occupied_min_hit_fraction, 0, 1));
  GIST_RETURN_IF_ERROR(in("free_min_frames", o.free_min_frames, 1, 1e6));
  GIST_RETURN_IF_ERROR(in("margin_m", o.margin_m, 0, 10));
  GIST_RETURN_IF_ERROR(
      in("floor_sample_frames", o.floor_sample_frames, 1, 1e6));
  GIST_RETURN_IF_ERROR(
      in("floor_segment_frames", o.floor_segment_frames, 10, 1e6));
  GIST_RETURN_IF_ERROR(in("threads", o.threads, 1, 64));
  return Ok();
}

int BandCount(const OccupancyOptions& o) {
  return std::max(
      1,
      static_cast<int>(std::ceil((o.slice_max_height_m - o.slice_min_height_m) /
                                     o.band_height_m -
                                 1e-9)));
}

// A depth pixel's fate, counted per worker and summed.
struct Counts {
  int64_t sampled = 0, no_return = 0, low_confidence = 0, out_of_range = 0;
  int64_t below_floor = 0, floor = 0, obstacle = 0, above = 0;

  void Add(const Counts& o) {
    sampled += o.sampled;
    no_return += o.no_return;
    low_confidence += o.low_confidence;
    out_of_range += o.out_of_range;
    below_floor += o.below_floor;
    floor += o.floor;
    obstacle += o.obstacle;
    above += o.above;
  }
};

// One frame's valid points in the world frame, with its camera centre.
struct FramePoints {
  Eigen::Vector3d camera_world = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points_world;
};

// Loads frame i and unprojects every stride-th pixel with a return, enough
// confidence and a range within max_range_m. Counts the rejected ones.
Status LoadFramePoints(const capture::Capture& capture,
                       int i,
                       const OccupancyOptions& o,
                       FramePoints* out,
                       Counts* counts) {
  GIST_ASSIGN_OR_RETURN(const cv::Mat depth, capture.LoadDepth(i));
  GIST_ASSIGN_OR_RETURN(const cv::Mat confidence, capture.LoadConfidence(i));
  if (confidence.size() != depth.size()) {
    return ParseError(
        (capture.dir() / "confidence" / (capture.frame(i).id + ".png"))
            .string() +
        ": size differs from its depth image");
  }
  const capture::Frame& frame = capture.frame(i);
  const capture::Intrinsics k =
      frame.rgb_intrinsics
          ? frame.rgb_intrinsics->Scaled(depth.cols, depth.rows)
          : capture.depth_intrinsics();
  const Eigen::Matrix3d r = frame.world_T_camera.linear();
  const Eigen::Vector3d t = frame.world_T_camera.translation();
  out->camera_world = t;
  out->points_world.clear();
  const int s = o.pixel_stride;
  const double max_range2 = o.max_range_m * o.max_range_m;
  for (int v = s / 2; v < depth.rows; v += s) {
    const uint16_t* d = depth.ptr<uint16_t>(v);
    const uint8_t* c = confidence.ptr<uint8_t>(v);
    const double y = (v + 0.5 - k.cy) / k.fy;
    for (int u = s / 2; u < depth.cols; u += s) {
      ++counts->sampled;
      if (d[u] == 0) {
        ++counts->no_return;
        continue;
      }
      if (c[u] < o.min_confidence) {
        ++counts->low_confidence;
        continue;
      }
      const double z = 0.001 * d[u];
      const Eigen::Vector3d p_camera(z * (u + 0.5 - k.cx) / k.fx, z * y, z);
      if (p_camera.squaredNorm() > max_range2) {
        ++counts->out_of_range;
        continue;
      }
      out->points_world.push_back(r * p_camera + t);
    }
  }
  return Ok();
}

// Runs fn(k, worker) for k in [0, n) on `threads` workers, frames claimed in
// increasing order. On failure the error of the smallest failing k is
// returned: every k below a failing one has been claimed and finished, so the
// error does not depend on timing.
template <typename Worker, typename Fn>
Status ParallelFor(int n,
                   std::vector<Worker>& workers,
                   Progress& progress,
                   const Fn& fn) {
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  int error_k = std::numeric_limits<int>::max();
  std::optional<Error> error;
  auto run = [&](Worker& w) {
    while (!failed.load(std::memory_order_relaxed)) {
      const int k = next.fetch_add(1);
      if (k >= n) return;
      Status s = fn(k, w);
      if (!s) {
        std::lock_guard lock(mu);
        if (k < error_k) {
          error_k = k;
          error = std::move(s).error();
        }
        failed = true;
        return;
      }
      progress.Advance();
    }
  };
  if (workers.size() == 1) {
    run(workers[0]);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(workers.size());
    for (Worker& w : workers) pool.emplace_back(run, std::ref(w));
    for (std::thread& t : pool) t.join();
  }
  if (error) return std::unexpected(*error);
  return Ok();
}

double Median(std::vector<double> v) {
  GIST_CHECK(!v.empty(), "median of nothing");
  const size_t mid = v.size() / 2;
  std::nth_element(
      v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 *
        (m + *std::max_element(v.begin(),
                               v.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

// The floor as estimated: one height per segment of floor_segment_frames
// used frames, linearly interpolated between segment centres (following
// vertical odometry drift), and the height of the whole walk.
struct FloorModel {
  double global_y = 0;
  std::vector<double> centre_k;  // segment centres, in used-frame indices
  std::vector<double> floor_y;   // per segment

  double At(int k) const {
    if (centre_k.size() == 1 || k <= centre_k.front()) return floor_y.front();
    if (k >= centre_k.back()) return floor_y.back();
    const auto it = std::upper_bound(centre_k.begin(), centre_k.end(), k);
    const size_t j = static_cast<size_t>(it - centre_k.begin());
    const double u = (k - centre_k[j - 1]) / (centre_k[j] - centre_k[j - 1]);
    return (1 - u) * floor_y[j - 1] + u * floor_y[j];
  }
};

// The lowest strong mode of histogram[lo_bin, hi_bin) (bin b at height
// y0 + (b + 0.5)·kFloorBinM), refined as the mean over ±3 cm; nullopt when
// its window holds fewer than min_points.
std::optional<double> FloorMode(const std::vector<int64_t>& histogram,
                                double y0,
                                int lo_bin,
                                int hi_bin,
                                int64_t min_points) {
  const int bins = static_cast<int>(histogram.size());
  lo_bin = std::max(0, lo_bin);
  hi_bin = std::min(bins, hi_bin);
  if (hi_bin <= lo_bin) return std::nullopt;
  auto window = [&](int b, int half) {
    int64_t sum = 0;
    for (int j = std::max(lo_bin, b - half);
         j <= std::min(hi_bin - 1, b + half);
         ++j)
      sum += histogram[static_cast<size_t>(j)];
    return sum;
  };
  std::vector<int64_t> smooth(static_cast<size_t>(hi_bin - lo_bin));
  for (int b = lo_bin; b < hi_bin; ++b)
    smooth[static_cast<size_t>(b - lo_bin)] = window(b, kFloorWindowHalfBins);
  const int64_t peak = *std::max_element(smooth.begin(), smooth.end());
  if (peak == 0 || peak < min_points) return std::nullopt;
  auto at = [&](int b) { return smooth[static_cast<size_t>(b - lo_bin)]; };
  int mode = lo_bin;
  while (static_cast<double>(at(mode)) <
         kFloorModeShare * static_cast<double>(peak))
    ++mode;
  while (mode + 1 < hi_bin && at(mode + 1) > at(mode)) ++mode;
  double sum = 0, weight = 0;
  for (int j = std::max(lo_bin, mode - kFloorRefineHalfBins);
       j <= std::min(hi_bin - 1, mode + kFloorRefineHalfBins);
       ++j) {
    const double n = static_cast<double>(histogram[static_cast<size_t>(j)]);
    sum += n * (y0 + (j + 0.5) * kFloorBinM);
    weight += n;
  }
  return sum / weight;
}

// The floor from histograms of sampled point heights (world y): the whole
// walk's, relative to the median camera height, and each segment's, relative
// to the segment's median camera height, kept when it has enough points and
// lies within kMaxFloorDriftM of the whole walk's.
Result<FloorModel> EstimateFloor(const capture::Capture& capture,
                                 const std::vector<int>& used,
                                 const std::vector<double>& camera_y,
                                 const OccupancyOptions& o,
                                 Progress& progress,
                                 int* frames_sampled) {
  const int n = static_cast<int>(used.size());
  const int segments =
      (n + o.floor_segment_frames - 1) / o.floor_segment_frames;
  const int m = std::min(
      n,
      std::max(o.floor_sample_frames, kMinFloorSamplesPerSegment * segments));
  *frames_sampled = m;
  const double y_min = *std::min_element(camera_y.begin(), camera_y.end());
  const double y_max = *std::max_element(camera_y.begin(), camera_y.end());
  const double y0 = y_min - kMaxCameraHeightM;
  const int bins = static_cast<int>(
      std::ceil((y_max - kMinCameraHeightM - y0) / kFloorBinM));
  struct Worker {
    std::vector<int64_t> histogram;  // segments × bins
    FramePoints points;
    Counts counts;
  };
  std::vector<Worker> workers(static_cast<size_t>(std::min(o.threads, m)));
  for (Worker& w : workers)
    w.histogram.assign(static_cast<size_t>(segments) * bins, 0);
  progress.Begin("occupancy floor", m);
  const Status s =
      ParallelFor(m, workers, progress, [&](int j, Worker& w) -> Status {
        const int k = static_cast<int>(int64_t{j} * n / m);
        GIST_RETURN_IF_ERROR(LoadFramePoints(
            capture, used[static_cast<size_t>(k)], o, &w.points, &w.counts));
        int64_t* h = w.histogram.data() +
                     static_cast<size_t>(k / o.floor_segment_frames) * bins;
        for (const Eigen::Vector3d& p : w.points.points_world) {
          const double b = std::floor((p.y() - y0) / kFloorBinM);
          if (b >= 0 && b < bins) ++h[static_cast<int>(b)];
        }
        return Ok();
      });
  progress.End();
  GIST_RETURN_IF_ERROR(s);

  std::vector<int64_t> all(static_cast<size_t>(bins), 0);
  std::vector<std::vector<int64_t>> per(static_cast<size_t>(segments),
                                        std::vector<int64_t>(bins, 0));
  for (const Worker& w : workers) {
    for (int g = 0; g < segments; ++g) {
      for (int b = 0; b < bins; ++b) {
        const int64_t c = w.histogram[static_cast<size_t>(g) * bins + b];
        per[static_cast<size_t>(g)][static_cast<size_t>(b)] += c;
        all[static_cast<size_t>(b)] += c;
      }
    }
  }
  // Bins from 3 m to 0.3 m below a camera height.
  auto range = [&](double cam_y, int* lo, int* hi) {
    *lo = static_cast<int>(
        std::floor((cam_y - kMaxCameraHeightM - y0) / kFloorBinM));
    *hi = static_cast<int>(
        std::ceil((cam_y - kMinCameraHeightM - y0) / kFloorBinM));
  };
  int lo = 0, hi = 0;
  range(Median(camera_y), &lo, &hi);
  const std::optional<double> global = FloorMode(all, y0, lo, hi, 1);
  if (!global) {
    return FailedPrecondition(
        capture.dir().string() +
        ": cannot estimate the floor height: no depth point of " +
        std::to_string(m) + " sampled frames lies " + Num(kMinCameraHeightM) +
        "–" + Num(kMaxCameraHeightM) + " m below the median camera height");
  }
  FloorModel floor;
  floor.global_y = *global;
  for (int g = 0; g < segments; ++g) {
    const int k0 = g * o.floor_segment_frames;
    const int k1 = std::min(n, k0 + o.floor_segment_frames);
    range(Median(std::vector<double>(camera_y.begin() + k0,
                                     camera_y.begin() + k1)),
          &lo,
          &hi);
    std::optional<double> y =
        FloorMode(per[static_cast<size_t>(g)], y0, lo, hi, kMinFloorPoints);
    if (!y || std::abs(*y - *global) > kMaxFloorDriftM) y = *global;
    floor.centre_k.push_back(0.5 * (k0 + k1 - 1));
    floor.floor_y.push_back(*y);
  }
  return floor;
}

// A point of the current frame in grid coordinates (cells) with its height
// above the floor.
struct GridPoint {
  double x = 0, y = 0, h = 0;
};

// One worker's evidence, counted in frames so that a frame votes at most once
// per (band, cell) and pixel density does not weigh in. Per band × cell
// (band-major): frames with an obstacle point there (hits) and frames whose
// rays crossed it without one (misses); per cell: frames whose rays crossed it
// at any height (carved). Stamps remember what the current frame already
// voted: (frame sequence << 2) | 1 for a hit, | 2 for a miss.
class Evidence {
 public:
  Evidence(size_t cells, int bands, int width)
      : cells_(cells),
        width_(width),
        bands_(cells * static_cast<size_t>(bands)),
        cells_carved_(cells) {}

  // Starts the next frame: votes of earlier frames are no longer current.
  void NextFrame() { ++seq_; }

  void Hit(int band, int col, int row) {
    Entry& e = bands_[Index(band, col, row)];
    Fresh(e);
    if (!(e.stamp & 1u)) {
      ++e.hits;
      e.stamp |= 1u;
    }
  }

  // Votes a miss in `band` for the cells of the 8-connected Bresenham line
  // from (x0, y0) (only when include_first) to (x1, y1), walking toward
  // (x1, y1), skipping cells the frame hit in that band. Stops at the first
  // cell already missed in this band by the frame: rays are carved from
  // their far end toward the camera, and beyond that cell the ray follows the
  // line to the camera another ray of the frame has carved (to rasterisation
  // jitter), which makes a frame's cost proportional to the cells it sees
  // rather than to rays × their length. All hits of a frame must be recorded
  // before its first Carve. Both ends are in the grid, hence every cell
  // between them.
  void Carve(int band, int x0, int y0, int x1, int y1, bool include_first) {
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const std::ptrdiff_t step_x = x0 < x1 ? 1 : -1;
    const std::ptrdiff_t step_y = y0 < y1 ? width_ : -width_;
    std::ptrdiff_t i = static_cast<std::ptrdiff_t>(y0) * width_ + x0;
    Entry* base = bands_.data() + static_cast<size_t>(band) * cells_;
    int err = dx + dy;
    for (int n = std::max(dx, -dy);; --n) {
      if (include_first || n < std::max(dx, -dy)) {
        Entry& e = base[i];
        Fresh(e);
        if (e.stamp & 2u) return;
        if (!(e.stamp & 1u)) ++e.misses;
        e.stamp |= 2u;
        CellEntry& c = cells_carved_[static_cast<size_t>(i)];
        if (c.stamp != seq_) {
          c.stamp = seq_;
          ++c.frames;
        }
      }
      if (n == 0) return;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        i += step_x;
      }
      if (e2 <= dx) {
        err += dx;
        i += step_y;
      }
    }
  }

  uint32_t hit_frames(size_t j) const { return bands_[j].hits; }
  uint32_t miss_frames(size_t j) const { return bands_[j].misses; }
  uint32_t carved_frames(size_t i) const { return cells_carved_[i].frames; }

  std::vector<GridPoint> points;  // scratch for the current frame
  FramePoints frame;              // scratch for the current frame
  Counts counts;

 private:
  struct Entry {
    uint32_t stamp = 0, hits = 0, misses = 0;
  };
  struct CellEntry {
    uint32_t stamp = 0, frames = 0;
  };
  size_t Index(int band, int col, int row) const {
    return static_cast<size_t>(band) * cells_ +
           static_cast<size_t>(row) * static_cast<size_t>(width_) +
           static_cast<size_t>(col);
  }
  void Fresh(Entry& e) const {
    if ((e.stamp >> 2) != seq_) e.stamp = seq_ << 2;
  }

  size_t cells_;
  int width_;
  uint32_t seq_ = 0;  // frames started; stamps keep 30 bits of it
  std::vector<Entry> bands_;
  std::vector<CellEntry> cells_carved_;
};

}  // namespace

Status OccupancyOptions::Validate() const {
  return ValidateFields("occupancy", *this);
}

nlohmann::json ToJson(const OccupancyOptions& o) {
  return nlohmann::json{
      {"resolution_m", o.resolution_m},
      {"min_confidence", o.min_confidence},
      {"max_range_m", o.max_range_m},
      {"pixel_stride", o.pixel_stride},
      {"frame_stride", o.frame_stride},
      {"slice_min_height_m", o.slice_min_height_m},
      {"slice_max_height_m", o.slice_max_height_m},
      {"band_height_m", o.band_height_m},
      {"occupied_min_frames", o.occupied_min_frames},
      {"occupied_min_hit_fraction", o.occupied_min_hit_fraction},
      {"free_min_frames", o.free_min_frames},
      {"margin_m", o.margin_m},
      {"floor_sample_frames", o.floor_sample_frames},
      {"floor_segment_frames", o.floor_segment_frames},
      {"threads", o.threads},
  };
}

Result<OccupancyOptions> OccupancyOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source) {
  OccupancyOptions o;
  // Integers are read wide and range-checked before narrowing.
  int64_t min_confidence = o.min_confidence, pixel_stride = o.pixel_stride,
          frame_stride = o.frame_stride,
          occupied_min_frames = o.occupied_min_frames,
          free_min_frames = o.free_min_frames,
          floor_sample_frames = o.floor_sample_frames,
          floor_segment_frames = o.floor_segment_frames, threads = o.threads;
  JsonReader r(j, std::string(source));
  r.Optional("resolution_m", o.resolution_m);
  r.Optional("min_confidence", min_confidence);
  r.Optional("max_range_m", o.max_range_m);
  r.Optional("pixel_stride", pixel_stride);
  r.Optional("frame_stride", frame_stride);
  r.Optional("slice_min_height_m", o.slice_min_height_m);
  r.Optional("slice_max_height_m", o.slice_max_height_m);
  r.Optional("band_height_m", o.band_height_m);
  r.Optional("occupied_min_frames", occupied_min_frames);
  r.Optional("occupied_min_hit_fraction", o.occupied_min_hit_fraction);
  r.Optional("free_min_frames", free_min_frames);
  r.Optional("margin_m", o.margin_m);
  r.Optional("floor_sample_frames", floor_sample_frames);
  r.Optional("floor_segment_frames", floor_segment_frames);
  r.Optional("threads", threads);
  GIST_RETURN_IF_ERROR(r.Finish());
  auto narrow = [&](const char* name,
                    int64_t v,
                    int64_t lo,
                    int64_t hi,
                    int& out) -> Status {
    if (v < lo || v > hi) {
      return InvalidArgument(Field(source, name) + " = " + std::to_string(v) +
                             ": must be in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "]");
    }
    out = static_cast<int>(v);
    return Ok();
  };
  GIST_RETURN_IF_ERROR(
      narrow("min_confidence", min_confidence, 0, 2, o.min_confidence));
  GIST_RETURN_IF_ERROR(
      narrow("pixel_stride", pixel_stride, 1, 16, o.pixel_stride));
  GIST_RETURN_IF_ERROR(
      narrow("frame_stride", frame_stride, 1, 1000, o.frame_stride));
  GIST_RETURN_IF_ERROR(narrow("occupied_min_frames",
                              occupied_min_frames,
                              1,
                              1'000'000,
                              o.occupied_min_frames));
  GIST_RETURN_IF_ERROR(narrow(
      "free_min_frames", free_min_frames, 1, 1'000'000, o.free_min_frames));
  GIST_RETURN_IF_ERROR(narrow("floor_sample_frames",
                              floor_sample_frames,
                              1,
                              1'000'000,
                              o.floor_sample_frames));
  GIST_RETURN_IF_ERROR(narrow("floor_segment_frames",
                              floor_segment_frames,
                              10,
                              1'000'000,
                              o.floor_segment_frames));
  GIST_RETURN_IF_ERROR(narrow("threads", threads, 1, 64, o.threads));
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

nlohmann::json ToJson(const OccupancyBuild& b) {
  return nlohmann::json{
      {"options", ToJson(b.options)},
      {"floor_height_m", b.floor_height_m},
      {"camera_height_m", b.camera_height_m},
      {"frames_total", b.frames_total},
      {"frames_used", b.frames_used},
      {"floor_frames_sampled", b.floor_frames_sampled},
      {"floor_segments", b.floor_segments},
      {"floor_min_m", b.floor_min_m},
      {"floor_max_m", b.floor_max_m},
      {"pixels",
       {{"sampled", b.pixels_sampled},
        {"no_return", b.pixels_no_return},
        {"low_confidence", b.pixels_low_confidence},
        {"out_of_range", b.pixels_out_of_range}}},
      {"points",
       {{"used", b.points_used()},
        {"below_floor", b.points_below_floor},
        {"floor", b.points_floor},
        {"obstacle", b.points_obstacle},
        {"above_slice", b.points_above_slice}}},
      {"cells",
       {{"free", b.free_cells},
        {"occupied", b.occupied_cells},
        {"unknown", b.unknown_cells}}},
      {"grid",
       {{"width", b.grid.width()},
        {"height", b.grid.height()},
        {"resolution_m", b.grid.resolution_m()},
        {"origin_m", {b.grid.origin_m().x(), b.grid.origin_m().y()}}}},
  };
}

Result<std::vector<double>> EstimateFloorHeights(
    const capture::Capture& capture,
    const OccupancyOptions& options,
    Progress& progress) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (capture.size() == 0) {
    return FailedPrecondition(capture.dir().string() +
                              ": the capture has no frames");
  }
  std::vector<int> used;
  for (int i = 0; i < capture.size(); i += options.frame_stride)
    used.push_back(i);
  std::vector<double> camera_y;
  camera_y.reserve(used.size());
  for (int i : used)
    camera_y.push_back(capture.frame(i).world_T_camera.translation().y());
  int sampled = 0;
  GIST_ASSIGN_OR_RETURN(
      const FloorModel floor,
      EstimateFloor(capture, used, camera_y, options, progress, &sampled));
  std::vector<double> out(static_cast<size_t>(capture.size()));
  for (int i = 0; i < capture.size(); ++i)
    out[static_cast<size_t>(i)] = floor.At(i / options.frame_stride);
  return out;
}

Result<OccupancyBuild> BuildOccupancy(const capture::Capture& capture,
                                      const OccupancyOptions& options,
                                      Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  GIST_RETURN_IF_ERROR(options.Validate());
  if (capture.size() == 0) {
    return FailedPrecondition(capture.dir().string() +
                              ": the capture has no frames");
  }
  const OccupancyOptions& o = options;
  OccupancyBuild out;
  out.options = o;
  out.frames_total = capture.size();
  std::vector<int> used;
  for (int i = 0; i < capture.size(); i += o.frame_stride) used.push_back(i);
  out.frames_used = static_cast<int>(used.size());

  std::vector<double> camera_y;
  camera_y.reserve(used.size());
  for (int i : used)
    camera_y.push_back(capture.frame(i).world_T_camera.translation().y());
  GIST_ASSIGN_OR_RETURN(
      const FloorModel floor,
      EstimateFloor(
          capture, used, camera_y, o, progress, &out.floor_frames_sampled));
  // Reported: the floor and the camera height above it at the median frame
  // (with vertical drift the whole walk's histogram smears over its range).
  std::vector<double> floor_at(used.size()), camera_h(used.size());
  for (size_t k = 0; k < used.size(); ++k) {
    floor_at[k] = floor.At(static_cast<int>(k));
    camera_h[k] = camera_y[k] - floor_at[k];
  }
  out.floor_height_m = Median(floor_at);
  out.camera_height_m = Median(camera_h);
  out.floor_segments = static_cast<int>(floor.floor_y.size());
  out.floor_min_m =
      *std::min_element(floor.floor_y.begin(), floor.floor_y.end());
  out.floor_max_m =
      *std::max_element(floor.floor_y.begin(), floor.floor_y.end());

  // Evidence grid: every camera position padded by the range (no point can
  // fall outside it) and a cell, origin on a multiple of the resolution.
  const double res = o.resolution_m;
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (int i : used) {
    const Eigen::Vector3d t = capture.frame(i).world_T_camera.translation();
    const Eigen::Vector2d p(t.x(), -t.z());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double pad = o.max_range_m + res;
  const int64_t col0 = static_cast<int64_t>(std::floor((lo.x() - pad) / res));
  const int64_t row0 = static_cast<int64_t>(std::floor((lo.y() - pad) / res));
  const int64_t cols =
      static_cast<int64_t>(std::ceil((hi.x() + pad) / res)) - col0;
  const int64_t rows =
      static_cast<int64_t>(std::ceil((hi.y() + pad) / res)) - row0;
  if (cols * rows * BandCount(o) > kMaxCounters) {
    return FailedPrecondition(
        capture.dir().string() + ": the camera positions span " +
        Num(hi.x() - lo.x()) + " m × " + Num(hi.y() - lo.y()) +
        " m, a grid of " + std::to_string(cols) + " × " + std::to_string(rows) +
        " cells at " + Num(res) + " m with " + std::to_string(BandCount(o)) +
        " height bands (more than 2^25 band cells); check odometry.csv, or "
        "raise resolution_m or band_height_m");
  }
  const int width = static_cast<int>(cols), height = static_cast<int>(rows);
  const size_t cells = static_cast<size_t>(cols * rows);

  const double inv_res = 1.0 / res;
  const double smin = o.slice_min_height_m, smax = o.slice_max_height_m;
  // Grid coordinates (in cells) of a world point's floor projection.
  auto grid_x = [&](const Eigen::Vector3d& p) {
    return p.x() * inv_res - static_cast<double>(col0);
  };
  auto grid_y = [&](const Eigen::Vector3d& p) {
    return -p.z() * inv_res - static_cast<double>(row0);
  };
  auto cell = [](double g, int size) {
    return std::clamp(static_cast<int>(std::floor(g)), 0, size - 1);
  };

  // Evidence per height band of the slice (band 0 also takes the ray parts
  // below the slice, near floor hits): band-major, bands × cells counters.
  const double band_h = o.band_height_m;
  const int bands = BandCount(o);
  auto band_of = [&](double h) {
    return std::clamp(
        static_cast<int>(std::floor((h - smin) / band_h)), 0, bands - 1);
  };
  // Votes misses along the part [ta, tb] of the ray from the camera c (grid
  // coordinates, height above the floor) to the point p, from the point end
  // toward the camera, split where the ray crosses band boundaries, each
  // piece in its band. The point's own cell is included when include_point.
  auto carve = [&](Evidence& e,
                   const GridPoint& c,
                   const GridPoint& p,
                   double ta,
                   double tb,
                   bool include_point) {
    const int b_near = band_of(c.h + ta * (p.h - c.h));
    int b = band_of(c.h + tb * (p.h - c.h));
    const int dir = b_near > b ? 1 : -1;
    double t = tb;
    int x0 = cell(c.x + t * (p.x - c.x), width);
    int y0 = cell(c.y + t * (p.y - c.y), height);
    for (bool first = true;; b += dir, first = false) {
      const bool last = b == b_near;
      double t_next = ta;
      if (!last) {  // b_near != b: the ray is not level, p.h != c.h
        const double boundary = smin + (dir > 0 ? b + 1 : b) * band_h;
        t_next = std::clamp((boundary - c.h) / (p.h - c.h), ta, t);
      }
      const int x1 = cell(c.x + t_next * (p.x - c.x), width);
      const int y1 = cell(c.y + t_next * (p.y - c.y), height);
      // A piece's far cell belongs to the previous piece, but the first's.
      e.Carve(b, x0, y0, x1, y1, first && include_point);
      if (last) break;
      t = t_next;
      x0 = x1;
      y0 = y1;
    }
  };

  const int n_workers = static_cast<int>(
      std::min<int64_t>(o.threads, static_cast<int64_t>(used.size())));
  std::vector<Evidence> workers;
  workers.reserve(static_cast<size_t>(n_workers));
  for (int t = 0; t < n_workers; ++t) workers.emplace_back(cells, bands, width);
  progress.Begin("occupancy", static_cast<int64_t>(used.size()));
  const Status s = ParallelFor(
      static_cast<int>(used.size()),
      workers,
      progress,
      [&](int k, Evidence& e) -> Status {
        GIST_RETURN_IF_ERROR(LoadFramePoints(
            capture, used[static_cast<size_t>(k)], o, &e.frame, &e.counts));
        e.NextFrame();
        const double floor_y = floor.At(k);
        const Eigen::Vector3d& cw = e.frame.camera_world;
        const GridPoint c{grid_x(cw), grid_y(cw), cw.y() - floor_y};
        // Hits first, so that no ray of this frame votes a miss where the
        // frame saw an obstacle at that height.
        e.points.clear();
        for (const Eigen::Vector3d& pw : e.frame.points_world) {
          const GridPoint p{grid_x(pw), grid_y(pw), pw.y() - floor_y};
          if (p.h < -smin) {
            ++e.counts.below_floor;
            continue;
          }
          if (p.h > smax) {
            ++e.counts.above;
          } else if (p.h < smin) {
            ++e.counts.floor;
          } else {
            ++e.counts.obstacle;
            e.Hit(band_of(p.h), cell(p.x, width), cell(p.y, height));
          }
          e.points.push_back(p);
        }
        for (const GridPoint& p : e.points) {
          // The part [t_begin, t_end] of the ray c → p at most smax high.
          double t_begin = 0, t_end = 1;
          if (p.h > smax) {
            if (c.h >= smax) continue;
            t_end = (smax - c.h) / (p.h - c.h);
          } else if (c.h > smax) {
            t_begin = (c.h - smax) / (c.h - p.h);
          }
          // Obstacle points do not carve their own cell.
          carve(e, c, p, t_begin, t_end, p.h < smin || p.h > smax);
        }
        return Ok();
      });
  progress.End();
  GIST_RETURN_IF_ERROR(s);

  // Sum the workers (integer adds commute: any split gives the same totals)
  // and decide each cell: occupied when any band is, else free when rays
  // crossed it.
  Counts counts;
  for (const Evidence& e : workers) counts.Add(e.counts);
  std::vector<Cell> decided(cells, Cell::kUnknown);
  int min_col = width, min_row = height, max_col = -1, max_row = -1;
  for (size_t i = 0; i < cells; ++i) {
    Cell value = Cell::kUnknown;
    for (int b = 0; b < bands && value == Cell::kUnknown; ++b) {
      const size_t j = static_cast<size_t>(b) * cells + i;
      uint64_t hits = 0, misses = 0;
      for (const Evidence& e : workers) {
        hits += e.hit_frames(j);
        misses += e.miss_frames(j);
      }
      if (hits >= static_cast<uint64_t>(o.occupied_min_frames) &&
          static_cast<double>(hits) >= o.occupied_min_hit_fraction *
                                           static_cast<double>(hits + misses)) {
        value = Cell::kOccupied;
      }
    }
    uint64_t carved = 0;
    for (const Evidence& e : workers) carved += e.carved_frames(i);
    if (value == Cell::kUnknown &&
        carved >= static_cast<uint64_t>(o.free_min_frames)) {
      value = Cell::kFree;
    }
    if (value == Cell::kUnknown) continue;
    decided[i] = value;
    const int col = static_cast<int>(i % static_cast<size_t>(width));
    const int row = static_cast<int>(i / static_cast<size_t>(width));
    min_col = std::min(min_col, col);
    max_col = std::max(max_col, col);
    min_row = std::min(min_row, row);
    max_row = std::max(max_row, row);
  }
  out.pixels_sampled = counts.sampled;
  out.pixels_no_return = counts.no_return;
  out.pixels_low_confidence = counts.low_confidence;
  out.pixels_out_of_range = counts.out_of_range;
  out.points_below_floor = counts.below_floor;
  out.points_floor = counts.floor;
  out.points_obstacle = counts.obstacle;
  out.points_above_slice = counts.above;

  // Crop to the known cells plus the margin (which may reach past the
  // evidence grid: unknown there too). The origin stays on the lattice.
  if (max_col < 0) {  // nothing known: a margin around the first camera
    const Eigen::Vector3d c =
        capture.frame(used[0]).world_T_camera.translation();
    min_col = max_col = cell(grid_x(c), width);
    min_row = max_row = cell(grid_y(c), height);
  }
  const int margin = static_cast<int>(std::ceil(o.margin_m * inv_res - 1e-9));
  const int c_begin = min_col - margin, r_begin = min_row - margin;
  const int out_w = max_col - min_col + 1 + 2 * margin;
  const int out_h = max_row - min_row + 1 + 2 * margin;
  out.grid =
      OccupancyGrid(out_w,
                    out_h,
                    res,
                    Eigen::Vector2d(static_cast<double>(col0 + c_begin) * res,
                                    static_cast<double>(row0 + r_begin) * res),
                    Cell::kUnknown);
  for (int row = std::max(0, r_begin); row < std::min(height, r_begin + out_h);
       ++row) {
    for (int col = std::max(0, c_begin); col < std::min(width, c_begin + out_w);
         ++col) {
      const Cell value =
          decided[static_cast<size_t>(row) * static_cast<size_t>(width) +
                  static_cast<size_t>(col)];
      if (value != Cell::kUnknown)
        out.grid.set(col - c_begin, row - r_begin, value);
    }
  }
  out.free_cells = out.grid.Count(Cell::kFree);
  out.occupied_cells = out.grid.Count(Cell::kOccupied);
  out.unknown_cells = out.grid.Count(Cell::kUnknown);
  out.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return out;
}

}  // namespace gist::map
