// A handheld scanning walk through a store, as the paper's capture: from the
// entrance through every aisle, phone at chest height with natural bob,
// 0.3–0.6 m/s, looking along the aisle with sweeps toward each shelf face and a
// slight downward pitch; 60 Hz true poses, plus the odometry a visual-inertial
// tracker would report (drifting, and optionally jumping back toward the truth
// when it relocalises).
//
//   auto walk = PlanScanWalk(scene, TrajectoryOptions{}, seed);
//   walk->truth[i].world_T_camera   // ground truth (camera-to-world, OpenCV
//   camera axes) walk->odometry[i]               // what odometry.csv carries
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/scenes/scene.h"

namespace gist::generators {

struct TrajectoryOptions {
  // Pose rate (ARKit's). Range [1, 240].
  double pose_rate_hz = 60.0;
  // A frame is written every frame_every-th pose (6 → 10 fps). Range [1, 600].
  int frame_every = 6;
  // Total walk duration; the walking speed is chosen in [min_speed, max_speed]
  // to come close to it, with scanning pauses if the route is short. 0 = walk
  // at the mean speed. The paper's capture: 14.5 min = 870 s. Range [0, 36000].
  double target_duration_s = 870.0;
  double min_speed_m_s = 0.3;
  double max_speed_m_s = 0.6;
  // Phone height above the floor and its vertical bob (amplitude, per step).
  double eye_height_m = 1.35;
  double bob_amplitude_m = 0.015;
  double step_frequency_hz = 1.8;
  // Downward pitch of the camera and the yaw sweep toward shelf faces.
  double pitch_down_deg = 10.0;
  double sweep_amplitude_deg = 60.0;
  // Every shelf face is passed within this distance. Range [0.3, 5].
  double coverage_distance_m = 1.5;
  // Visual-inertial drift: translation error as a fraction of distance walked,
  // and yaw drift rate. 0 = perfect odometry.
  double drift_translation_fraction = 0.01;
  double drift_yaw_deg_per_min = 0.5;
  // Relocalisation, as ARKit does when it recognises a place seen before: at
  // events of a Poisson process over the walk's time (mean rate per minute;
  // 0 = never, and the odometry is exactly the drift above) the odometry
  // jumps back toward the truth in one pose. Range [0, 60].
  double relocalization_rate_per_min = 0.0;
  // At each event this fraction of the drift accumulated so far (yaw offset
  // and translation offset alike) is removed at once; drift then keeps
  // accumulating from the reduced state. 1 = back on the truth. Range [0, 1].
  double relocalization_correction_fraction = 0.7;

  Status Validate() const;
};

nlohmann::json ToJson(const TrajectoryOptions& o);
Result<TrajectoryOptions> TrajectoryOptionsFromJson(const nlohmann::json& j,
                                                    const std::string& path);

struct TimedPose {
  double timestamp_s = 0;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
};

struct Trajectory {
  std::vector<TimedPose> truth;     // every pose, 60 Hz
  std::vector<TimedPose> odometry;  // same timestamps, with drift
  double length_m = 0;              // distance walked
};

Result<Trajectory> PlanScanWalk(const scenes::Scene& scene,
                                const TrajectoryOptions& options,
                                uint64_t seed);

// IMU samples (accelerometer in G including gravity, gyro in rad/s, both in the
// device frame) differentiated from the true poses, one per pose.
std::vector<capture::ImuSample> ImuFromTrajectory(
    const std::vector<TimedPose>& truth);

}  // namespace gist::generators
