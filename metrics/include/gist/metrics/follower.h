// A simulated human follower of route instructions (research note §5.5, a
// MARCO-style executor): it reads the parsed instruction (instruction_judge.h)
// and walks its steps on the ground-truth store's aisle graph from the
// entrance, with a human-like noise model whose parameters come from the
// literature and are fixed here (never fitted to our results):
//
//   * stated distances are walked as stated · b_person · exp(ε),
//     ε ~ N(0, σ_d = 0.20) (Legge 2016's ~20 % Weber fraction indoors),
//     b_person ~ LogNormal(0, σ_b = 0.10) per simulated person;
//   * junction openings are noticed with p = 0.98; counted openings are
//     missed (70 %) or double counted (30 %) with ε_c = 0.03 each;
//   * a turn goes to the wrong side with p_LR = 0.02;
//   * a cardinal direction is followed correctly only when the person knows
//     their heading, p_h = 0.4 (Hund & Nazarczuk 2009), else a guess among
//     the branches;
//   * a mapped category (or the target) is recognised within r_vis = 2.5 m
//     with p = 0.9; a transient object ("cart", "red crates") is where the
//     text says with p = 0.5, else at a random opening of the aisle;
//   * at a junction the text says nothing about, the person goes straight
//     (p = 0.85 when straight is possible) or takes a random non-reversing
//     branch (Giudice et al.);
//   * with the whole text given at once, each step is forgotten with
//     p = 0.01 + 0.03 · max(0, steps − 4).
//
// Success is strict: a declared stop (a stop step was reached), the final
// point on the goal's aisle edge and within 1.5 m of the goal. Also SR@3 m,
// SPL (Anderson et al. 2018) and nDTW (Ilharco et al. 2019) against the
// ground-truth route. Trials are independent streams of one seed: results
// are identical for any thread count and order of calls.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/metrics/instruction_judge.h"

namespace gist::metrics {

struct FollowerParams {
  double distance_sigma = 0.20;      // σ_d, log-normal per walk
  double person_scale_sigma = 0.10;  // σ_b, per person
  double opening_detection = 0.98;
  double count_error = 0.03;          // ε_c per counted opening
  double left_right_slip = 0.02;      // p_LR per turn
  double heading_known = 0.4;         // p_h for cardinal directions
  double heading_sigma_deg = 20.0;    // when known
  double recognition = 0.9;           // category / target within r_vis
  double recognition_radius_m = 2.5;  // r_vis
  double transient_present = 0.5;
  double straight_at_silent_junction = 0.85;
  double forget_base = 0.01, forget_slope = 0.03;  // all-at-once delivery
  int forget_free_steps = 4;
  // Success: a declared stop within this of the goal on its aisle edge.
  double success_radius_m = 1.5;
  double r2r_radius_m = 3.0;      // SR@3 m
  double ndtw_threshold_m = 3.0;  // d_th of nDTW
  double resample_m = 0.5;        // path spacing for nDTW
  int trials = 100;
  uint64_t seed = 1;

  Status Validate() const;  // names "follower.<field>"
};
nlohmann::json ToJson(const FollowerParams& p);

// The personas of the research note (§5.5): `base` with the persona's
// overrides.
//   sighted_typical   the defaults
//   sighted_poor_sod  poor sense of direction: σ_d 0.30, p_h 0.2, p_LR 0.04
//                     (Hund & Nazarczuk 2009)
//   low_vision        recognition radius 1.0 m
//   blind_cane        no visual recognition: categories and the target only
//                     through non-visual cues or touch, p = 0.3 within 1 m;
//                     openings detected with p = 0.92
// An unknown name is an error listing the known ones.
Result<FollowerParams> ApplyPersona(FollowerParams base,
                                    std::string_view persona);
const std::vector<std::string>& FollowerPersonas();
Result<FollowerParams> FollowerParamsFromJson(const nlohmann::json& j,
                                              std::string_view source);

struct FollowTask {
  ParsedInstruction instruction;
  scenes::Pose2 start;     // the entrance
  TruthRoute route;        // the ground-truth route to the goal
  uint64_t task_seed = 0;  // mixed into the trial streams (route, method)
};

struct FollowOutcome {
  int trials = 0;
  double success = 0.0;  // strict, share of trials
  double success_3m = 0.0;
  double spl = 0.0;
  double ndtw = 0.0;
  double navigation_error_m = 0.0;  // mean final distance to the goal
  // Failure taxonomy (shares of trials): no declared stop, stopped too far.
  double no_stop = 0.0;
  // The first trial's walk (for figures and the golden test).
  std::vector<Eigen::Vector2d> example_path_m;
};

FollowOutcome Follow(const FollowTask& task,
                     const TruthStore& truth,
                     const FollowerParams& params);

nlohmann::json ToJson(const FollowOutcome& o);

// Path metrics, exposed for tests. Polylines are resampled every
// `spacing_m` first (both ends kept).
std::vector<Eigen::Vector2d> Resample(const std::vector<Eigen::Vector2d>& p,
                                      double spacing_m);
// DTW with Euclidean point distance over the points as given.
double Dtw(const std::vector<Eigen::Vector2d>& p,
           const std::vector<Eigen::Vector2d>& r);
// exp(−DTW(P, R) / (|R| · d_th)) over the points as given.
double Ndtw(const std::vector<Eigen::Vector2d>& p,
            const std::vector<Eigen::Vector2d>& r,
            double threshold_m);
// success · shortest / max(walked, shortest).
double Spl(bool success, double shortest_m, double walked_m);

}  // namespace gist::metrics
