// `gist render`: a generated store → the capture directory a phone would have
// recorded walking it (Stray Scanner layout, see gist/capture/capture.h), plus
// ground truth that only metrics read:
//
//   CAPTURE/rgb/ depth/ confidence/ odometry.csv camera_matrix.csv imu.csv
//   CAPTURE/ground_truth/scene.json, catalogue.json   copies of the store
//   CAPTURE/ground_truth/poses.csv                    true pose of every frame
//   CAPTURE/ground_truth/trajectory.csv               every true 60 Hz pose
//   CAPTURE/ground_truth/instances/NNNNNN.png         uint16 instance index per
//   RGB pixel CAPTURE/ground_truth/instances.json               index →
//   instance id (scene_mesh.h) CAPTURE/ground_truth/contact_sheet.png sampled
//   RGB, depth, instances
//
// Frames are rendered on all cores, each worker with its own OSMesa context,
// and written as they complete; output is identical for any thread count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "gist/capture/capture.h"
#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/generators/renderer.h"
#include "gist/generators/trajectory.h"

namespace gist::generators {

struct RenderOptions {
  TrajectoryOptions trajectory;
  LidarOptions lidar;
  ColorOptions color;
  // Render only the first `max_frames` frames (0 = all). Range >= 0.
  int max_frames = 0;
  // RGB camera (the paper's: 960×720). Depth is 256×192 with the same field of
  // view.
  int rgb_width = 960;
  int rgb_height = 720;
  // Horizontal field of view of the RGB camera (an iPhone's wide camera: ~60°
  // at 4:3). Range (20, 120).
  double horizontal_fov_deg = 60.0;
  // Worker threads; 0 = every core.
  int threads = 0;

  Status Validate() const;
};

nlohmann::json ToJson(const RenderOptions& o);
Result<RenderOptions> RenderOptionsFromJson(const nlohmann::json& j,
                                            const std::string& path);

struct RenderSummary {
  int frames = 0;
  int poses = 0;
  double walk_length_m = 0;
  double walk_duration_s = 0;
  double seconds_total = 0;
  double seconds_rendering = 0;
};

// Reads SCENE_DIR/scene.json and catalogue.json (as `gist generate` writes
// them) and writes the capture to `out_dir` atomically.
Result<RenderSummary> RenderCapture(const std::filesystem::path& scene_dir,
                                    const std::filesystem::path& out_dir,
                                    const RenderOptions& options,
                                    uint64_t seed,
                                    Progress& progress = NullProgress());

// The RGB intrinsics RenderCapture uses.
capture::Intrinsics RgbIntrinsics(const RenderOptions& options);

}  // namespace gist::generators
