// Capture writer: the Stray Scanner layout, built in a staging folder and
// renamed into place by Finish().
//
// Numbers are written with the shortest representation that parses back to
// the same double (std::to_chars), so a written capture re-reads exactly and
// identical inputs give identical bytes. WriteFrame keeps no shared state: it
// only writes its own files; Finish() checks the files on disk.
#include <charconv>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <system_error>

#include "gist/capture/capture.h"
#include "gist/io/atomic_file.h"

namespace gist::capture {
namespace fs = std::filesystem;

namespace {

// Shortest round-trip decimal, never in exponent form, "-0" written as "0".
std::string Fmt(double v) {
  char buf[512];
  const auto [ptr, ec] =
      std::to_chars(buf, buf + sizeof buf, v + 0.0, std::chars_format::fixed);
  if (ec != std::errc()) {  // only for huge magnitudes
    const auto r = std::to_chars(buf, buf + sizeof buf, v + 0.0);
    return std::string(buf, r.ptr);
  }
  return std::string(buf, ptr);
}

std::string Join(std::initializer_list<std::string> fields) {
  std::string out;
  for (const std::string& f : fields) {
    if (!out.empty()) out += ", ";
    out += f;
  }
  return out;
}

Status ValidateIntrinsics(const Intrinsics& k, const std::string& what) {
  const bool finite = std::isfinite(k.fx) && std::isfinite(k.fy) &&
                      std::isfinite(k.cx) && std::isfinite(k.cy);
  if (!finite || k.fx <= 0 || k.fy <= 0) {
    return InvalidArgument(what + ": fx, fy = " + Fmt(k.fx) + ", " + Fmt(k.fy) +
                           ": must be finite and > 0");
  }
  if (k.width <= 0 || k.height <= 0) {
    return InvalidArgument(what + ": size " + std::to_string(k.width) + "x" +
                           std::to_string(k.height) + ": must be > 0");
  }
  if (!(k.cx >= 0 && k.cx < k.width && k.cy >= 0 && k.cy < k.height)) {
    return InvalidArgument(what + ": principal point (" + Fmt(k.cx) + ", " +
                           Fmt(k.cy) + ") is outside the image");
  }
  return Ok();
}

Status CheckAllOrNone(const fs::path& folder,
                      const std::vector<Frame>& frames,
                      const char* extension,
                      bool* any) {
  int present = 0;
  std::error_code ec;
  for (size_t i = 0; i < frames.size(); ++i) {
    present +=
        fs::exists(folder / (FrameId(static_cast<int>(i)) + extension), ec);
  }
  *any = present > 0;
  if (present == 0 || present == static_cast<int>(frames.size())) return Ok();
  for (size_t i = 0; i < frames.size(); ++i) {
    const fs::path p = folder / (FrameId(static_cast<int>(i)) + extension);
    if (!fs::exists(p, ec)) {
      return FailedPrecondition(
          p.string() + ": never written (" + folder.filename().string() +
          " must be written for every frame or for none)");
    }
  }
  return Ok();
}

}  // namespace

struct CaptureWriter::Impl {
  io::StagedDirectory stage;
  Intrinsics rgb_intrinsics;
  Options options;
  bool finished = false;
};

CaptureWriter::CaptureWriter(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
CaptureWriter::CaptureWriter(CaptureWriter&&) noexcept = default;
CaptureWriter::~CaptureWriter() = default;

Result<CaptureWriter> CaptureWriter::Create(const fs::path& dir,
                                            const Intrinsics& rgb_intrinsics,
                                            const Options& options) {
  if (options.jpeg_quality < 0 || options.jpeg_quality > 100) {
    return InvalidArgument("CaptureWriter::Options::jpeg_quality = " +
                           std::to_string(options.jpeg_quality) +
                           ": must be in [0, 100]");
  }
  GIST_RETURN_IF_ERROR(
      ValidateIntrinsics(rgb_intrinsics, "CaptureWriter rgb_intrinsics"));
  GIST_ASSIGN_OR_RETURN(
      io::StagedDirectory stage,
      io::StagedDirectory::Create(
          dir, {.kind = "capture", .inputs = {}, .force = false}));
  for (const char* sub : {"rgb", "depth", "confidence"}) {
    std::error_code ec;
    fs::create_directory(stage.path() / sub, ec);
    if (ec) {
      return IoError((stage.path() / sub).string() +
                     ": cannot create folder: " + ec.message());
    }
  }
  return CaptureWriter(std::unique_ptr<Impl>(
      new Impl{std::move(stage), rgb_intrinsics, options, false}));
}

const fs::path& CaptureWriter::staging_dir() const {
  GIST_CHECK(impl_ != nullptr, "CaptureWriter used after move");
  return impl_->stage.path();
}

Status CaptureWriter::WriteFrame(int i,
                                 const cv::Mat& rgb,
                                 const cv::Mat& depth_mm,
                                 const cv::Mat& confidence) {
  GIST_CHECK(impl_ != nullptr, "CaptureWriter used after move");
  const Impl& impl = *impl_;
  const std::string what =
      "CaptureWriter::WriteFrame(" + std::to_string(i) + ")";
  if (impl.finished) return FailedPrecondition(what + ": Finish() was called");
  if (i < 0) return InvalidArgument(what + ": frame index must be >= 0");
  const Intrinsics& k = impl.rgb_intrinsics;
  if (depth_mm.empty() || depth_mm.type() != CV_16UC1) {
    return InvalidArgument(what + ": depth must be CV_16UC1 millimetres");
  }
  if (std::abs(static_cast<double>(depth_mm.cols) * k.height /
                   (static_cast<double>(depth_mm.rows) * k.width) -
               1) > 0.01) {
    return InvalidArgument(what + ": depth " + std::to_string(depth_mm.cols) +
                           "x" + std::to_string(depth_mm.rows) +
                           " does not have the RGB aspect ratio");
  }
  if (!rgb.empty() &&
      (rgb.type() != CV_8UC3 || rgb.cols != k.width || rgb.rows != k.height)) {
    return InvalidArgument(what + ": rgb must be CV_8UC3 " +
                           std::to_string(k.width) + "x" +
                           std::to_string(k.height));
  }
  if (!confidence.empty()) {
    if (confidence.type() != CV_8UC1 || confidence.size() != depth_mm.size()) {
      return InvalidArgument(what +
                             ": confidence must be CV_8UC1 of the depth size");
    }
    double max_value = 0;
    cv::minMaxLoc(confidence, nullptr, &max_value);
    if (max_value > 2) {
      return InvalidArgument(what + ": confidence value " + Fmt(max_value) +
                             " is not in {0, 1, 2}");
    }
  }
  const std::string id = FrameId(i);
  const fs::path& root = impl.stage.path();
  if (!rgb.empty()) {
    const fs::path path = root / "rgb" / (id + ".jpg");
    std::vector<uchar> bytes;
    try {
      if (!cv::imencode(
              ".jpg",
              rgb,
              bytes,
              {cv::IMWRITE_JPEG_QUALITY, impl.options.jpeg_quality})) {
        return IoError(path.string() + ": JPEG encoding failed");
      }
    } catch (const cv::Exception& e) {
      return IoError(path.string() + ": JPEG encoding failed: " + e.what());
    }
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
        path,
        std::string_view(reinterpret_cast<const char*>(bytes.data()),
                         bytes.size())));
  }
  GIST_RETURN_IF_ERROR(
      io::WriteImageAtomic(root / "depth" / (id + ".png"), depth_mm));
  if (!confidence.empty()) {
    GIST_RETURN_IF_ERROR(
        io::WriteImageAtomic(root / "confidence" / (id + ".png"), confidence));
  }
  return Ok();
}

Status CaptureWriter::Finish(const std::vector<Frame>& frames,
                             const std::vector<ImuSample>& imu) {
  GIST_CHECK(impl_ != nullptr, "CaptureWriter used after move");
  Impl& impl = *impl_;
  if (impl.finished) {
    return FailedPrecondition("CaptureWriter::Finish: already called");
  }
  const fs::path& root = impl.stage.path();
  const fs::path final_dir = impl.stage.final_path();
  if (frames.empty()) {
    return InvalidArgument(final_dir.string() + ": a capture needs frames");
  }
  const Intrinsics& k = impl.rgb_intrinsics;

  std::string odometry =
      impl.options.per_frame_intrinsics
          ? "timestamp, frame, x, y, z, qx, qy, qz, qw, fx, fy, cx, cy, "
            "distortion_center_x, distortion_center_y\n"
          : "timestamp, frame, x, y, z, qx, qy, qz, qw\n";
  for (size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    const std::string what = "frames[" + std::to_string(i) + "]";
    if (f.index != static_cast<int>(i)) {
      return InvalidArgument(what + ".index = " + std::to_string(f.index) +
                             ": must equal its position");
    }
    if (!std::isfinite(f.timestamp_s) ||
        (i > 0 && !(f.timestamp_s > frames[i - 1].timestamp_s))) {
      return InvalidArgument(what + ".timestamp_s = " + Fmt(f.timestamp_s) +
                             ": must be finite and after the previous frame's");
    }
    const Eigen::Matrix3d r = f.world_T_camera.linear();
    const Eigen::Vector3d t = f.world_T_camera.translation();
    if (!r.allFinite() || !t.allFinite() ||
        (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
        r.determinant() < 0) {
      return InvalidArgument(what +
                             ".world_T_camera: not a finite rigid transform");
    }
    Eigen::Quaterniond q(r);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of ±q, deterministically
    std::string row = Join({Fmt(f.timestamp_s),
                            FrameId(static_cast<int>(i)),
                            Fmt(t.x()),
                            Fmt(t.y()),
                            Fmt(t.z()),
                            Fmt(q.x()),
                            Fmt(q.y()),
                            Fmt(q.z()),
                            Fmt(q.w())});
    if (impl.options.per_frame_intrinsics) {
      const Intrinsics& fk = f.rgb_intrinsics.value_or(k);
      if (f.rgb_intrinsics) {
        GIST_RETURN_IF_ERROR(ValidateIntrinsics(fk, what + ".rgb_intrinsics"));
        if (fk.width != k.width || fk.height != k.height) {
          return InvalidArgument(
              what + ".rgb_intrinsics: size " + std::to_string(fk.width) + "x" +
              std::to_string(fk.height) + " differs from the writer's " +
              std::to_string(k.width) + "x" + std::to_string(k.height));
        }
      }
      row += ", " + Join({Fmt(fk.fx), Fmt(fk.fy), Fmt(fk.cx), Fmt(fk.cy)}) +
             ",,";  // distortion centre: unknown, left empty as Stray does
    } else if (f.rgb_intrinsics) {
      return InvalidArgument(what +
                             ".rgb_intrinsics is set but "
                             "CaptureWriter::Options::per_frame_intrinsics is "
                             "false (it would be dropped)");
    }
    odometry += row + "\n";
  }

  std::string imu_csv;
  if (!imu.empty()) {
    imu_csv = "timestamp, a_x, a_y, a_z, alpha_x, alpha_y, alpha_z\n";
    for (size_t i = 0; i < imu.size(); ++i) {
      const ImuSample& s = imu[i];
      if (!std::isfinite(s.timestamp_s) || !s.accel_g.allFinite() ||
          !s.gyro_rad_s.allFinite() ||
          (i > 0 && s.timestamp_s < imu[i - 1].timestamp_s)) {
        return InvalidArgument("imu[" + std::to_string(i) +
                               "]: not finite or before the previous sample");
      }
      imu_csv += Join({Fmt(s.timestamp_s),
                       Fmt(s.accel_g.x()),
                       Fmt(s.accel_g.y()),
                       Fmt(s.accel_g.z()),
                       Fmt(s.gyro_rad_s.x()),
                       Fmt(s.gyro_rad_s.y()),
                       Fmt(s.gyro_rad_s.z())}) +
                 "\n";
    }
  }

  // Every frame's depth, and RGB / confidence for all frames or none.
  std::error_code ec;
  for (size_t i = 0; i < frames.size(); ++i) {
    const fs::path p = root / "depth" / (FrameId(static_cast<int>(i)) + ".png");
    if (!fs::exists(p, ec)) {
      return FailedPrecondition(p.string() + ": never written (WriteFrame(" +
                                std::to_string(i) + ") missing)");
    }
  }
  int depth_files = 0;
  for (fs::directory_iterator it(root / "depth", ec), end; !ec && it != end;
       it.increment(ec)) {
    ++depth_files;
  }
  if (depth_files != static_cast<int>(frames.size())) {
    return FailedPrecondition(
        (root / "depth").string() + ": " + std::to_string(depth_files) +
        " frames written but Finish() got " + std::to_string(frames.size()));
  }
  bool any_rgb = false, any_confidence = false;
  GIST_RETURN_IF_ERROR(CheckAllOrNone(root / "rgb", frames, ".jpg", &any_rgb));
  GIST_RETURN_IF_ERROR(
      CheckAllOrNone(root / "confidence", frames, ".png", &any_confidence));
  // An empty folder would read as "RGB present but missing every frame".
  if (!any_rgb) fs::remove(root / "rgb", ec);
  if (!any_confidence) fs::remove(root / "confidence", ec);

  const std::string camera_matrix = Join({Fmt(k.fx), "0", Fmt(k.cx)}) + "\n" +
                                    Join({"0", Fmt(k.fy), Fmt(k.cy)}) + "\n" +
                                    "0, 0, 1\n";
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(root / "odometry.csv", odometry));
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(root / "camera_matrix.csv", camera_matrix));
  if (!imu_csv.empty()) {
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(root / "imu.csv", imu_csv));
  }
  GIST_RETURN_IF_ERROR(impl.stage.Commit());
  impl.finished = true;
  return Ok();
}

}  // namespace gist::capture
