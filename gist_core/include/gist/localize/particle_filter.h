// The semantic particle filter: the step the paper names as future work
// (§4.3, §6 "Semantic Aliasing"): the one-shot localizer's cosine scores as
// the measurement likelihood, fused with odometry over a walk so that
// mirrored and repeated views (same labels, different place) are told apart
// by where the walk could have come from.
//
//   SemanticParticleFilter pf(pose_map, ParticleFilterOptions{});
//   pf.InitFromHypotheses(first_query.top);     // or pf.InitUniform()
//   for each frame: pf.Predict(OdometryDelta(prev, cur));
//                   localizer.ScoreAll(query_i, &scores); pf.Update(scores);
//                   ParticleStep s = pf.Estimate();
//
// State: particles (x, y, heading) in the map frame, equal weights after
// each resampling.
//   init     from hypotheses: each particle picks one of the top-k (uniformly)
//            and is jittered by N(0, init_sigma_m²) per axis and
//            N(0, init_sigma_heading²); init_uniform_fraction of them (and
//            all with InitUniform) are drawn uniformly over the pose map's
//            free cells (uniform within the cell, uniform heading).
//   predict  the odometry increment (dx, dy in the previous body frame, dθ)
//            composed onto each particle with Gaussian noise: translation
//            sd = motion_sigma_min_m + motion_sigma_fraction · |d|, per
//            axis; heading sd = motion_sigma_heading_deg +
//            motion_sigma_heading_fraction · |dθ|.
//   update   a particle's score is the cosine score of the pose-map pose at
//            its cell and nearest heading bin (off_map_score when its cell
//            has no pose: not free space); log w += score / temperature.
//   resample systematic, when the effective sample size falls below
//            resample_ess_fraction · N; then random_fraction of the
//            particles are redrawn uniformly (recovery from a wrong lock).
//   estimate the 3 × 3-cell window of the lattice with the most weight; the
//            weighted mean position and circular-mean heading of its
//            particles; spread = weighted RMS distance of all particles from
//            it; converged = spread < converged_spread_m.
//
// Randomness comes from one Rng(seed): the same inputs give the same poses.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string_view>
#include <vector>

#include "gist/common/random.h"
#include "gist/common/status.h"
#include "gist/localize/localizer.h"
#include "gist/localize/pose_map.h"

namespace gist::localize {

struct ParticleFilterOptions {
  // Particle count. Range [10, 1000000].
  int particles = 3000;
  // Initialise uniformly over free space instead of from the first query.
  bool init_uniform = false;
  // Hypotheses of the first measured frame that seed the particles. Range
  // [1, 1000].
  int init_k = 20;
  // Share of particles drawn uniformly even when seeded. Range [0, 1].
  double init_uniform_fraction = 0.3;
  // Seed jitter. Metres range [0, 10]; degrees range [0, 180].
  double init_sigma_m = 0.35;
  double init_sigma_heading_deg = 20.0;
  // Motion noise (see above). Ranges [0, 1], [0, 1] m, [0, 90]°, [0, 1].
  double motion_sigma_fraction = 0.1;
  double motion_sigma_min_m = 0.03;
  double motion_sigma_heading_deg = 3.0;
  double motion_sigma_heading_fraction = 0.1;
  // Likelihood: w ∝ exp(score / score_temperature). Range (0, 10].
  double score_temperature = 0.04;
  // Score of a particle outside free space. Range [−1, 1].
  double off_map_score = 0.0;
  // Resample when ESS < this fraction of N. Range (0, 1].
  double resample_ess_fraction = 0.5;
  // Share redrawn uniformly at each resampling. Range [0, 1].
  double random_fraction = 0.01;
  // Converged when the spread is below this. Metres, range (0, 100].
  double converged_spread_m = 1.0;
  uint64_t seed = 1;

  // InvalidArgument naming the field.
  Status Validate() const;
};
nlohmann::json ToJson(const ParticleFilterOptions& o);
Result<ParticleFilterOptions> ParticleFilterOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

// A planar pose in the map frame.
struct Pose2d {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  double heading_rad = 0;
};
// The camera's map-frame pose: position (world x, −world z), heading of the
// optical axis (camera +z) projected on the floor.
Pose2d CameraPose2d(const Eigen::Isometry3d& world_T_camera);
// (dx, dy, dθ) of `to` in the body frame of `from` (x forward along the
// heading, y to its left).
Eigen::Vector3d OdometryDelta(const Pose2d& from, const Pose2d& to);

struct ParticleStep {
  Pose2d estimate;
  double spread_m = 0;
  bool converged = false;
  bool measured = false;  // a measurement was applied at this step
  double ess = 0;         // effective sample size after the update
};

class SemanticParticleFilter {
 public:
  // GIST_CHECKs valid options and a non-empty map.
  SemanticParticleFilter(const PoseMap& map,
                         const ParticleFilterOptions& options);

  void InitUniform();
  // Falls back to InitUniform when `top` is empty.
  void InitFromHypotheses(const std::vector<Hypothesis>& top);
  void Predict(const Eigen::Vector3d& delta_body);
  // `scores`: one per pose of the map (Localizer::ScoreAll).
  void Update(std::span<const float> scores);
  ParticleStep Estimate() const;

  struct Particle {
    double x = 0, y = 0, heading = 0;
  };
  const std::vector<Particle>& particles() const { return particles_; }

 private:
  Particle UniformParticle();
  void Resample();

  const PoseMap& map_;
  ParticleFilterOptions options_;
  Rng rng_;
  std::vector<Particle> particles_;
  std::vector<double> log_w_;
  std::vector<int32_t> free_cells_;  // lattice cells with poses
  double last_ess_ = 0;
};

// A whole walk: frame i has odometry[i] and, when queries[i] is non-empty,
// the query embedding of that frame. The filter initialises at the first
// measured frame (from its top init_k, or uniformly) and steps every frame
// after; frames before it get the odometry-free estimate of "not started"
// (measured false, converged false, estimate = odometry). Errors: sizes
// disagree, invalid options, an empty pose map.
Result<std::vector<ParticleStep>> RunParticleFilter(
    const Localizer& localizer,
    const std::vector<Pose2d>& odometry,
    const std::vector<std::vector<float>>& queries,
    const ParticleFilterOptions& options);

}  // namespace gist::localize
