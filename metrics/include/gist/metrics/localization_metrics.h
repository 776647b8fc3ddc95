// Scores of the one-shot semantic localizer (paper §5, Table "Semantic
// localization translation error") and of the semantic particle filter,
// against the simulator's true poses. Pure functions over results: the
// harness runs perception and the queries (gist_core), these compare.
//
//   auto truth = ReadTruePoses(capture_dir);            //
//   ground_truth/poses.csv auto frames = ShelfFacingFrames(scene, *truth, {});
//   // candidate frames auto pick = SampleFrames(frames, 20, seed);          //
//   the paper's 20 LocalizedFrame f = ScoreQuery(frame, truth[frame],
//   query.top, ...); OneShotTable t = SummariseOneShot(rows);             //
//   mean ± sd, zones
//
// Definitions.
//   translation error of top-k: min over the k best hypotheses of the planar
//     distance between the hypothesis' cell centre and the true camera
//     position (the paper's "best of the k"). A frame whose query found no
//     labels has no hypotheses and is counted in no_labels, not in the
//     errors.
//   heading error: |true heading − top-1 heading| wrapped to [0°, 180°].
//   zone: the ground-truth zone at a point — the zone raster's cell holding
//     it, else the nearest cell with a zone within zone_search_m; "" none.
//     A frame is in the correct zone when its top-1's zone equals the true
//     position's zone and is not "".
//   top-1 error: a frame whose top-1 translation error exceeds
//     error_threshold_m (2 m: four lattice cells, beyond any discretisation
//     error).
//   mirrored view: a top-1 error whose predicted heading differs from the
//     true one by more than mirror_min_heading_deg (90°) while the two poses
//     see the same products: the Jaccard overlap of the product sets the
//     pose-map rays reach from the true pose and from the predicted pose is
//     at least mirror_min_overlap (0.3). This is the paper's figure: the
//     same shelf stretch seen from the opposite side or the other end of the
//     aisle. A top-1 error with the overlap but a similar heading is a
//     "repeated" view (the same labels elsewhere, looking the same way).
//   shelf-facing frame: the camera's planar optical axis meets a stocked
//     shelf face (a fixture face holding at least one placement) within
//     shelf_max_distance_m, at an angle to the face's inward normal of at
//     most shelf_max_angle_deg.
//   particle filter convergence: the first frame from which the filter's
//     error stays below converge_error_m for converge_hold_s (or to the end
//     of the walk); time to converge = that frame's time − the first frame's.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/localize/localizer.h"
#include "gist/localize/particle_filter.h"
#include "gist/map/occupancy_grid.h"
#include "gist/scenes/scene.h"

namespace gist::metrics {

struct LocalizationScoreOptions {
  double error_threshold_m = 2.0;      // range (0, 100]
  double mirror_min_heading_deg = 90;  // range [0, 180]
  double mirror_min_overlap = 0.3;     // range [0, 1]
  double zone_search_m = 1.0;          // range [0, 10]
  double shelf_max_distance_m = 3.0;   // range (0, 20]
  double shelf_max_angle_deg = 45;     // range [0, 90]
  double converge_error_m = 1.0;       // range (0, 100]
  double converge_hold_s = 2.0;        // range [0, 1000]
};

// ground_truth/poses.csv of a rendered capture as planar camera poses (map
// frame), one per frame, with their timestamps. Errors name the file and line.
struct TruePoses {
  std::vector<localize::Pose2d> poses;
  std::vector<Eigen::Isometry3d> world_T_camera;  // the same, whole
  std::vector<double> timestamps_s;
};
Result<TruePoses> ReadTruePoses(const std::filesystem::path& capture_dir);

// Frames (indices) that look at a stocked shelf face (see above).
std::vector<int> ShelfFacingFrames(const scenes::Scene& scene,
                                   const std::vector<localize::Pose2d>& truth,
                                   const LocalizationScoreOptions& options);
// n of the candidates drawn without replacement by a seeded shuffle, sorted
// ascending (all of them when n >= candidates).
std::vector<int> SampleFrames(const std::vector<int>& candidates,
                              int n,
                              uint64_t seed);

// The ground-truth zone id at p ("" none); see above.
std::string TrueZoneAt(const map::OccupancyGrid& truth_grid,
                       const cv::Mat& zone_raster,
                       const std::vector<std::string>& zone_ids,
                       const Eigen::Vector2d& p_m,
                       double search_m);

struct LocalizedFrame {
  int frame = 0;
  localize::Pose2d truth;
  bool has_labels = false;
  int labels = 0;
  localize::Pose2d top1;  // when has_labels
  double error_top1_m = 0, error_top3_m = 0, error_top5_m = 0;
  double heading_error_deg = 0;
  std::string true_zone, predicted_zone;
  bool zone_correct = false;
  double overlap = 0;  // Jaccard of the products seen from truth and top-1
  bool top1_error = false;
  bool mirrored = false;
  bool repeated = false;
};
// `top`: the query's hypotheses (best first, may be empty: no labels).
// `seen_true` / `seen_top1`: product ids visible from the true pose and the
// top-1 pose (localize::VisibleProducts; ascending).
LocalizedFrame ScoreQuery(int frame,
                          const localize::Pose2d& truth,
                          const std::vector<localize::Hypothesis>& top,
                          int labels,
                          const std::string& true_zone,
                          const std::string& predicted_zone,
                          const std::vector<uint32_t>& seen_true,
                          const std::vector<uint32_t>& seen_top1,
                          const LocalizationScoreOptions& options);

struct ErrorStats {
  int n = 0;
  double mean = 0, sd = 0, median = 0, max = 0;  // NaN when n = 0
};
ErrorStats Stats(std::vector<double> values);
nlohmann::json ToJson(const ErrorStats& s);

struct OneShotTable {
  int frames = 0;               // frames scored
  int no_labels = 0;            // of which the query found nothing
  ErrorStats top1, top3, top5;  // frames with labels
  ErrorStats top1_zone, top3_zone, top5_zone;  // correct-zone frames
  double zone_accuracy = 0;  // correct-zone / frames with labels
  ErrorStats heading_deg;    // top-1 heading error
  int top1_errors = 0, mirrored = 0, repeated = 0;
  double mirrored_share = 0;  // mirrored / top1_errors (NaN when 0)
};
OneShotTable SummariseOneShot(const std::vector<LocalizedFrame>& frames);
// {"frames", "no_labels", "top1_m": mean, "top1": {n, mean, sd, ...}, ...,
// "top5_correct_zone_m", "zone_accuracy", "heading_error_deg", "aliasing":
// {...}}; with `rows`, also per-frame rows.
nlohmann::json ToJson(const OneShotTable& t,
                      const std::vector<LocalizedFrame>* rows = nullptr);

// The text-to-position convention: the share of `frames` whose top-1 and
// top-5 error is within each of `radii_m` (a frame the query found nothing
// for is a miss), each with a percentile-bootstrap 95 % interval over the
// frames (`draws` resamples, seeded): {"n", "top1_within_1m": {"rate",
// "ci95": [lo, hi]}, "top5_within_1m": ..., ...}.
nlohmann::json RecallWithin(const std::vector<LocalizedFrame>& frames,
                            const std::vector<double>& radii_m,
                            int draws,
                            uint64_t seed);

struct FilterScore {
  int frames = 0;
  std::vector<double> time_s;            // from the first frame
  std::vector<double> filter_error_m;    // per frame
  std::vector<double> one_shot_error_m;  // top-1, NaN when no labels
  bool converged = false;                // per the definition above
  int converge_frame = -1;
  double time_to_converge_s = 0;  // NaN when never
  double final_error_m = 0;
  bool final_flag = false;      // the filter's own convergence flag at the end
  ErrorStats filter, one_shot;  // over all frames
  ErrorStats filter_after, one_shot_after;              // from converge_frame
  double filter_within_1m = 0, one_shot_within_1m = 0;  // shares of frames
};
// `steps` and `one_shot_top1` (NaN-free poses; `has_one_shot[i]` false when
// frame i's query found no labels) are parallel to `truth`.
FilterScore ScoreFilter(const std::vector<localize::Pose2d>& truth,
                        const std::vector<double>& timestamps_s,
                        const std::vector<localize::ParticleStep>& steps,
                        const std::vector<localize::Pose2d>& one_shot_top1,
                        const std::vector<bool>& has_one_shot,
                        const LocalizationScoreOptions& options);
// Summary plus "error_over_time": [[t_s, filter_m, one_shot_m|null], ...].
nlohmann::json ToJson(const FilterScore& s);

}  // namespace gist::metrics
