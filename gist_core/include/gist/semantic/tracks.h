// Product tracks (beyond the paper; issue 25): the detections of all
// keyframes associated into physical products, so that a facing seen in 30
// keyframes is one product with 30 views, and one best view of each goes to
// the labeller instead of the paper's two crops per keyframe (crops.h).
//
//   every detection  located on the shelf face: median depth of the box's
//                    left, centre and right strips unprojected (X = t + Z·R·
//                    K⁻¹·ũ) → a face segment in the map frame and a height
//                    range above the floor
//   association      two detections of different keyframes (same pass) are
//                    one product when their centres lie within
//                    link_radius_m, their heights within max_height_gap_m,
//                    their face segments overlap by min_overlap of the
//                    shorter and their crops look alike (cosine of the
//                    embeddings ≥ min_appearance_similarity); single linkage
//   best view        highest S·F·A: S sharpness (Laplacian variance, v /
//                    (v + sharpness_scale)), F frontality (|cos| of the view
//                    ray against the face normal), A completeness (box area /
//                    the track's largest, halved when the box touches the
//                    frame border: occluded, truncated or far views score low)
//   second view      only when the best one is doubtful (sharpness, frontality
//                    or completeness under the doubtful_* thresholds)
//   second round   after labelling, a track whose only answer is doubtful
//                  (no name or no brand, or called blurry) gets its next best
//                  view labelled too (relabel_doubtful_answers)
//   seen, unlabelled tracks whose views are all below min_view_sharpness, or
//                    beyond the labeller-call budget, are kept with their
//                    position instead of being labelled
//
//   GIST_ASSIGN_OR_RETURN(TrackSet tracks,
//                         BuildTracks(detections, TrackOptions{}));
//   TrackSelection chosen = SelectTrackViews(detections, tracks, options, 25);
//
// Deterministic: tracks are numbered by their first detection, ties broken
// by the lower index.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/frame_embedder.h"

namespace gist::semantic {

struct ProductLabel;  // labeler.h (which includes this header via crops.h)

struct TrackOptions {
  // Largest distance between two detections' face centres (map frame) that
  // may be one product. Metres, range (0, 5].
  //
  // The association is single linkage, so every threshold errs on the side
  // of splitting: on ci-small seed 1 (the tuning capture for these values)
  // overlap 0.4 / height gap 0.12 m / appearance 0.6 merged neighbouring
  // products into 392 tracks for 560 detected placements (341 of 700
  // found); 0.8 / 0.06 m / 0.95 gives 1,345 tracks, 565 found, 58 labeller
  // calls (paper rule: 29 calls, 166 found). A split product costs a cell;
  // a merged one loses a product.
  double link_radius_m = 0.3;
  // Largest difference of their centre heights. Metres, range (0, 2].
  double max_height_gap_m = 0.06;
  // Smallest overlap of their face segments, as a fraction of the shorter
  // (a truncated view is a part of the whole). Range [0, 1].
  double min_overlap = 0.8;
  // Smallest cosine similarity of their crops' embeddings (the frame
  // embedder on the crop); 0 ignores appearance. Range [0, 1].
  double min_appearance_similarity = 0.95;
  // Laplacian variance at which the sharpness factor S is 0.5. Range
  // (0, 1e6].
  double sharpness_scale = 60;
  // A track none of whose views reaches this Laplacian variance is "seen,
  // unlabelled" (a VLM reads nothing on it). Range [0, 1e6].
  double min_view_sharpness = 15;
  // A best view under any of these gets a second view labelled too:
  // sharpness (Laplacian variance), frontality (|cos|), completeness (A).
  // Ranges [0, 1e6], [0, 1], [0, 1].
  double doubtful_sharpness = 60;
  double doubtful_frontality = 0.5;
  double doubtful_completeness = 0.5;
  // Labeller calls the selection may use (cells = calls · grid²); tracks
  // beyond it, lowest best-view score first (second views go before any
  // first view), are "seen, unlabelled". 0 = no budget. Range [0, 1e6].
  int max_labeler_calls = 0;
  // After the first labelling round, tracks whose answers are all doubtful
  // (a partial answer: no name or no brand; or called blurry) get their next
  // best view (another keyframe) labelled in a second round, within the
  // budget. false: one round (views chosen on image quality only).
  bool relabel_doubtful_answers = true;

  // InvalidArgument naming the field: "tracks.min_overlap = 2: must be in
  // [0, 1]".
  Status Validate() const;
};
nlohmann::json ToJson(const TrackOptions& o);
Result<TrackOptions> TrackOptionsFromJson(const nlohmann::json& j,
                                          std::string_view source);

// One detection of one keyframe with what the crop stages know about it.
struct DetectionRecord {
  int frame = 0;      // capture frame
  int detection = 0;  // index into that frame's detections
  DetectionPass pass = DetectionPass::kShelf;
  cv::Rect2d box;     // detector box, RGB pixels
  cv::Rect crop_box;  // padded, clipped
  double confidence = 0;
  double sharpness = 0;         // LaplacianVariance of the crop
  bool touches_border = false;  // the box reaches the frame's edge
  Embedding appearance;         // frame embedder on the crop; may be empty
  // Located on the shelf face by depth; false: too little depth in the box.
  bool located = false;
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();  // map frame
  Eigen::Vector2d left_m = Eigen::Vector2d::Zero();    // face segment ends
  Eigen::Vector2d right_m = Eigen::Vector2d::Zero();
  double height_m = 0;  // centre above the floor
  double depth_m = 0;   // median z-depth of the centre strip
  // |cos| of the angle between the view ray to the centre and the face
  // normal (1 = frontal); 1 when the face direction is unknown.
  double frontality = 1;
};

struct ProductTrack {
  int id = 0;
  DetectionPass pass = DetectionPass::kShelf;
  std::vector<int> views;  // indices into the records, ascending
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // median centre
  double height_m = 0;                                   // median
};

struct TrackSet {
  std::vector<ProductTrack> tracks;
  int unlocated = 0;  // detections without depth: in no track
};

// Associates the located records into tracks (see the file comment).
// Errors: invalid options.
Result<TrackSet> BuildTracks(const std::vector<DetectionRecord>& records,
                             const TrackOptions& options);

// View score S·F·A of record `r` within its track (`largest_area_px` = the
// track's largest box area).
double ViewScore(const DetectionRecord& r,
                 double largest_area_px,
                 const TrackOptions& options);

enum class UnlabelledReason { kBlurred, kBudget };
std::string_view UnlabelledReasonName(UnlabelledReason r);  // "blurred", ...

struct TrackView {
  int track = 0;
  int record = 0;
  bool second = false;  // the second view of a doubtful track
};

struct TrackSelection {
  // In labelling-priority order (the budget keeps a prefix of it).
  std::vector<TrackView> views;
  struct Unlabelled {
    int track = 0;
    UnlabelledReason reason = UnlabelledReason::kBlurred;
  };
  std::vector<Unlabelled> unlabelled;  // by track id
  int doubtful = 0;                    // tracks given a second view
};

// The views to label: the best of each track, a second for doubtful ones,
// within options.max_labeler_calls · cells_per_call cells.
TrackSelection SelectTrackViews(const std::vector<DetectionRecord>& records,
                                const TrackSet& tracks,
                                const TrackOptions& options,
                                int cells_per_call);

// A doubtful answer (second round): a product cell without a name or a brand,
// or called blurry.
bool DoubtfulAnswer(const ProductLabel& label);

// The second round: for every track all of whose labelled views (`labelled`
// = record indices already labelled, parallel `labels`) gave doubtful
// answers, its best view from a keyframe not yet labelled for it, sharper
// than min_view_sharpness; at most `max_views`, best tracks first (by the
// new view's score, ties by track id).
std::vector<TrackView> DoubtfulAnswerViews(
    const std::vector<DetectionRecord>& records,
    const TrackSet& tracks,
    const std::vector<TrackView>& labelled,
    const std::vector<ProductLabel>& labels,
    const TrackOptions& options,
    size_t max_views);

}  // namespace gist::semantic
