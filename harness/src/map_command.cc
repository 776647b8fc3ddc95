// gist map: a capture (real or simulated) → a map bundle: occupancy grid
// (ROS map_server), navigation graph (map.json, nav2 GeoJSON, GraphML), the
// product map (keyframes, detection, crops, mosaics, labels, positions) and
// figures. A simulated capture's ground truth is scored into metrics.json.
//
// Back ends: the frame embedder is the classical descriptor unless
// --embedder onnx:FILE; the detector and labeller default to the simulated
// sensors when the capture has ground truth (a rendered capture) and to none
// otherwise (a real scan without models: geometry only, said so).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli_flags.h"
#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_navcomposer.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/io/atomic_file.h"
#include "gist/map/occupancy_builder.h"
#include "gist/map/pose_refinement.h"
#include "gist/models/llm_labeler.h"
#include "gist/models/llm_zones.h"
#include "gist/reports/map_figures.h"
#include "gist/reports/zone_figure.h"
#include "gist/routing/route.h"
#include "gist/semantic/semantic_map.h"
#include "gist/topology/graph_io.h"
#include "gist/topology/topology_builder.h"
#include "llm_flags.h"
#include "map_scoring.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

struct MapArgs {
  std::string capture_dir;
  std::string out;
  std::string config;
  int threads = 0;
  bool no_metrics = false;
  std::vector<std::string> overrides;
  std::string embedder = "classical";
  std::string detector = "auto";
  std::string produce_detector;
  std::string labeler = "auto";
  std::string ontology;
  uint64_t sensor_seed = 1;
  // Model back ends on an OpenAI-compatible endpoint (models/): "llm"
  // switches each; the defaults are the offline ones.
  std::string zones = "ontology";
  std::string instructions = "template";
  std::string judge = "rubric";
  LlmArgs llm;
  bool force = false;
};

// "onnx:FILE" → FILE; "" otherwise.
std::string OnnxPath(const std::string& spec) {
  return spec.starts_with("onnx:") ? spec.substr(5) : std::string();
}

struct Backends {
  std::unique_ptr<semantic::FrameEmbedder> embedder;
  std::unique_ptr<semantic::Detector> detector;
  std::unique_ptr<semantic::Labeler> labeler;
  std::unique_ptr<semantic::Ontology> ontology;
  std::unique_ptr<semantic::ZoneAssigner> zone_assigner;
  std::vector<std::string> zone_ids, zone_names;
  std::string why_none;  // set when the semantic stages cannot run
  // Set when some back end is "llm".
  std::unique_ptr<models::ChatClient> llm;
  models::LlmLabeler* llm_labeler = nullptr;
  models::LlmZoneAssigner* llm_zones = nullptr;
};

Result<Backends> MakeBackends(const MapArgs& args,
                              const capture::Capture& capture,
                              const semantic::SemanticOptions& options,
                              const nlohmann::json& sensors) {
  Backends b;
  const bool simulated = fs::exists(fs::path(args.capture_dir) /
                                    "ground_truth" / "instances.json");
  std::string wanted;
  for (const auto& [flag, value] :
       {std::pair{"--labeler", &args.labeler},
        std::pair{"--zones", &args.zones},
        std::pair{"--instructions", &args.instructions},
        std::pair{"--judge", &args.judge}}) {
    if (*value == "llm")
      wanted += (wanted.empty() ? "" : ", ") + std::string(flag) + " llm";
  }
  if (args.zones != "ontology" && args.zones != "llm")
    return InvalidArgument("--zones " + args.zones +
                           ": must be ontology or llm");
  if (args.instructions != "template" && args.instructions != "llm")
    return InvalidArgument("--instructions " + args.instructions +
                           ": must be template or llm");
  if (args.judge != "rubric" && args.judge != "llm")
    return InvalidArgument("--judge " + args.judge + ": must be rubric or llm");
  if (!wanted.empty()) {
    std::string out = args.out;
    while (out.size() > 1 && out.ends_with("/")) out.pop_back();
    GIST_ASSIGN_OR_RETURN(b.llm,
                          MakeChatClient(args.llm, out + ".llm-cache", wanted));
  }
  if (args.embedder == "classical") {
    b.embedder = semantic::MakeClassicalEmbedder(options.embedder);
  } else if (!OnnxPath(args.embedder).empty()) {
    semantic::OnnxEmbedderOptions o;
    o.model = OnnxPath(args.embedder);
    GIST_ASSIGN_OR_RETURN(b.embedder, semantic::MakeOnnxEmbedder(o));
  } else {
    return InvalidArgument("--embedder " + args.embedder +
                           ": must be classical or onnx:FILE");
  }
  std::string detector = args.detector;
  if (detector == "auto") detector = simulated ? "simulated" : "none";
  std::vector<std::unique_ptr<semantic::Detector>> passes;
  if (detector == "simulated") {
    if (!simulated) {
      return FailedPrecondition(
          args.capture_dir +
          ": --detector simulated needs the capture's ground_truth/ (a "
          "capture rendered by gist render)");
    }
    GIST_ASSIGN_OR_RETURN(
        auto o,
        generators::SimulatedDetectorOptionsFromJson(
            sensors["simulated_detector"], "simulated_detector"));
    GIST_ASSIGN_OR_RETURN(auto d,
                          generators::MakeSimulatedDetector(
                              args.capture_dir, o, args.sensor_seed));
    passes.push_back(std::move(d));
  } else if (!OnnxPath(detector).empty()) {
    semantic::OnnxDetectorOptions o;
    o.model = OnnxPath(detector);
    GIST_ASSIGN_OR_RETURN(auto d, semantic::MakeOnnxDetector(o));
    passes.push_back(std::move(d));
  } else if (detector != "none") {
    return InvalidArgument("--detector " + args.detector +
                           ": must be auto, simulated, none or onnx:FILE");
  }
  if (!args.produce_detector.empty()) {
    if (OnnxPath(args.produce_detector).empty())
      return InvalidArgument("--produce-detector " + args.produce_detector +
                             ": must be onnx:FILE");
    semantic::OnnxDetectorOptions o;
    o.model = OnnxPath(args.produce_detector);
    o.pass = semantic::DetectionPass::kProduce;
    o.keep_classes = {46, 47, 49, 50, 51};  // COCO banana … carrot
    GIST_ASSIGN_OR_RETURN(auto d, semantic::MakeOnnxDetector(o));
    passes.push_back(std::move(d));
  }
  if (passes.size() == 1) {
    b.detector = std::move(passes.front());
  } else if (passes.size() > 1) {
    b.detector = semantic::CombineDetectors(std::move(passes));
  }
  std::string labeler = args.labeler;
  if (labeler == "auto") labeler = simulated ? "simulated" : "none";
  if (labeler == "simulated") {
    if (!simulated) {
      return FailedPrecondition(
          args.capture_dir +
          ": --labeler simulated needs the capture's ground_truth/");
    }
    GIST_ASSIGN_OR_RETURN(
        auto o,
        generators::SimulatedLabelerOptionsFromJson(
            sensors["simulated_labeler"], "simulated_labeler"));
    GIST_ASSIGN_OR_RETURN(b.labeler,
                          generators::MakeSimulatedLabeler(
                              args.capture_dir, o, args.sensor_seed));
  } else if (labeler == "llm") {
    auto l =
        std::make_unique<models::LlmLabeler>(b.llm.get(), options.mosaics.grid);
    b.llm_labeler = l.get();
    b.labeler = std::move(l);
  } else if (labeler != "none") {
    return InvalidArgument("--labeler " + args.labeler +
                           ": must be auto, simulated, none or llm");
  }
  const fs::path ontology_path = args.ontology.empty()
                                     ? semantic::Ontology::DefaultPath()
                                     : fs::path(args.ontology);
  GIST_ASSIGN_OR_RETURN(semantic::Ontology ontology,
                        semantic::Ontology::Load(ontology_path));
  b.ontology = std::make_unique<semantic::Ontology>(std::move(ontology));
  if (args.zones == "llm") {
    auto z =
        std::make_unique<models::LlmZoneAssigner>(b.llm.get(), *b.ontology);
    b.llm_zones = z.get();
    b.zone_assigner = std::move(z);
  } else {
    b.zone_assigner = semantic::MakeOntologyZoneAssigner(*b.ontology);
  }
  for (const auto& z : b.ontology->zones()) {
    b.zone_ids.push_back(z.id);
    b.zone_names.push_back(z.name);
  }
  if (!capture.has_rgb()) {
    b.why_none = "the capture has no RGB";
  } else if (!b.detector) {
    b.why_none = "no detector (--detector onnx:FILE)";
  } else if (!b.labeler) {
    b.why_none = "no labeller (--labeler)";
  }
  return b;
}

int RunMap(const MapArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("map", e); };
  const io::OutputOptions output{
      .kind = "map", .inputs = {args.capture_dir}, .force = args.force};
  if (auto s = io::ClaimOutputFolder(args.out, output); !s)
    return fail(s.error());
  nlohmann::json config = bundle::DefaultMapConfig();
  config["simulated_detector"] =
      generators::ToJson(generators::SimulatedDetectorOptions{});
  config["simulated_labeler"] =
      generators::ToJson(generators::SimulatedLabelerOptions{});
  config["simulated_navcomposer"] =
      generators::ToJson(generators::SimulatedDescriberOptions{});
  if (!args.config.empty()) {
    auto file = ReadJsonFile(args.config);
    if (!file) return fail(file.error());
    config.merge_patch(*file);
  }
  for (const auto& o : args.overrides) {
    if (auto s = ApplyOverride(config, o); !s) return fail(s.error());
  }
  if (args.threads > 0) {
    config["pose_refinement"]["threads"] = args.threads;
    config["occupancy"]["threads"] = args.threads;
    config["semantic"]["keyframes"]["threads"] = args.threads;
  }
  // The simulated sensors are the harness's, not the core's parameters.
  nlohmann::json sensors = {
      {"simulated_detector", config["simulated_detector"]},
      {"simulated_labeler", config["simulated_labeler"]},
      {"simulated_navcomposer", config["simulated_navcomposer"]}};
  config.erase("simulated_detector");
  config.erase("simulated_labeler");
  config.erase("simulated_navcomposer");
  // Checked before the long stages (read again by the instruction scoring).
  if (auto o = generators::SimulatedDescriberOptionsFromJson(
          sensors["simulated_navcomposer"], "simulated_navcomposer");
      !o)
    return fail(o.error());
  auto params = bundle::MapParametersFromJson(
      config, args.config.empty() ? "map options" : args.config);
  if (!params) return fail(params.error());

  ctx.StartStage("open capture");
  auto odometry_capture = capture::Capture::Open(args.capture_dir);
  if (!odometry_capture) return fail(odometry_capture.error());
  ctx.StopStage();

  // Back ends first, so a bad flag fails before the long stages.
  auto backends =
      MakeBackends(args, *odometry_capture, params->semantic, sensors);
  if (!backends) return fail(backends.error());

  // Everything after this is built on the refined poses.
  ctx.StartStage("pose refinement");
  auto refinement = map::RefinePoses(*odometry_capture,
                                     params->pose_refinement,
                                     params->occupancy,
                                     ctx.progress());
  if (!refinement) return fail(refinement.error());
  auto capture = odometry_capture->WithPoses(refinement->refined);
  if (!capture) return fail(capture.error());
  ctx.StopStage();
  if (ctx.verbose && params->pose_refinement.enabled) {
    ctx.Info(StrFormat(
        "pose refinement: %d nodes, %d local matches, %d of %d loop "
        "closures accepted (%d ambiguous), final correction %.2f m / %.2f°, "
        "%.1f s (scans %.1f s, local %.1f s, loops %.1f s, graph %.1f s)",
        refinement->nodes,
        refinement->local_matches,
        refinement->loops_accepted,
        refinement->loop_attempts,
        refinement->loops_rejected_ambiguous,
        refinement->final_correction_m,
        refinement->final_correction_deg,
        refinement->seconds,
        refinement->scan_seconds,
        refinement->local_seconds,
        refinement->loop_seconds,
        refinement->optimize_seconds));
  }

  ctx.StartStage("occupancy");
  auto occupancy =
      map::BuildOccupancy(*capture, params->occupancy, ctx.progress());
  if (!occupancy) return fail(occupancy.error());
  ctx.StopStage();

  ctx.StartStage("topology");
  auto topology = topology::BuildTopology(occupancy->grid, params->topology);
  if (!topology) return fail(topology.error().WithContext(args.capture_dir));
  ctx.StopStage();

  std::optional<semantic::SemanticBuild> semantic;
  if (backends->why_none.empty()) {
    ctx.StartStage("semantic");
    auto built = semantic::BuildSemanticMap(*capture,
                                            occupancy->grid,
                                            occupancy->floor_height_m,
                                            topology->graph,
                                            params->semantic,
                                            {backends->embedder.get(),
                                             backends->detector.get(),
                                             backends->labeler.get(),
                                             backends->zone_assigner.get(),
                                             backends->zone_ids},
                                            ctx.progress());
    if (!built) return fail(built.error());
    semantic = *std::move(built);
    ctx.StopStage();
    if (backends->llm_zones && !backends->llm_zones->errors().empty())
      return fail(Error{ErrorCode::kIo, backends->llm_zones->errors().front()});
    if (ctx.verbose) {
      ctx.Info(StrFormat(
          "semantic stages: keyframes %.2f s (%d frames, %.0f frames/s), "
          "detect + crops %.2f s, mosaics %.2f s, label %.2f s, locate + bind "
          "%.2f s, zones %.3f s",
          semantic->keyframe_seconds,
          semantic->keyframes.frames_considered,
          semantic->keyframes.frames_per_second(),
          semantic->crop_seconds,
          semantic->mosaic_seconds,
          semantic->label_seconds,
          semantic->locate_seconds,
          semantic->zone_seconds));
    }
  } else {
    ctx.Info("product map skipped: " + backends->why_none +
             "; writing the geometry only");
  }
  if (backends->llm) {
    // What the model back ends were and what failed (deterministic for the
    // same replies; request counts go to stderr, not the bundle).
    nlohmann::json rec = LlmRecord(backends->llm->options());
    rec["labeler"] = args.labeler == "llm" ? backends->labeler->name() : "";
    rec["zones"] = backends->llm_zones ? backends->llm_zones->name() : "";
    rec["instructions"] = args.instructions;
    rec["judge"] = args.judge;
    if (backends->llm_labeler)
      rec["labeler_failures"] = backends->llm_labeler->failures();
    if (backends->llm_zones)
      rec["zone_failures"] = backends->llm_zones->failures();
    sensors["llm"] = rec;
  }
  bundle::SemanticPart part;
  if (semantic) {
    part.build = &*semantic;
    part.embedder = backends->embedder->name();
    part.detector = backends->detector->name();
    part.labeler = backends->labeler->name();
    part.sensors = sensors;
  }

  auto stage = io::StagedDirectory::Create(args.out, output);
  if (!stage) return fail(stage.error());
  ctx.StartStage("write");
  if (auto s = bundle::WriteMapBundle(stage->path(),
                                      args.capture_dir,
                                      *capture,
                                      *params,
                                      *occupancy,
                                      *topology,
                                      semantic ? &part : nullptr,
                                      &*refinement);
      !s) {
    return fail(s.error());
  }
  const std::string name = fs::path(args.capture_dir).filename().string();
  if (auto s = io::WriteImageAtomic(
          stage->path() / "occupancy.png",
          reports::DrawOccupancyFigure(
              occupancy->grid,
              StrFormat("occupancy of %s (%d frames, %.2f m/px)",
                        name.c_str(),
                        occupancy->frames_used,
                        occupancy->grid.resolution_m())));
      !s) {
    return fail(s.error());
  }
  if (auto s = io::WriteImageAtomic(
          stage->path() / "topology.png",
          reports::DrawTopologyFigure(
              occupancy->grid,
              topology->skeleton,
              topology->graph,
              StrFormat("skeleton and navigation graph of %s", name.c_str())));
      !s) {
    return fail(s.error());
  }
  if (semantic) {
    std::vector<reports::ProductDot> dots;
    for (const auto& p : semantic->products.products)
      dots.push_back({p.position_m, p.sharp});
    if (auto s = io::WriteImageAtomic(
            stage->path() / "products.png",
            reports::DrawProductMapFigure(
                occupancy->grid,
                topology->graph,
                dots,
                StrFormat("semantic topology of %s", name.c_str())));
        !s) {
      return fail(s.error());
    }
    std::vector<Eigen::Vector2d> voters;
    for (size_t i = 0; i < semantic->products.products.size(); ++i) {
      const auto& p = semantic->products.products[i];
      if (p.sharp && !semantic->product_zones[i].empty())
        voters.push_back(p.position_m);
    }
    if (auto s = io::WriteImageAtomic(
            stage->path() / "zones.png",
            reports::DrawZoneFigure(
                occupancy->grid,
                semantic->zones,
                backends->zone_names,
                {},
                voters,
                StrFormat("zones of %s (k = %d nearest products)",
                          name.c_str(),
                          params->semantic.zones.k)));
        !s) {
      return fail(s.error());
    }
  }
  ctx.StopStage();

  const fs::path truth = fs::path(args.capture_dir) / "ground_truth";
  std::string scored;
  if (!args.no_metrics && fs::exists(truth / "scene.json")) {
    ctx.StartStage("metrics");
    auto summary = ScoreMapAgainstTruth(stage->path(),
                                        truth / "scene.json",
                                        *params,
                                        occupancy->grid,
                                        *topology,
                                        semantic ? &*semantic : nullptr,
                                        backends->ontology.get(),
                                        *capture,
                                        occupancy->floor_height_m,
                                        args.capture_dir,
                                        sensors,
                                        args.sensor_seed,
                                        LlmScoring{backends->llm.get(),
                                                   args.instructions == "llm",
                                                   args.judge == "llm"},
                                        &*refinement);
    if (!summary) return fail(summary.error());
    scored = "; " + *summary;
    ctx.StopStage();
  }
  if (auto s = stage->Commit(); !s) return fail(s.error());
  if (backends->llm) {
    const models::ChatStats st = backends->llm->stats();
    ctx.Info(StrFormat(
        "llm %s: %d calls, %d from the cache (%s), %d requests, %d retries",
        backends->llm->options().model.c_str(),
        st.calls,
        st.cache_hits,
        backends->llm->options().cache_dir.c_str(),
        st.requests,
        st.retries));
  }

  const auto& g = topology->graph;
  std::string products;
  if (semantic) {
    products =
        StrFormat(", %zu keyframes, %zu crops in %zu mosaics, %zu products",
                  semantic->keyframes.keyframes.size(),
                  semantic->crops.crops.size(),
                  semantic->mosaics.size(),
                  semantic->products.products.size());
  }
  ctx.Info(StrFormat(
      "%d frames → %d×%d cells (%.2f m/px), graph of %d nodes and %d edges "
      "(%.0f m)%s%s → %s",
      occupancy->frames_used,
      occupancy->grid.width(),
      occupancy->grid.height(),
      occupancy->grid.resolution_m(),
      g.num_nodes(),
      g.num_edges(),
      g.TotalLength_m(),
      products.c_str(),
      scored.c_str(),
      args.out.c_str()));
  return 0;
}

}  // namespace

void AddMapCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* cmd = app.add_subcommand(
      "map",
      "Build the occupancy grid and navigation graph of a capture (real or "
      "simulated); score it when the capture has ground truth");
  cmd->add_option("capture_dir",
                  args->capture_dir,
                  "Capture folder (Stray Scanner layout; RGB optional)")
      ->required();
  cmd->add_option("--out", args->out, "Map bundle folder to write")
      ->required()
      ->check(NonEmptyPath());
  cmd->add_flag(
      "--force",
      args->force,
      "Replace an existing non-empty --out folder that gist did not write "
      "(never an input, /, the home folder or a git work tree)");
  cmd->add_option("--config",
                  args->config,
                  "JSON file of options: {\"occupancy\": {...}, "
                  "\"topology\": {...}, \"route\": {...}} (see map.json)")
      ->check(NonEmptyPath());
  cmd->add_option("--set",
                  args->overrides,
                  "Override an option, e.g. --set topology.merge_radius_m=0.8 "
                  "(repeatable)");
  cmd->add_option("--threads",
                  args->threads,
                  "Worker threads for the occupancy build (default 2)")
      ->check(IntegerIn(1, 1024));
  cmd->add_option("--embedder",
                  args->embedder,
                  "Frame embedder: classical (default, no weights) or "
                  "onnx:FILE");
  cmd->add_option("--detector",
                  args->detector,
                  "Product detector: auto (simulated for a rendered capture, "
                  "else none), simulated, none or onnx:FILE (YOLO export)");
  cmd->add_option("--produce-detector",
                  args->produce_detector,
                  "A second, COCO-style detector for loose produce: onnx:FILE");
  cmd->add_option("--labeler",
                  args->labeler,
                  "Labeller: auto (simulated for a rendered capture, else "
                  "none), simulated, none or llm (the --llm-endpoint VLM on "
                  "each mosaic)");
  cmd->add_option("--zones",
                  args->zones,
                  "Zone of each product: ontology (default) or llm");
  cmd->add_option("--instructions",
                  args->instructions,
                  "Instruction scoring also runs the llm writer and its "
                  "visual ablation: template (default) or llm");
  cmd->add_option("--judge",
                  args->judge,
                  "Instruction scoring also asks the llm judge: rubric "
                  "(default) or llm");
  AddLlmFlags(cmd, &args->llm);
  cmd->add_option("--ontology",
                  args->ontology,
                  "Ontology JSON (categories → zones, synonyms, attributes, "
                  "dishes); default: the one shipped in gist_core/data");
  cmd->add_option("--sensor-seed",
                  args->sensor_seed,
                  "Seed of the simulated detector and labeller (default 1)")
      ->check(SeedValue());
  cmd->add_flag("--no-metrics",
                args->no_metrics,
                "Do not score against the capture's ground truth");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunMap(*args, ctx); });
}

}  // namespace gist::harness
