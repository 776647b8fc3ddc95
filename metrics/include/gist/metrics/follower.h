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
//   * a distance in steps is walked with the person's own step length, in
//     feet or yards with more noise than in metres;
//   * a turn over-rotates by N(17°, 15²) (Ahmetovic et al. 2018), which
//     matters where several branches open on one side; the second of two
//     turns closer than 3 m is missed with p = 0.10 (Guerreiro et al. 2018);
//   * colour, appearance and transient landmarks are usable with p = 1
//     (sighted), 0.5 (low vision) or 0 (blind).
//
// Success is strict: a declared stop (a stop step was reached), the final
// point on the goal's aisle edge and within 1.5 m of the goal. Also SR@3 m,
// OSR, SPL (Anderson et al. 2018), nDTW and SDTW (Ilharco et al. 2019) and
// CLS (Jain et al. 2019) against the ground-truth route. Trials are independent
// streams of one seed: results are identical for any thread count and order of
// calls.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/metrics/instruction_judge.h"

namespace gist::metrics {

// The follower's version, recorded in every result beside the judge's. It
// names the model (this file's noise sources, the execution rules in
// follower.cc and the defaults below); any change to them bumps it, and
// tests/metrics/versions_test.cc fails when the defaults' hash
// (FollowerConfigHash) or the behaviour on a fixed set of instructions
// changes while it stays the same.
inline constexpr const char* kFollowerVersion = "follower_v2";

// Every parameter of the follower, with its source in the research note
// (instruction-evaluation.md §3.2, §5.5). [assumption] marks a value with no
// direct source; none was fitted to our results.
struct FollowerParams {
  // σ_d: a stated metric distance is walked as stated · b · exp(ε),
  // ε ~ N(0, σ_d²). Legge et al. 2016: ~20 % Weber fraction indoors. [0, 2].
  double distance_sigma = 0.20;
  // σ_b: the per-person scale b ~ LogNormal(0, σ_b²) (systematic verbal
  // distance under-estimation, Andre & Rogers 2006; magnitude
  // [assumption]). [0, 2].
  double person_scale_sigma = 0.10;
  // Distances in feet or yards are walked with σ_d + this (Kalia et al. 2010:
  // feet worse than steps; magnitude [assumption]). [0, 2].
  double imperial_extra_sigma = 0.05;
  // A distance in steps ("about 14 steps") is walked as the count times the
  // person's own step length L ~ N(mean, sigma²) (drawn once per person,
  // clamped to [0.3, 1.2] m) times (1 + N(0, cv²)) per count (Mason, Legge &
  // Kallie 2005: low step variability; absolute values [assumption]). The
  // instruction's assumed step is the judge's step_length_m (0.75 m).
  double step_length_mean_m = 0.70;
  double step_length_sigma_m = 0.06;
  double step_count_cv = 0.05;
  // A junction opening is noticed with this probability [assumption].
  double opening_detection = 0.98;
  // ε_c: each counted opening is missed (70 %) or double counted (30 %)
  // with this probability [assumption; DART models counting as noisy].
  double count_error = 0.03;
  // p_LR: an executed turn goes to the other side (15 % self-reported
  // left-right confusion, van der Ham 2020; in-task rate [assumption]).
  double left_right_slip = 0.02;
  // p_h: a cardinal direction is resolved only when the person knows their
  // heading (Hund & Nazarczuk 2009: ~5× more errors with cardinal
  // directions; p_h [assumption]); known, it is off by N(0, σ²) degrees.
  double heading_known = 0.4;
  double heading_sigma_deg = 20.0;
  // Turn magnitude: at a junction with several branches on the turn's side
  // the person turns by the prototype angle (slight 45°, normal 90°, sharp
  // 135°) plus N(mean, sigma²) degrees and takes the branch nearest it
  // (Ahmetovic et al. 2018: mean over-rotation 17°, SD up to ~15°).
  double turn_overshoot_mean_deg = 17.0;
  double turn_overshoot_sigma_deg = 15.0;
  // Close turns: a turn executed less than close_turn_distance_m after the
  // previous one (given as its own step) is missed with close_turn_miss
  // (Guerreiro et al. 2018: the second of close instructions is missed;
  // values [assumption]).
  double close_turn_distance_m = 3.0;
  double close_turn_miss = 0.10;
  // A mapped category (or the target) is recognised with p = recognition
  // once within r_vis = recognition_radius_m in line of sight
  // ([assumption]; r_vis mirrors GIST's visibility radius).
  double recognition = 0.9;
  double recognition_radius_m = 2.5;
  // Line of sight on the truth grid: occupied cells closer than this to the
  // seen object do not block it (the object stands on a shelf).
  double sight_end_tolerance_m = 0.35;
  // A transient or visual landmark ("cart", "red crates") is where the text
  // says with this probability, else at a random opening of the aisle
  // [assumption: transient things are not where the text says].
  double transient_present = 0.5;
  // Whether the person can use a landmark identified by colour or appearance
  // or a transient object at all: 1 sighted, 0.5 low vision (colours usable
  // only with residual vision and contrast, Club Vibes), 0 blind (research
  // note §5.5 personas). Unusable, the step has no landmark locator.
  double visual_landmark_usable = 1.0;
  // At a junction the walk passes and the text says nothing about, the
  // person goes straight with this probability (when straight is possible),
  // else takes a random non-reversing branch (Giudice et al. 2007: bias
  // against reversing; 0.85 [assumption]). A walk that names its direction
  // ("straight", "forward", "ahead") speaks for the junctions it passes.
  double straight_at_silent_junction = 0.85;
  // All-at-once delivery: each step is forgotten with
  // p = forget_base + forget_slope · max(0, steps − forget_free_steps)
  // (working memory 4 ± 1; Guerreiro et al. 2018).
  double forget_base = 0.01, forget_slope = 0.03;
  int forget_free_steps = 4;
  // Success: a declared stop within this of the goal on its aisle edge.
  double success_radius_m = 1.5;
  double r2r_radius_m = 3.0;      // SR@3 m, OSR and SDTW's success (R2R)
  double ndtw_threshold_m = 3.0;  // d_th of nDTW, SDTW and CLS
  double resample_m = 0.5;        // path spacing for nDTW and CLS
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
//   low_vision        recognition radius 1.0 m; colour and visual landmarks
//                     usable with p = 0.5
//   blind_cane        no visual recognition: categories and the target only
//                     through non-visual cues or touch, p = 0.3 within 1 m;
//                     openings detected with p = 0.92; colour, appearance
//                     and transient landmarks never usable
// An unknown name is an error listing the known ones.
Result<FollowerParams> ApplyPersona(FollowerParams base,
                                    std::string_view persona);
const std::vector<std::string>& FollowerPersonas();
Result<FollowerParams> FollowerParamsFromJson(const nlohmann::json& j,
                                              std::string_view source);
// FNV-1a 64 (hex) of the defaults' and every persona's JSON: what
// kFollowerVersion must be bumped for.
std::string FollowerConfigHash();

struct FollowTask {
  ParsedInstruction instruction;
  scenes::Pose2 start;     // the entrance
  TruthRoute route;        // the ground-truth route to the goal
  uint64_t task_seed = 0;  // mixed into the trial streams (route, method)
};

struct FollowOutcome {
  int trials = 0;
  int successes = 0;     // strict
  double success = 0.0;  // strict, share of trials
  double success_3m = 0.0;
  double oracle_success = 0.0;  // OSR: the walk came within r2r_radius_m
  double spl = 0.0;
  double ndtw = 0.0;
  double sdtw = 0.0;  // nDTW of the trials that succeed at r2r_radius_m
  double cls = 0.0;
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
// Coverage weighted by Length Score (Jain et al. 2019, r4r cls.py), over the
// points as given: PC = mean over r ∈ R of exp(−min_p d(r, p) / d_th),
// EPL = PC · PL(R), LS = EPL / (EPL + |EPL − PL(P)|), CLS = PC · LS.
double Cls(const std::vector<Eigen::Vector2d>& p,
           const std::vector<Eigen::Vector2d>& r,
           double threshold_m);
// success · shortest / max(walked, shortest).
double Spl(bool success, double shortest_m, double walked_m);

}  // namespace gist::metrics
