// gist render: a generated store → a phone-scan capture directory + ground
// truth.
#include <cstdio>
#include <filesystem>

#include "cli_flags.h"
#include "commands.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/generators/capture_renderer.h"
#include "gist/io/atomic_file.h"

namespace gist::harness {
namespace {

struct RenderArgs {
  std::string scene_dir;
  std::string out;
  std::string config;
  int frames = 0;
  int every = 0;
  int threads = 0;
  uint64_t seed = 1;
  std::vector<std::string> overrides;
  bool force = false;
};

int RunRender(const RenderArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  nlohmann::json config = generators::ToJson(generators::RenderOptions{});
  if (!args.config.empty()) {
    auto file = ReadJsonFile(args.config);
    if (!file) return ctx.Fail("render", file.error());
    config.merge_patch(*file);
  }
  for (const auto& o : args.overrides) {
    if (auto s = ApplyOverride(config, o); !s)
      return ctx.Fail("render", s.error());
  }
  if (args.frames > 0) config["max_frames"] = args.frames;
  if (args.every > 0) config["trajectory"]["frame_every"] = args.every;
  if (args.threads > 0) config["threads"] = args.threads;
  auto options = generators::RenderOptionsFromJson(config, "render");
  if (!options) return ctx.Fail("render", options.error());
  const std::string out =
      args.out.empty() ? args.scene_dir + "/capture" : args.out;
  if (auto s = io::ClaimOutputFolder(
          out,
          {.kind = "capture", .inputs = {args.scene_dir}, .force = args.force});
      !s)
    return ctx.Fail("render", s.error());
  ctx.StartStage("render");
  auto summary = generators::RenderCapture(
      args.scene_dir, out, *options, args.seed, ctx.progress());
  if (!summary) return ctx.Fail("render", summary.error());
  ctx.StopStage();
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%d frames (%d poses, %.0f m walked in %.0f s) rendered in "
                "%.1f s (%.1f frames/s), "
                "%.1f s in all → %s",
                summary->frames,
                summary->poses,
                summary->walk_length_m,
                summary->walk_duration_s,
                summary->seconds_rendering,
                summary->frames / std::max(1e-9, summary->seconds_rendering),
                summary->seconds_total,
                out.c_str());
  ctx.Info(line);
  return 0;
}

}  // namespace

void AddRenderCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render",
                                     "Walk a generated store with a simulated "
                                     "phone: RGB-D capture + ground truth");
  cmd->add_option(
         "scene_dir", args->scene_dir, "Folder written by `gist generate`")
      ->required();
  cmd->add_option(
         "--out", args->out, "Capture folder (default SCENE_DIR/capture)")
      ->check(NonEmptyPath());
  cmd->add_flag(
      "--force",
      args->force,
      "Replace an existing non-empty --out folder that gist did not write "
      "(never an input, /, the home folder or a git work tree)");
  cmd->add_option("--frames",
                  args->frames,
                  "Render only the first N frames (default: all)")
      ->check(IntegerIn(1, 2147483647));
  cmd->add_option("--every",
                  args->every,
                  "Write a frame every K poses (default 6: 10 fps)")
      ->check(IntegerIn(1, 100000));
  cmd->add_option("--seed", args->seed, "Seed of the walk and the sensor noise")
      ->capture_default_str()
      ->check(SeedValue());
  cmd->add_option(
         "--threads", args->threads, "Worker threads (default: every core)")
      ->check(IntegerIn(1, 1024));
  cmd->add_option("--config",
                  args->config,
                  "JSON file of render options (see render.json in a capture)");
  cmd->add_option(
      "--set",
      args->overrides,
      "Override an option, e.g. --set lidar.max_range_m=4 (repeatable)");
  cmd->callback(
      [args, &ctx, exit_code] { *exit_code = RunRender(*args, ctx); });
}

}  // namespace gist::harness
