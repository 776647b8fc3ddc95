#include "gist/semantic/semantic_map.h"

#include <algorithm>
#include <chrono>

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
  GIST_ASSIGN_OR_RETURN(o.mosaics,
                        MosaicOptionsFromJson(mosaics, prefix + "mosaics"));
  GIST_ASSIGN_OR_RETURN(
      o.products, ProductMapOptionsFromJson(products, prefix + "products"));
  GIST_ASSIGN_OR_RETURN(o.zones, ZoneOptionsFromJson(zones, prefix + "zones"));
  return o;
}

Result<CropStage> DetectAndCrop(const capture::Capture& capture,
                                const std::vector<int>& keyframes,
                                const FrameEmbedder& embedder,
                                const Detector& detector,
                                const CropOptions& options,
                                int threads,
                                Progress& progress) {
  GIST_RETURN_IF_ERROR(options.Validate());
  const auto start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(keyframes.size());
  struct PerFrame {
    int shelf = 0, produce = 0;
    std::vector<Crop> crops;
  };
  std::vector<PerFrame> results(keyframes.size());
  progress.Begin("detect", n);
  const Status done = ParallelFor(n, threads, [&](int, int k) -> Status {
    const int frame = keyframes[k];
    GIST_ASSIGN_OR_RETURN(cv::Mat rgb, capture.LoadRgb(frame));
    GIST_ASSIGN_OR_RETURN(auto detections, detector.Detect(frame, rgb));
    PerFrame& r = results[k];
    for (const Detection& d : detections)
      (d.pass == DetectionPass::kShelf ? r.shelf : r.produce) += 1;
    GIST_ASSIGN_OR_RETURN(
        r.crops, SelectCrops(frame, rgb, detections, embedder, options));
    progress.Advance();
    return Ok();
  });
  progress.End();
  GIST_RETURN_IF_ERROR(done);
  CropStage out;
  for (PerFrame& r : results) {
    out.detections_shelf += r.shelf;
    out.detections_produce += r.produce;
    for (Crop& c : r.crops) out.crops.push_back(std::move(c));
  }
  out.seconds = SecondsSince(start);
  return out;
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

  GIST_ASSIGN_OR_RETURN(b.crops,
                        DetectAndCrop(capture,
                                      b.keyframes.keyframes,
                                      *backends.embedder,
                                      *backends.detector,
                                      options.crops,
                                      options.keyframes.threads,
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
  return {
      {"frames_considered", considered},
      {"keyframes", kept},
      {"keyframe_reduction",
       considered > 0 ? 1.0 - static_cast<double>(kept) / considered : 0.0},
      {"detections_shelf", b.crops.detections_shelf},
      {"detections_produce", b.crops.detections_produce},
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

}  // namespace gist::semantic
