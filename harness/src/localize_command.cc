// gist localize: one frame of a capture → its pose on a map bundle (paper
// §4.3, Algorithm 1). The bundle's pose map (MAP/posemap.bin) is built on
// first use and reused until the map or the pose-map options change.
//
//   gist localize MAP --capture CAPTURE --frame N [--k 5] [--json]
//
// Perception: the simulated detector and labeller when the capture has
// ground truth (as gist map), or --detector onnx:FILE; a capture with no
// labeller cannot be localized (said so). Exit codes: 0 poses found, 3 the
// frame showed no labels (the named outcome "no_labels"), 1 errors.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>

#include "backends.h"
#include "cli_flags.h"
#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/localize/localizer.h"
#include "gist/localize/onnx_text_encoder.h"
#include "gist/localize/pose_map.h"
#include "map_answers.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

struct LocalizeArgs {
  std::string map_dir;
  std::string capture_dir;
  int frame = -1;
  int k = -1;  // -1: the options' k
  bool json = false;
  bool rebuild = false;
  std::string config;
  std::vector<std::string> overrides;
  std::string detector = "auto";
  std::string labeler = "auto";
  uint64_t sensor_seed = 1;
  std::string text_encoder = "tfidf";
};

double Degrees(double rad) {
  double d = rad * 180.0 / std::numbers::pi;
  d = std::fmod(d, 360.0);
  return d < 0 ? d + 360.0 : d;
}

int RunLocalize(const LocalizeArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("localize", e); };
  nlohmann::json config = {
      {"localizer", localize::ToJson(localize::LocalizerOptions{})},
      {"simulated_detector",
       generators::ToJson(generators::SimulatedDetectorOptions{})},
      {"simulated_labeler",
       generators::ToJson(generators::SimulatedLabelerOptions{})}};
  if (!args.config.empty()) {
    auto file = ReadJsonFile(args.config);
    if (!file) return fail(file.error());
    config.merge_patch(*file);
  }
  for (const auto& o : args.overrides) {
    if (auto s = ApplyOverride(config, o); !s) return fail(s.error());
  }
  {
    JsonReader top(config, args.config.empty() ? "" : args.config);
    top.Object("localizer");
    top.Object("simulated_detector");
    top.Object("simulated_labeler");
    if (auto s = top.Finish(); !s) return fail(s.error());
  }
  auto options =
      localize::LocalizerOptionsFromJson(config["localizer"], "localizer");
  if (!options) return fail(options.error());
  if (args.k != -1) {
    options->k = args.k;
    if (auto s = options->Validate(); !s)
      return fail(Error{ErrorCode::kInvalidArgument,
                        StrFormat("--k %d: must be in [1, 1000]", args.k)});
  }

  auto loaded = bundle::ReadMapBundle(args.map_dir);
  if (!loaded) return fail(loaded.error());
  if (!loaded->has_products) {
    return fail(Error{ErrorCode::kFailedPrecondition,
                      args.map_dir +
                          ": the map has no product map (geometry only); "
                          "localization needs the semantic stages"});
  }
  auto capture = capture::Capture::Open(args.capture_dir);
  if (!capture) return fail(capture.error());
  if (args.frame < 0 || args.frame >= capture->size()) {
    return fail(Error{ErrorCode::kInvalidArgument,
                      StrFormat("--frame %d: %s has frames 0 to %d",
                                args.frame,
                                args.capture_dir.c_str(),
                                capture->size() - 1)});
  }
  auto sensors = MakeSensorBackends(
      args.capture_dir, args.detector, args.labeler, config, args.sensor_seed);
  if (!sensors) return fail(sensors.error());
  if (!sensors->detector || !sensors->labeler || !capture->has_rgb()) {
    return fail(Error{
        ErrorCode::kFailedPrecondition,
        args.capture_dir +
            (!capture->has_rgb()
                 ? ": the capture has no RGB"
                 : ": no detector or labeller for this capture (a rendered "
                   "capture has simulated ones; else --detector onnx:FILE)")});
  }

  ctx.StartStage("pose map");
  // The offline TF-IDF encoder, or a DistilBERT-style ONNX export.
  std::unique_ptr<localize::TextEncoder> encoder_owner;
  if (args.text_encoder == "tfidf") {
    encoder_owner =
        std::make_unique<localize::HashedTfIdfEncoder>(options->encoder);
  } else if (args.text_encoder.starts_with("onnx:")) {
    localize::OnnxTextEncoderOptions o;
    o.model = args.text_encoder.substr(5);
    auto e = localize::MakeOnnxTextEncoder(o);
    if (!e) return fail(e.error());
    encoder_owner = *std::move(e);
  } else {
    return fail(Error{ErrorCode::kInvalidArgument,
                      "--text-encoder " + args.text_encoder +
                          ": must be tfidf or onnx:FILE"});
  }
  localize::TextEncoder& encoder = *encoder_owner;
  bool rebuilt = false;
  auto pose_map =
      localize::LoadOrBuildPoseMap(fs::path(args.map_dir) / "posemap.bin",
                                   loaded->grid,
                                   loaded->products,
                                   encoder,
                                   *options,
                                   args.rebuild,
                                   &rebuilt);
  if (!pose_map) return fail(pose_map.error());
  ctx.StopStage();
  if (rebuilt) {
    ctx.Info(StrFormat("built the pose map: %d poses in %.2f s → %s",
                       pose_map->size(),
                       pose_map->build_seconds,
                       (fs::path(args.map_dir) / "posemap.bin").c_str()));
  }

  ctx.StartStage("perceive");
  auto labels = localize::PerceiveFrame(
      *capture, args.frame, *sensors->detector, *sensors->labeler, *options);
  if (!labels) return fail(labels.error());
  ctx.StopStage();
  localize::Localizer localizer(*pose_map, encoder);
  const localize::QueryResult q = localizer.Query(*labels, options->k);
  const bool found = q.status == localize::QueryStatus::kOk;
  if (args.json) {
    nlohmann::json hyps = HypothesesJson(q, *pose_map, *loaded);
    nlohmann::json doc = {{"format_version", 1},
                          {"map", args.map_dir},
                          {"capture", args.capture_dir},
                          {"frame", args.frame},
                          {"status", localize::QueryStatusName(q.status)},
                          {"labels", labels->size()},
                          {"query", q.text},
                          {"hypotheses", std::move(hyps)},
                          {"pose_map",
                           {{"poses", pose_map->size()},
                            {"encoder", pose_map->encoder_name},
                            {"rebuilt", rebuilt}}}};
    std::printf("%s\n", doc.dump(1).c_str());
    return found ? 0 : kExitNoRoute;
  }
  std::printf("frame %d of %s: %zu labels\n",
              args.frame,
              args.capture_dir.c_str(),
              labels->size());
  std::printf("query: %s\n", q.text.empty() ? "(none)" : q.text.c_str());
  if (!found) {
    std::printf("no_labels: the frame shows nothing the map can match\n");
    return kExitNoRoute;
  }
  std::printf("top %zu of %d poses:\n", q.top.size(), pose_map->size());
  for (size_t i = 0; i < q.top.size(); ++i) {
    const auto& h = q.top[i];
    const std::string zone = ZoneIdAt(*loaded, h.p_m);
    std::printf("  %zu. (%.2f, %.2f) m heading %3.0f°  cosine %.3f%s%s\n",
                i + 1,
                h.p_m.x(),
                h.p_m.y(),
                Degrees(h.heading_rad),
                h.score,
                zone.empty() ? "" : "  zone ",
                zone.c_str());
  }
  return 0;
}

}  // namespace

void AddLocalizeCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<LocalizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "localize",
      "One-shot semantic localization of a capture frame on a map bundle "
      "(top-k poses by label-text cosine similarity)");
  cmd->add_option("map_dir", args->map_dir, "Map bundle folder (gist map)")
      ->required();
  cmd->add_option("--capture", args->capture_dir, "Capture folder")->required();
  cmd->add_option("--frame", args->frame, "Frame index to localize")
      ->required()
      ->check(IntegerIn(0, 2147483647));
  cmd->add_option("--k", args->k, "Hypotheses to return (default 5)")
      ->check(IntegerIn(1, 1000));
  cmd->add_option("--text-encoder",
                  args->text_encoder,
                  "Label-text encoder: tfidf (default, offline) or onnx:FILE "
                  "(a DistilBERT-style export, vocab.txt beside it)");
  cmd->add_flag("--json", args->json, "Print the answer as JSON");
  cmd->add_flag("--rebuild-posemap",
                args->rebuild,
                "Rebuild MAP/posemap.bin even when it is current (or corrupt)");
  cmd->add_option("--config",
                  args->config,
                  "JSON file: {\"localizer\": {...}, \"simulated_detector\": "
                  "{...}, \"simulated_labeler\": {...}}");
  cmd->add_option("--set",
                  args->overrides,
                  "Override an option, e.g. --set localizer.rays=30 "
                  "(repeatable)");
  cmd->add_option("--detector",
                  args->detector,
                  "auto (simulated for a rendered capture), simulated, none "
                  "or onnx:FILE");
  cmd->add_option("--labeler",
                  args->labeler,
                  "auto (simulated for a rendered capture), "
                  "simulated or none");
  cmd->add_option("--sensor-seed",
                  args->sensor_seed,
                  "Seed of the simulated detector and labeller (default 1)")
      ->check(SeedValue());
  cmd->callback(
      [args, &ctx, exit_code] { *exit_code = RunLocalize(*args, ctx); });
}

}  // namespace gist::harness
