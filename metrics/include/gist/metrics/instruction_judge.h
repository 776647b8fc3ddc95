// The rubric judge of route instructions (paper §6.2's five criteria; design
// in research/instruction-evaluation.md §5.2–5.4): parse → align → score.
//
//   GIST_ASSIGN_OR_RETURN(JudgeConfig cfg, JudgeConfig::Load(
//                             JudgeConfig::DefaultPath()));
//   TruthStore truth = MakeTruthStore(scene, catalogue, store.occupancy);
//   TruthRoute route = MakeTruthRoute(truth, scene.entrance, scenario.route_m,
//                                     scenario.goal_m, target_sku, catalogue,
//                                     cfg);
//   ParsedInstruction ir = ParseInstruction(text, cfg, "Swad ...");
//   JudgeScores s = Judge(ir, route, truth, cfg);  // s.ego ... s.avg
//
// The judge has its own vocabulary: the config's lexicons and its frozen
// list of phrases for the world's categories and zones (keyed by the
// catalogue's category ids and the scene's zone ids). It never reads the
// method's ontology, so a user's --ontology changes what GIST writes, not
// what the judge understands. Route chunking (turn threshold, shortest
// segment) and line of sight use parameters the config fixes.
//
// The parser turns text into steps (move, turn, stop) with their direction
// and its frame (egocentric, allocentric, store-relative), distance (and its
// unit), turn magnitude, ordinal
// and landmark mentions (classed as mapped category, structure, transient,
// visual or target), with lexicons from the config. The judge checks that
// content against the ground-truth route and store: turn sides against the
// route's decision points (heading changes > 30°, from the entrance
// heading), landmarks against the store's placements within the config's
// ground radius (3 m, with line of sight on the truth grid) — recomputed
// here, never taken from any generator — and the stated end against the
// target's side. No criterion looks at overlap with any generator's words.
// Each criterion is a weighted feature sum in [0, 1] mapped to 1–5 by fixed
// thresholds, then capped; the rationale lists every rule that fired.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::metrics {

// ---------------------------------------------------------------------------
// Config (metrics/data/judge_v2.json)

struct JudgeConfig {
  // "judge_v2": recorded in every result as judge_version. Any change to the
  // file bumps it (tests/metrics/versions_test.cc holds the hash of each
  // version's file and fails on a change without a bump).
  std::string version;
  double ground_radius_m = 3.0;
  double step_length_m = 0.75;
  // The judge's own route chunking (research note §5.1: decision points are
  // heading changes > 30°) and line of sight: "route" in the file.
  double turn_threshold_deg = 30.0;
  double around_threshold_deg = 150.0;
  double min_segment_length_m = 0.5;
  double sight_end_tolerance_m = 0.35;
  // The judge's vocabulary: phrases naming each catalogue category and each
  // zone of the world ("vocabulary" in the file), matched longest first.
  std::map<std::string, std::vector<std::string>> category_phrases,
      zone_phrases;
  // Turn magnitude words ("slight", "sharp") → prototype angle, degrees.
  std::map<std::string, double> turn_magnitudes;
  std::vector<double> thresholds;  // raw ≥ t[0] → 5, ≥ t[1] → 4, ...
  // weights["ego"]["turn_ego_correct"], ...
  std::map<std::string, std::map<std::string, double>> weights;
  std::map<std::string, double> landmark_weights, penalties, cognitive_limits,
      distance_tolerance;
  std::map<std::string, std::vector<std::string>> lexicons;
  std::map<std::string, double> ordinals, numbers, units_m;
  std::string sha;  // FNV-1a 64 of the file's bytes, hex (recorded in
                    // results so a changed config is visible)

  double W(const std::string& criterion, const std::string& feature) const;
  // Strict: a missing weight, lexicon or threshold is an error naming it.
  static Result<JudgeConfig> FromJson(const nlohmann::json& j,
                                      const std::string& source);
  static Result<JudgeConfig> Load(const std::filesystem::path& path);
  // GIST_METRICS_DATA_DIR/judge_v2.json.
  static std::filesystem::path DefaultPath();
};

// ---------------------------------------------------------------------------
// Parsed instruction (the IR)

enum class MentionClass {
  kMapCategory,
  kStructDistinctive,
  kStructGeneric,
  kTransient,
  kVisual,
  kTarget,
  kUnknown
};
std::string_view MentionClassName(MentionClass c);

struct Mention {
  std::string phrase;
  MentionClass cls = MentionClass::kUnknown;
  std::string category;  // catalogue category id (kMapCategory), "" else
  std::string zone;      // scene zone id when the phrase names a zone
  std::string side;      // "left", "right", "ahead" or ""
};

enum class StepKind { kMove, kTurn, kStop };
enum class DirFrame { kNone, kEgo, kAllo, kStoreRel };
// The unit a distance was stated in (the follower walks steps and feet
// differently from metres).
enum class DistanceUnit { kNone, kMetric, kSteps, kImperial };

struct Step {
  StepKind kind = StepKind::kMove;
  DirFrame frame = DirFrame::kNone;
  // "left", "right", "around", "straight", or a cardinal ("northeast").
  std::string dir;
  std::optional<double> distance_m;  // in metres (steps at step_length_m)
  DistanceUnit distance_unit = DistanceUnit::kNone;
  double distance_count = 0.0;  // the stated number of units ("14" steps)
  // Turn magnitude: the prototype angle of "slight" (45°) or "sharp" (135°)
  // turns; 0 for a plain turn (90°).
  double magnitude_deg = 0.0;
  int ordinal = 0;  // "the first aisle" = 1; 0 none
  std::vector<Mention> landmarks;
  bool names_target = false;
  std::string target_side;  // for kStop: "left", "right", "ahead", ""
  int clause = 0;           // sentence/clause index it came from
};

struct ParsedInstruction {
  std::vector<Step> steps;
  int words = 0;
  int clauses = 0;
  int sentences = 0;
  int n_ego = 0, n_allo = 0, n_store_rel = 0;
  int n_colour = 0, n_appearance = 0, n_deixis = 0, n_vision_verb = 0,
      n_screen = 0, n_signage = 0, n_nonvisual = 0;
  int max_ordinal = 0;
  int busy_clauses = 0;  // > 2 numbers or > 2 landmarks in one clause
  // Pieces between commas and full stops of at most 3 words with no verb
  // ("pickles, tea, rice"), and all pieces: many bare pieces make the text a
  // keyword list, not directions (research note §6, V4).
  int bare_pieces = 0, pieces = 0;
  double repeated_4grams = 0.0;  // share of 4-grams seen earlier in the text
};

// Lower-cases, splits clauses at . ! ? ; newlines, "then" and list markers,
// and reads steps in order (see the file comment). Never fails: unknown words
// are skipped. `target` is the product's name (its words become kTarget
// mentions); categories and zones are the config's vocabulary.
ParsedInstruction ParseInstruction(const std::string& text,
                                   const JudgeConfig& config,
                                   const std::string& target);

// ---------------------------------------------------------------------------
// Ground truth the judge and the follower check against

struct TruthPlacement {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // front of its run
  std::string category;                                  // catalogue id
  std::string zone;
  std::string sku_id;
  int level = 0;
};

struct TruthStore {
  const scenes::Scene* scene = nullptr;
  const map::OccupancyGrid* grid = nullptr;  // static structure
  std::vector<TruthPlacement> placements;
};
TruthStore MakeTruthStore(const scenes::Scene& scene,
                          const scenes::Catalogue& catalogue,
                          const map::OccupancyGrid& truth_grid);

// A route's decision points and segments, from the entrance pose.
struct TruthRoute {
  std::vector<Eigen::Vector2d> polyline_m;  // entrance → goal
  double length_m = 0.0;
  struct Segment {
    Eigen::Vector2d start_m = Eigen::Vector2d::Zero(),
                    end_m = Eigen::Vector2d::Zero();
    double length_m = 0.0;
    double along_start_m = 0.0;  // along the route
    // Turn beginning it ("left", "right", "around", or "" for the first
    // segment when it continues the entrance heading).
    std::string turn;
    // Along-route positions of junctions with a branch on each side
    // (aisle-graph nodes of degree ≥ 3 inside the segment or at its end).
    std::vector<double> openings_left_m, openings_right_m;
  };
  std::vector<Segment> segments;
  int decision_points = 0;  // segments with a turn
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();
  std::string goal_side;      // "left"/"right"/"ahead" of the last heading
  std::string goal_category;  // catalogue category of the target ("" zone)
  std::string goal_zone;
  Eigen::Vector2d target_m = Eigen::Vector2d::Zero();
};
// `target_sku` may be empty (no product: goal side from goal_m only). The
// polyline is chunked with the config's turn threshold and shortest segment.
TruthRoute MakeTruthRoute(const TruthStore& truth,
                          const scenes::Pose2& start,
                          const std::vector<Eigen::Vector2d>& polyline_m,
                          const Eigen::Vector2d& goal_m,
                          const std::string& target_sku,
                          const scenes::Catalogue& catalogue,
                          const JudgeConfig& config);

// ---------------------------------------------------------------------------
// Scores

struct CriterionScore {
  int score = 1;                   // 1..5 after caps
  double raw = 0.0;                // weighted features, [0, 1]
  std::vector<std::string> rules;  // features and caps that fired
};

struct JudgeScores {
  CriterionScore ego, landmark, cognitive, safety, universal;
  double avg = 0.0;       // mean of the five integer scores
  std::string rationale;  // "EC=5 (...); LU=3 (cap: ...); ..."
};

JudgeScores Judge(const ParsedInstruction& ir,
                  const TruthRoute& route,
                  const TruthStore& truth,
                  const JudgeConfig& config);

nlohmann::json ToJson(const JudgeScores& s);

// The parse as `gist judge` prints it: steps with kind, direction and frame,
// distance (metres, unit, count), magnitude, ordinal, landmarks (phrase,
// class, category or zone, side), target and its side; and the counts the
// criteria use.
nlohmann::json ToJson(const ParsedInstruction& ir);

}  // namespace gist::metrics
