// clang-format off
// A phone RGB-D capture directory in the Stray Scanner layout, as real scans
// and the simulator write it:
//
//   rgb/000000.jpg ...         960×720 colour (or rgb.mp4; RGB may be absent)
//   depth/000000.png ...       uint16 millimetres, 256×192; 0 = no return
//   confidence/000000.png ...  uint8 in {0, 1, 2} (ARKit low / medium / high)
//   odometry.csv               "timestamp, frame, x, y, z, qx, qy, qz, qw", or
//                              15 columns with per-frame "fx, fy, cx, cy, ...";
//                              columns keyed by name
//   camera_matrix.csv          3×3 K at RGB resolution: "fx, 0, cx" / "0, fy, cy" / "0, 0, 1"
//   imu.csv                    optional: "timestamp, a_x, a_y, a_z, alpha_x, alpha_y,
//                              alpha_z" (G, rad/s)
//
// Poses are camera-to-world: world +y up (gravity along −y), camera axes as
// OpenCV (+x right, +y down, +z forward). Depth intrinsics are K scaled to the
// depth resolution. Synthetic captures add a ground-truth sidecar folder,
// which this reader never opens.
//
//   GIST_ASSIGN_OR_RETURN(auto capture, Capture::Open("scan/"));
//   for (int i = 0; i < capture.size(); ++i) {
//     GIST_ASSIGN_OR_RETURN(cv::Mat depth_mm, capture.LoadDepth(i));
//     const Eigen::Isometry3d& world_T_camera = capture.frame(i).world_T_camera;
//   }
// clang-format on
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"

namespace gist::capture {

inline constexpr int kDepthWidth = 256;
inline constexpr int kDepthHeight = 192;

// Pinhole intrinsics for an image of width × height pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  // The same camera at another resolution (scales focal lengths and centre).
  Intrinsics Scaled(int new_width, int new_height) const;
  Eigen::Matrix3d K() const;
};

struct Frame {
  int index = 0;           // position in the capture, 0-based
  std::string id;          // "000042": names the image files
  double timestamp_s = 0;  // device clock
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  std::optional<Intrinsics> rgb_intrinsics;  // per-frame K (15-column odometry)
};

struct ImuSample {
  double timestamp_s = 0;
  Eigen::Vector3d accel_g = Eigen::Vector3d::Zero();  // in G, device axes
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
};

class Capture {
 public:
  // Opens and validates the directory (odometry, intrinsics, frame files
  // present and counted). Images load lazily. Errors name the file and line.
  static Result<Capture> Open(const std::filesystem::path& dir);

  int size() const { return static_cast<int>(frames_.size()); }
  const Frame& frame(int i) const { return frames_[i]; }
  const std::vector<Frame>& frames() const { return frames_; }
  const Intrinsics& rgb_intrinsics() const { return rgb_intrinsics_; }
  // rgb_intrinsics() scaled to the depth resolution.
  const Intrinsics& depth_intrinsics() const { return depth_intrinsics_; }
  bool has_rgb() const { return has_rgb_; }
  bool has_confidence() const { return has_confidence_; }
  const std::vector<ImuSample>& imu() const { return imu_; }
  const std::filesystem::path& dir() const { return dir_; }
  // The same capture with frame i's camera-to-world pose replaced by
  // poses[i] (refined poses); images still load from dir(). InvalidArgument
  // when the count differs or a pose is not finite.
  Result<Capture> WithPoses(const std::vector<Eigen::Isometry3d>& poses) const;

  // CV_16UC1 millimetres at depth resolution; validated size and bit depth.
  Result<cv::Mat> LoadDepth(int i) const;
  // CV_8UC1 in {0,1,2}; all 2 when the capture has no confidence maps.
  Result<cv::Mat> LoadConfidence(int i) const;
  // CV_8UC3 BGR at RGB resolution. Fails when the capture has no RGB.
  Result<cv::Mat> LoadRgb(int i) const;
  // The same frame at 1/reduce of its size (reduce 1, 2, 4 or 8; sizes round
  // up): JPEG frames decode directly at that scale (libjpeg's DCT scaling,
  // several times faster than a full decode), video frames are resized.
  Result<cv::Mat> LoadRgb(int i, int reduce) const;

 private:
  std::filesystem::path dir_;
  std::vector<Frame> frames_;
  Intrinsics rgb_intrinsics_;
  Intrinsics depth_intrinsics_;
  bool has_rgb_ = false;
  bool has_rgb_video_ = false;
  bool has_confidence_ = false;
  std::vector<ImuSample> imu_;
};

// Writes a capture directory in the same layout. Frames may be written from
// several threads (each call writes its own files); Finish() writes
// odometry.csv, camera_matrix.csv and imu.csv and renames the staging folder
// into place, so an interrupted write never leaves a complete-looking capture.
class CaptureWriter {
 public:
  struct Options {
    int jpeg_quality = 92;             // rgb/NNNNNN.jpg
    bool per_frame_intrinsics = true;  // write the 15-column odometry.csv
  };
  static Result<CaptureWriter> Create(const std::filesystem::path& dir,
                                      const Intrinsics& rgb_intrinsics,
                                      const Options& options);
  CaptureWriter(CaptureWriter&&) noexcept;
  ~CaptureWriter();

  // The folder being written (for sidecars such as the simulator's ground-truth
  // folder).
  const std::filesystem::path& staging_dir() const;

  // Thread-safe for distinct i. `rgb` may be empty (no RGB), `confidence` too.
  Status WriteFrame(int i,
                    const cv::Mat& rgb,
                    const cv::Mat& depth_mm,
                    const cv::Mat& confidence);
  // Poses, in frame order; frame i's files must have been written.
  Status Finish(const std::vector<Frame>& frames,
                const std::vector<ImuSample>& imu);

 private:
  struct Impl;
  explicit CaptureWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// "000042"
std::string FrameId(int i);

}  // namespace gist::capture
