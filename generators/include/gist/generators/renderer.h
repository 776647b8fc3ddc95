// Simulated phone sensors over a SceneMesh:
//
//  * DepthRenderer: Embree 3 ray casting at 256×192 with a LiDAR model: range
//    limit, noise growing with range, dropouts at grazing angles and depth
//    edges, and ARKit-style confidence 0/1/2 derived from them.
//  * ColorRenderer: OSMesa (llvmpipe) rasterisation at 960×720 of textured,
//    shaded geometry, motion blur from the camera's motion, and per-pixel
//    instance ids (ground truth only).
//
// Poses are camera-to-world in the ARKit-style world (+y up) with OpenCV
// camera axes (+x right, +y down, +z forward), as odometry.csv stores them.
// One DepthRenderer may be used from several threads; a ColorRenderer owns an
// OSMesa context and is used by one thread (make one per thread).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/generators/scene_mesh.h"

namespace gist::generators {

// Range is the distance along the ray; the images store z-depth (along the
// optical axis), as ARKit's depth map does.
struct LidarOptions {
  // Returns beyond this are dropped (depth 0). iPhone LiDAR: ~5 m. Range (0,
  // 20].
  double max_range_m = 5.0;
  // Gaussian range noise sd = noise_base_m + noise_per_m · range.
  double noise_base_m = 0.002;
  double noise_per_m = 0.004;
  // Incidence angle (from the surface normal) past which returns start dropping
  // out; all are gone at 88°. Degrees.
  double grazing_start_deg = 70.0;
  // A pixel whose 3×3 neighbourhood spans more than this depth jump is a depth
  // edge: low confidence, and dropped with probability edge_dropout.
  double edge_jump_m = 0.15;
  double edge_dropout = 0.5;
  // Confidence: 2 (high) below medium_range_m and away from edges and grazing
  // angles, 1 (medium) up to low_range_m, else 0.
  double medium_range_m = 3.0;
  double low_range_m = 4.5;

  Status Validate() const;
};

struct ColorOptions {
  // Motion blur: the exposure integrates this many sub-frames between the
  // previous and the current pose, over exposure_s. 1 = no blur.
  int blur_samples = 4;
  double exposure_s = 0.016;
  // Ambient + headlight-free overhead lighting.
  double ambient = 0.45;

  Status Validate() const;
};

nlohmann::json ToJson(const LidarOptions& o);
nlohmann::json ToJson(const ColorOptions& o);
Result<LidarOptions> LidarOptionsFromJson(const nlohmann::json& j,
                                          const std::string& path);
Result<ColorOptions> ColorOptionsFromJson(const nlohmann::json& j,
                                          const std::string& path);

class DepthRenderer {
 public:
  // Builds the Embree BVH over the mesh (kept by reference: it must outlive the
  // renderer).
  static Result<std::unique_ptr<DepthRenderer>> Create(
      const SceneMesh& mesh, const LidarOptions& options);
  virtual ~DepthRenderer() = default;

  // depth_mm: CV_16UC1 (0 = no return), confidence: CV_8UC1 in {0,1,2}, at the
  // intrinsics' resolution. `noise_seed` makes the noise reproducible per
  // frame.
  virtual void Render(const Eigen::Isometry3d& world_T_camera,
                      const capture::Intrinsics& K,
                      uint64_t noise_seed,
                      cv::Mat* depth_mm,
                      cv::Mat* confidence) const = 0;

  // Plain primary rays, no sensor model: CV_32FC1 metres along z (0 = miss).
  // The reference for the renderer's throughput.
  virtual void RenderRaw(const Eigen::Isometry3d& world_T_camera,
                         const capture::Intrinsics& K,
                         cv::Mat* depth_m) const = 0;

  // Renders rows [row_begin, row_end) only (for splitting work by row strips).
  virtual void RenderRows(const Eigen::Isometry3d& world_T_camera,
                          const capture::Intrinsics& K,
                          uint64_t noise_seed,
                          int row_begin,
                          int row_end,
                          cv::Mat* depth_mm,
                          cv::Mat* confidence) const = 0;
};

class ColorRenderer {
 public:
  // Creates an OSMesa context of K's size and uploads the mesh and textures.
  static Result<std::unique_ptr<ColorRenderer>> Create(
      const SceneMesh& mesh,
      const capture::Intrinsics& K,
      const ColorOptions& options);
  virtual ~ColorRenderer() = default;

  // rgb: CV_8UC3 BGR; instance_ids: CV_32SC1 (instance id per pixel, see
  // scene_mesh.h). Motion blur integrates from previous_world_T_camera to
  // world_T_camera; pass the same pose twice for none. Instance ids are those
  // of the current pose, unblurred.
  virtual Status Render(const Eigen::Isometry3d& previous_world_T_camera,
                        const Eigen::Isometry3d& world_T_camera,
                        cv::Mat* rgb,
                        cv::Mat* instance_ids) = 0;
};

}  // namespace gist::generators
