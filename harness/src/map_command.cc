// gist map: a capture (real or simulated) → the geometric part of a map
// bundle: occupancy grid (ROS map_server), navigation graph (map.json,
// nav2 GeoJSON, GraphML) and figures. A simulated capture's ground truth is
// scored into metrics.json.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/map/occupancy_builder.h"
#include "gist/reports/map_figures.h"
#include "gist/routing/route.h"
#include "gist/topology/graph_io.h"
#include "gist/topology/topology_builder.h"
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
};

int RunMap(const MapArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("map", e); };
  nlohmann::json config = bundle::DefaultMapConfig();
  if (!args.config.empty()) {
    auto file = ReadJsonFile(args.config);
    if (!file) return fail(file.error());
    config.merge_patch(*file);
  }
  for (const auto& o : args.overrides) {
    if (auto s = ApplyOverride(config, o); !s) return fail(s.error());
  }
  if (args.threads > 0) config["occupancy"]["threads"] = args.threads;
  auto params = bundle::MapParametersFromJson(
      config, args.config.empty() ? "map options" : args.config);
  if (!params) return fail(params.error());

  ctx.StartStage("open capture");
  auto capture = capture::Capture::Open(args.capture_dir);
  if (!capture) return fail(capture.error());
  ctx.StopStage();

  ctx.StartStage("occupancy");
  auto occupancy =
      map::BuildOccupancy(*capture, params->occupancy, ctx.progress());
  if (!occupancy) return fail(occupancy.error());
  ctx.StopStage();

  ctx.StartStage("topology");
  auto topology = topology::BuildTopology(occupancy->grid, params->topology);
  if (!topology) return fail(topology.error().WithContext(args.capture_dir));
  ctx.StopStage();

  auto stage = io::StagedDirectory::Create(args.out);
  if (!stage) return fail(stage.error());
  ctx.StartStage("write");
  if (auto s = bundle::WriteMapBundle(stage->path(),
                                      args.capture_dir,
                                      *capture,
                                      *params,
                                      *occupancy,
                                      *topology);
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
  ctx.StopStage();

  const fs::path truth = fs::path(args.capture_dir) / "ground_truth";
  std::string scored;
  if (!args.no_metrics && fs::exists(truth / "scene.json")) {
    ctx.StartStage("metrics");
    auto summary = ScoreMapAgainstTruth(stage->path(),
                                        truth / "scene.json",
                                        *params,
                                        occupancy->grid,
                                        *topology);
    if (!summary) return fail(summary.error());
    scored = "; " + *summary;
    ctx.StopStage();
  }
  if (auto s = stage->Commit(); !s) return fail(s.error());

  const auto& g = topology->graph;
  ctx.Info(StrFormat(
      "%d frames → %d×%d cells (%.2f m/px), graph of %d nodes and %d edges "
      "(%.0f m)%s → %s",
      occupancy->frames_used,
      occupancy->grid.width(),
      occupancy->grid.height(),
      occupancy->grid.resolution_m(),
      g.num_nodes(),
      g.num_edges(),
      g.TotalLength_m(),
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
  cmd->add_option("--out", args->out, "Map bundle folder to write")->required();
  cmd->add_option("--config",
                  args->config,
                  "JSON file of options: {\"occupancy\": {...}, "
                  "\"topology\": {...}, \"route\": {...}} (see map.json)");
  cmd->add_option("--set",
                  args->overrides,
                  "Override an option, e.g. --set topology.merge_radius_m=0.8 "
                  "(repeatable)");
  cmd->add_option("--threads",
                  args->threads,
                  "Worker threads for the occupancy build (default 2)");
  cmd->add_flag("--no-metrics",
                args->no_metrics,
                "Do not score against the capture's ground truth");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunMap(*args, ctx); });
}

}  // namespace gist::harness
