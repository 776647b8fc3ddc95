#include "gist/semantic/semantic_map.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"
#include "gist/common/parallel.h"
#include "gist/common/strings.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using internal::SecondsSince;

}  // namespace

nlohmann::json ToJson(const SemanticOptions& o) {
  return {{"embedder", ToJson(o.embedder)},
          {"keyframes", ToJson(o.keyframes)},
          {"crops", ToJson(o.crops)},
          {"tracks", ToJson(o.tracks)},
          {"mosaics", ToJson(o.mosaics)},
          {"products", ToJson(o.products)},
          {"zones", ToJson(o.zones)}};
}

Result<SemanticOptions> SemanticOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source) {
  SemanticOptions o;
  JsonReader r(j, std::string(source));
  const std::string prefix = source.empty() ? "" : std::string(source) + ".";
  const nlohmann::json& embedder = r.Object("embedder");
  const nlohmann::json& keyframes = r.Object("keyframes");
  const nlohmann::json& crops = r.Object("crops");
  const nlohmann::json& tracks = r.Object("tracks");
  const nlohmann::json& mosaics = r.Object("mosaics");
  const nlohmann::json& products = r.Object("products");
  const nlohmann::json& zones = r.Object("zones");
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_ASSIGN_OR_RETURN(
      o.embedder,
      ClassicalEmbedderOptionsFromJson(embedder, prefix + "embedder"));
  GIST_ASSIGN_OR_RETURN(
      o.keyframes, KeyframeOptionsFromJson(keyframes, prefix + "keyframes"));
  GIST_ASSIGN_OR_RETURN(o.crops, CropOptionsFromJson(crops, prefix + "crops"));
  GIST_ASSIGN_OR_RETURN(o.tracks,
                        TrackOptionsFromJson(tracks, prefix + "tracks"));
  GIST_ASSIGN_OR_RETURN(o.mosaics,
                        MosaicOptionsFromJson(mosaics, prefix + "mosaics"));
  GIST_ASSIGN_OR_RETURN(
      o.products, ProductMapOptionsFromJson(products, prefix + "products"));
  GIST_ASSIGN_OR_RETURN(o.zones, ZoneOptionsFromJson(zones, prefix + "zones"));
  return o;
}

Result<CropStage> DetectAndCrop(const capture::Capture& capture,
                                const std::vector<int>& keyframes,
                                double floor_height_m,
                                const FrameEmbedder& embedder,
                                const Detector& detector,
                                const SemanticOptions& options,
                                int cells_per_call,
                                Progress& progress) {
  const CropOptions& crop_options = options.crops;
  GIST_RETURN_IF_ERROR(crop_options.Validate());
  GIST_RETURN_IF_ERROR(options.tracks.Validate());
  GIST_RETURN_IF_ERROR(options.products.Validate());
  const auto start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(keyframes.size());
  const bool paper = crop_options.strategy == CropStrategy::kPaper;
  struct PerFrame {
    int shelf = 0, produce = 0;
    std::vector<DetectionRecord> records;
    std::vector<Crop> crops;  // kPaper
  };
  std::vector<PerFrame> results(keyframes.size());
  progress.Begin("detect", n);
  const Status done =
      ParallelFor(n, options.keyframes.threads, [&](int, int k) -> Status {
        const int frame = keyframes[k];
        GIST_ASSIGN_OR_RETURN(cv::Mat rgb, capture.LoadRgb(frame));
        GIST_ASSIGN_OR_RETURN(auto detections, detector.Detect(frame, rgb));
        GIST_ASSIGN_OR_RETURN(cv::Mat depth, capture.LoadDepth(frame));
        GIST_ASSIGN_OR_RETURN(cv::Mat confidence,
                              capture.LoadConfidence(frame));
        PerFrame& r = results[k];
        for (const Detection& d : detections)
          (d.pass == DetectionPass::kShelf ? r.shelf : r.produce) += 1;
        for (DetectionPass pass :
             {DetectionPass::kShelf, DetectionPass::kProduce}) {
          GIST_ASSIGN_OR_RETURN(
              std::vector<DetectionRecord> records,
              RecordDetections(
                  frame, rgb, detections, pass, crop_options, &embedder));
          for (DetectionRecord& d : records) {
            LocateDetection(capture,
                            depth,
                            confidence,
                            floor_height_m,
                            options.products,
                            &d);
          }
          if (paper) {
            for (int i : PaperCropOrder(records, crop_options.crops_per_pass)) {
              Crop c = CropOfRecord(records[i]);
              c.image = rgb(c.box).clone();
              r.crops.push_back(std::move(c));
            }
          }
          for (DetectionRecord& d : records) r.records.push_back(std::move(d));
        }
        progress.Advance();
        return Ok();
      });
  progress.End();
  GIST_RETURN_IF_ERROR(done);
  CropStage out;
  out.strategy = crop_options.strategy;
  for (PerFrame& r : results) {
    out.detections_shelf += r.shelf;
    out.detections_produce += r.produce;
    for (DetectionRecord& d : r.records) out.records.push_back(std::move(d));
    for (Crop& c : r.crops) out.crops.push_back(std::move(c));
  }
  if (!paper) {
    GIST_ASSIGN_OR_RETURN(out.tracks, BuildTracks(out.records, options.tracks));
    out.selection = SelectTrackViews(
        out.records, out.tracks, options.tracks, cells_per_call);
    GIST_ASSIGN_OR_RETURN(out.crops,
                          CropsOfSelection(capture,
                                           out.records,
                                           out.selection,
                                           /*with_images=*/true,
                                           options.keyframes.threads));
  }
  out.seconds = SecondsSince(start);
  return out;
}

Result<std::vector<Crop>> CropsOfSelection(
    const capture::Capture& capture,
    const std::vector<DetectionRecord>& records,
    const TrackSelection& selection,
    bool with_images,
    int threads) {
  std::vector<TrackView> views = selection.views;
  std::sort(views.begin(), views.end(), [](const auto& a, const auto& b) {
    return a.record < b.record;
  });
  std::vector<Crop> crops;
  for (const TrackView& v : views) {
    GIST_CHECK(v.record >= 0 && v.record < static_cast<int>(records.size()),
               "track view of a missing record");
    Crop c = CropOfRecord(records[v.record]);
    c.track = v.track;
    c.record = v.record;
    crops.push_back(std::move(c));
  }
  if (!with_images) return crops;
  // Runs of crops of one frame: decode each frame once.
  std::vector<std::pair<size_t, size_t>> runs;
  for (size_t i = 0; i < crops.size(); ++i) {
    if (i == 0 || crops[i].frame != crops[i - 1].frame) runs.push_back({i, i});
    runs.back().second = i + 1;
  }
  GIST_RETURN_IF_ERROR(ParallelFor(
      static_cast<int>(runs.size()), threads, [&](int, int k) -> Status {
        const auto [first, last] = runs[k];
        GIST_ASSIGN_OR_RETURN(cv::Mat rgb, capture.LoadRgb(crops[first].frame));
        for (size_t i = first; i < last; ++i)
          crops[i].image = rgb(crops[i].box).clone();
        return Ok();
      }));
  return crops;
}

Result<std::vector<ProductLabel>> LabelMosaics(
    const std::vector<Mosaic>& mosaics,
    const std::vector<Crop>& crops,
    Labeler& labeler,
    Progress& progress) {
  std::vector<ProductLabel> labels(crops.size());
  std::vector<bool> labelled(crops.size(), false);
  progress.Begin("label", static_cast<int64_t>(mosaics.size()));
  for (const Mosaic& m : mosaics) {
    LabelRequest request;
    request.mosaic = &m;
    for (int c : m.crops) {
      GIST_CHECK(c >= 0 && c < static_cast<int>(crops.size()),
                 "mosaic cell refers to a missing crop");
      request.cells.push_back(&crops[c]);
    }
    auto answer = labeler.Label(request);
    if (!answer) {
      progress.End();
      return std::unexpected(answer.error().WithContext(
          StrFormat("%s, mosaic %d", labeler.name().c_str(), m.index)));
    }
    if (answer->size() != m.crops.size()) {
      progress.End();
      return ParseError(StrFormat("%s, mosaic %d: %zu labels for %zu cells",
                                  labeler.name().c_str(),
                                  m.index,
                                  answer->size(),
                                  m.crops.size()));
    }
    for (size_t i = 0; i < m.crops.size(); ++i) {
      labels[m.crops[i]] = (*answer)[i];
      labelled[m.crops[i]] = true;
    }
    progress.Advance();
  }
  progress.End();
  for (size_t c = 0; c < crops.size(); ++c) {
    if (!labelled[c]) labels[c].is_product = false;  // in no mosaic
  }
  return labels;
}

Status LabelDoubtfulAnswersAgain(const capture::Capture& capture,
                                 const CropStage& stage,
                                 const SemanticOptions& options,
                                 bool with_images,
                                 Labeler& labeler,
                                 std::vector<Crop>* crops,
                                 std::vector<Mosaic>* mosaics,
                                 std::vector<ProductLabel>* labels,
                                 Progress& progress) {
  if (stage.strategy != CropStrategy::kTracks ||
      !options.tracks.relabel_doubtful_answers) {
    return Ok();
  }
  GIST_CHECK(crops->size() == labels->size(), "crops and labels differ");
  std::vector<TrackView> labelled;
  std::vector<ProductLabel> answers;
  for (size_t i = 0; i < crops->size(); ++i) {
    const Crop& c = (*crops)[i];
    if (c.track < 0 || c.record < 0) continue;
    labelled.push_back({c.track, c.record, false});
    answers.push_back((*labels)[i]);
  }
  const size_t cells_per_call =
      static_cast<size_t>(options.mosaics.grid * options.mosaics.grid);
  size_t room = std::numeric_limits<size_t>::max();
  if (options.tracks.max_labeler_calls > 0) {
    const size_t calls = mosaics->size();
    const size_t budget = static_cast<size_t>(options.tracks.max_labeler_calls);
    room = calls >= budget ? 0 : (budget - calls) * cells_per_call;
  }
  TrackSelection again;
  again.views = DoubtfulAnswerViews(
      stage.records, stage.tracks, labelled, answers, options.tracks, room);
  if (again.views.empty()) return Ok();
  GIST_ASSIGN_OR_RETURN(std::vector<Crop> more,
                        CropsOfSelection(capture,
                                         stage.records,
                                         again,
                                         with_images,
                                         options.keyframes.threads));
  GIST_ASSIGN_OR_RETURN(std::vector<Mosaic> tiles,
                        BuildMosaics(more, options.mosaics));
  for (Crop& c : more) c.image.release();
  GIST_ASSIGN_OR_RETURN(std::vector<ProductLabel> more_labels,
                        LabelMosaics(tiles, more, labeler, progress));
  const int offset = static_cast<int>(crops->size());
  const int first_index = static_cast<int>(mosaics->size());
  for (Mosaic& m : tiles) {
    m.index += first_index;
    for (int& c : m.crops) c += offset;
    mosaics->push_back(std::move(m));
  }
  for (Crop& c : more) crops->push_back(std::move(c));
  for (ProductLabel& l : more_labels) labels->push_back(std::move(l));
  return Ok();
}

Status AssignZones(const map::OccupancyGrid& grid,
                   const ZoneAssigner& assigner,
                   const std::vector<std::string>& zone_ids,
                   const ZoneOptions& options,
                   SemanticBuild* build) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<ZoneVoter> voters;
  build->product_zones.clear();
  for (const Product& p : build->products.products) {
    std::string zone = assigner.ZoneOf(p.label);
    const auto it = std::find(zone_ids.begin(), zone_ids.end(), zone);
    if (it == zone_ids.end()) zone.clear();
    if (!zone.empty() && p.sharp) {
      voters.push_back({p.position_m, static_cast<int>(it - zone_ids.begin())});
    }
    build->product_zones.push_back(std::move(zone));
  }
  GIST_ASSIGN_OR_RETURN(build->zones,
                        BuildZoneMap(grid, zone_ids, voters, options));
  build->zone_seconds = SecondsSince(start);
  return Ok();
}

Result<SemanticBuild> BuildSemanticMap(const capture::Capture& capture,
                                       const map::OccupancyGrid& grid,
                                       double floor_height_m,
                                       const topology::Graph& graph,
                                       const SemanticOptions& options,
                                       const SemanticBackends& backends,
                                       Progress& progress) {
  GIST_CHECK(backends.embedder && backends.detector && backends.labeler,
             "BuildSemanticMap needs an embedder, a detector and a labeler");
  if (!capture.has_rgb()) {
    return FailedPrecondition(capture.dir().string() +
                              ": the capture has no RGB frames; the product "
                              "map needs them (the geometry does not)");
  }
  SemanticBuild b;
  auto start = std::chrono::steady_clock::now();
  GIST_ASSIGN_OR_RETURN(
      b.keyframes,
      SelectKeyframes(
          capture, *backends.embedder, options.keyframes, progress));
  b.keyframe_seconds = SecondsSince(start);

  GIST_ASSIGN_OR_RETURN(
      b.crops,
      DetectAndCrop(capture,
                    b.keyframes.keyframes,
                    floor_height_m,
                    *backends.embedder,
                    *backends.detector,
                    options,
                    options.mosaics.grid * options.mosaics.grid,
                    progress));
  b.crop_seconds = b.crops.seconds;

  start = std::chrono::steady_clock::now();
  GIST_ASSIGN_OR_RETURN(b.mosaics,
                        BuildMosaics(b.crops.crops, options.mosaics));
  for (Crop& c : b.crops.crops) c.image.release();
  b.mosaic_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  const int calls_before = backends.labeler->calls();
  GIST_ASSIGN_OR_RETURN(
      b.labels,
      LabelMosaics(b.mosaics, b.crops.crops, *backends.labeler, progress));
  GIST_RETURN_IF_ERROR(LabelDoubtfulAnswersAgain(capture,
                                                 b.crops,
                                                 options,
                                                 /*with_images=*/true,
                                                 *backends.labeler,
                                                 &b.crops.crops,
                                                 &b.mosaics,
                                                 &b.labels,
                                                 progress));
  b.labeler_calls = backends.labeler->calls() - calls_before;
  b.label_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  GIST_ASSIGN_OR_RETURN(b.products,
                        LocateProducts(capture,
                                       grid,
                                       floor_height_m,
                                       b.crops.crops,
                                       b.labels,
                                       options.products));
  BindProducts(graph, grid, &b.products);
  b.locate_seconds = SecondsSince(start);

  if (backends.zone_assigner != nullptr) {
    GIST_RETURN_IF_ERROR(AssignZones(
        grid, *backends.zone_assigner, backends.zone_ids, options.zones, &b));
  }
  return b;
}

nlohmann::json StatsToJson(const SemanticBuild& b) {
  const int considered = b.keyframes.frames_considered;
  const int kept = static_cast<int>(b.keyframes.keyframes.size());
  int sharp = 0, produce = 0;
  for (const Product& p : b.products.products) {
    sharp += p.sharp ? 1 : 0;
    produce += p.pass == DetectionPass::kProduce ? 1 : 0;
  }
  int located = 0;
  for (const Observation& o : b.products.observations)
    located += o.has_depth ? 1 : 0;
  int blurred = 0, budget = 0;
  for (const auto& u : b.crops.selection.unlabelled)
    (u.reason == UnlabelledReason::kBlurred ? blurred : budget) += 1;
  int records_located = 0;
  for (const DetectionRecord& r : b.crops.records)
    records_located += r.located ? 1 : 0;
  return {
      {"crop_strategy", CropStrategyName(b.crops.strategy)},
      {"frames_considered", considered},
      {"keyframes", kept},
      {"keyframe_reduction",
       considered > 0 ? 1.0 - static_cast<double>(kept) / considered : 0.0},
      {"detections_shelf", b.crops.detections_shelf},
      {"detections_produce", b.crops.detections_produce},
      {"detections_recorded", b.crops.records.size()},
      {"detections_located", records_located},
      {"tracks", b.crops.tracks.tracks.size()},
      {"tracks_doubtful", b.crops.selection.doubtful},
      {"tracks_unlabelled_blurred", blurred},
      {"tracks_unlabelled_budget", budget},
      {"crops", b.crops.crops.size()},
      {"mosaics", b.mosaics.size()},
      {"labeler_calls", b.labeler_calls},
      {"cells_not_product", b.products.not_products},
      {"observations_dropped", b.products.dropped_no_depth},
      {"observations_by_grid_ray", b.products.placed_by_grid},
      {"observations_located", located},
      {"observations_snapped", b.products.snapped},
      {"products", b.products.products.size()},
      {"products_sharp", sharp},
      {"products_produce", produce},
  };
}

nlohmann::json UnlabelledTracksToJson(const CropStage& stage) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& u : stage.selection.unlabelled) {
    const ProductTrack& t = stage.tracks.tracks[u.track];
    nlohmann::json frames = nlohmann::json::array();
    for (int v : t.views) frames.push_back(stage.records[v].frame);
    list.push_back({{"track", t.id},
                    {"reason", UnlabelledReasonName(u.reason)},
                    {"pass", DetectionPassName(t.pass)},
                    {"position_m", t.position_m},
                    {"height_m", t.height_m},
                    {"views", t.views.size()},
                    {"frames", std::move(frames)}});
  }
  return list;
}

}  // namespace gist::semantic
