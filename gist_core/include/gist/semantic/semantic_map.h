// The semantic half of `gist map` (paper §3.2–3.3), from a capture and its
// occupancy grid and graph to a product map:
//
//   keyframes  every frame embedded, sequential cosine filter
//   detect     the Detector on each keyframe (shelf pass + produce pass)
//   crops      paper: per keyframe and pass, sharpest + most distant in
//              feature space; tracks: detections associated into product
//              tracks, one best view each (+ one where doubtful), within the
//              labeller-call budget (tracks.h)
//   mosaics    5 × 5 tiles of the crops
//   label      one Labeler call per mosaic
//   locate     median-depth unprojection, Bresenham snap, merge, bind
//   zones      each sharp product's zone (ZoneAssigner), the k-NN zone raster
//
// The model-backed steps are the interfaces in `backends`; the stages are
// also callable one by one (the harness reruns label + locate to measure how
// the map degrades with a worse labeller).
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/frame_embedder.h"
#include "gist/semantic/keyframes.h"
#include "gist/semantic/labeler.h"
#include "gist/semantic/mosaic.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/product_map.h"
#include "gist/semantic/zones.h"
#include "gist/topology/graph.h"

namespace gist::semantic {

// Every option of the semantic stages, grouped as in map.json.
struct SemanticOptions {
  ClassicalEmbedderOptions embedder;
  KeyframeOptions keyframes;
  CropOptions crops;
  TrackOptions tracks;  // used when crops.strategy is kTracks
  MosaicOptions mosaics;
  ProductMapOptions products;
  ZoneOptions zones;
};
nlohmann::json ToJson(const SemanticOptions& o);
// {"embedder": {...}, "keyframes": {...}, "crops": {...}, "tracks": {...},
// "mosaics": {...}, "products": {...}, "zones": {...}}; strict, absent
// groups keep defaults.
Result<SemanticOptions> SemanticOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source);

struct SemanticBackends {
  const FrameEmbedder* embedder = nullptr;
  const Detector* detector = nullptr;
  Labeler* labeler = nullptr;
  // Zone of a product label, and the zone vocabulary (the ontology's zones).
  const ZoneAssigner* zone_assigner = nullptr;
  std::vector<std::string> zone_ids;
};

// What the detect + crop stage made.
struct CropStage {
  CropStrategy strategy = CropStrategy::kPaper;
  int detections_shelf = 0;
  int detections_produce = 0;
  // Every detection kept for cropping (large enough), in keyframe order,
  // located on the shelf face, with their appearances.
  std::vector<DetectionRecord> records;
  // kTracks only: the tracks over `records` and the views chosen.
  TrackSet tracks;
  TrackSelection selection;
  // In keyframe order; kPaper: sharpest first per frame and pass; kTracks:
  // by detection (Crop::track names the track).
  std::vector<Crop> crops;
  double seconds = 0;
};

struct SemanticBuild {
  KeyframeSelection keyframes;
  CropStage crops;  // crop images are released once tiled into mosaics
  std::vector<Mosaic> mosaics;
  std::vector<ProductLabel> labels;  // parallel to crops.crops
  int labeler_calls = 0;
  ProductMap products;
  // Zone id per product ("" when the assigner knows none), and the raster
  // voted by the sharp products with a zone.
  std::vector<std::string> product_zones;
  ZoneMap zones;
  // Wall time by stage (not in JSON).
  double keyframe_seconds = 0, crop_seconds = 0, mosaic_seconds = 0,
         label_seconds = 0, locate_seconds = 0, zone_seconds = 0;
};

// Detects on every keyframe, records and locates its detections, and
// selects the crops by options.crops.strategy, `threads` frames at a time (0
// = hardware concurrency). Progress steps "detect" and, for kTracks, "crop".
// `floor_height_m` as BuildSemanticMap; options.products gives the depth
// rule.
Result<CropStage> DetectAndCrop(const capture::Capture& capture,
                                const std::vector<int>& keyframes,
                                double floor_height_m,
                                const FrameEmbedder& embedder,
                                const Detector& detector,
                                const SemanticOptions& options,
                                int cells_per_call,
                                Progress& progress);

// The crops of a track selection (kTracks), images cut from `capture`'s RGB
// when `with_images` (the simulated labeller needs none). Sorted by record.
Result<std::vector<Crop>> CropsOfSelection(
    const capture::Capture& capture,
    const std::vector<DetectionRecord>& records,
    const TrackSelection& selection,
    bool with_images,
    int threads);

// One labeller call per mosaic; labels parallel to `crops`. Errors: the
// labeller fails or answers with the wrong number of cells (naming the
// mosaic).
Result<std::vector<ProductLabel>> LabelMosaics(
    const std::vector<Mosaic>& mosaics,
    const std::vector<Crop>& crops,
    Labeler& labeler,
    Progress& progress);

// The tracks' second labelling round (TrackOptions::relabel_doubtful_answers):
// the DoubtfulAnswerViews of the tracks labelled so far (`crops`, parallel
// `labels`; Crop::record set), within options.tracks.max_labeler_calls,
// appended to `crops` (images cut when `with_images`), `mosaics` (in new
// mosaics) and `labels`. No-op under kPaper or with the option off.
Status LabelDoubtfulAnswersAgain(const capture::Capture& capture,
                                 const CropStage& stage,
                                 const SemanticOptions& options,
                                 bool with_images,
                                 Labeler& labeler,
                                 std::vector<Crop>* crops,
                                 std::vector<Mosaic>* mosaics,
                                 std::vector<ProductLabel>* labels,
                                 Progress& progress);

// Zones of the products and the zone raster (only sharp products vote, paper
// §3.3).
Status AssignZones(const map::OccupancyGrid& grid,
                   const ZoneAssigner& assigner,
                   const std::vector<std::string>& zone_ids,
                   const ZoneOptions& options,
                   SemanticBuild* build);

// All stages. `floor_height_m` is the occupancy build's floor (world y).
Result<SemanticBuild> BuildSemanticMap(const capture::Capture& capture,
                                       const map::OccupancyGrid& grid,
                                       double floor_height_m,
                                       const topology::Graph& graph,
                                       const SemanticOptions& options,
                                       const SemanticBackends& backends,
                                       Progress& progress);

// Counts for map.json: strategy, keyframes, reduction, detections by pass,
// tracks, crops, mosaics, labeller calls, observations, products, sharp
// products, tracks seen but unlabelled.
nlohmann::json StatsToJson(const SemanticBuild& build);

// map.json's "unlabelled_tracks": the tracks seen but not labelled (all views
// blurred, or beyond the budget), [{track, reason, position_m, height_m,
// views, frames}] — positions unsnapped, map frame.
nlohmann::json UnlabelledTracksToJson(const CropStage& stage);

}  // namespace gist::semantic
