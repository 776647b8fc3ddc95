// gist generate: a store spec + seed → scene.json, ground truth, figures.
#include <cstdio>
#include <filesystem>

#include "cli_flags.h"
#include "commands.h"
#include "gist/common/strings.h"
#include "gist/generators/store_generator.h"
#include "gist/io/atomic_file.h"

namespace gist::harness {
namespace {

struct GenerateArgs {
  std::string preset = "paper-grocery";
  std::string spec;
  uint64_t seed = 1;
  std::string out;
  std::vector<std::string> overrides;
  bool list_presets = false;
  bool force = false;
};

int RunGenerate(const GenerateArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  if (args.list_presets) {
    for (const auto& name : generators::PresetNames()) {
      auto spec = generators::LoadStoreSpec(name);
      if (!spec) return ctx.Fail("generate", spec.error());
      std::printf("%-14s %-9s %8.0f m2  %6d SKUs\n",
                  name.c_str(),
                  spec->kind.c_str(),
                  spec->store.area_m2,
                  spec->catalogue.sku_count);
    }
    return 0;
  }
  const std::string source = args.spec.empty() ? args.preset : args.spec;
  auto spec = generators::LoadStoreSpec(source, args.overrides);
  if (!spec) return ctx.Fail("generate", spec.error());
  const std::string out = args.out.empty() ? "out/" + spec->name + "-seed" +
                                                 std::to_string(args.seed)
                                           : args.out;
  if (auto s =
          io::ClaimOutputFolder(out, {.kind = "store", .force = args.force});
      !s)
    return ctx.Fail("generate", s.error());
  ctx.StartStage("generate");
  auto store = generators::GenerateStore(*spec, args.seed, ctx.progress());
  if (!store) return ctx.Fail("generate", store.error());
  ctx.StopStage();
  ctx.StartStage("write");
  if (auto s = generators::WriteStore(*store, out); !s)
    return ctx.Fail("generate", s.error());
  ctx.StopStage();

  const auto& scene = store->scene;
  int within = 0, drawn = 0;
  for (const auto& s : scene.scenarios) {
    within += s.within_tolerance;
    drawn += s.drawn;
  }
  // "scenarios 12/15 within tolerance" (of the paper's), "6 scenarios drawn".
  std::string scenarios =
      StrFormat("scenarios %d/%d within tolerance",
                within,
                static_cast<int>(scene.scenarios.size()) - drawn);
  if (drawn == static_cast<int>(scene.scenarios.size()))
    scenarios = StrFormat("%d scenarios drawn", drawn);
  else if (drawn > 0)
    scenarios += StrFormat(", %d drawn", drawn);
  const Eigen::Vector2d size = scene.max_m() - scene.min_m();
  char line[400];
  std::snprintf(
      line,
      sizeof line,
      "%s seed %llu: %.1f x %.1f m, %zu fixtures, %zu SKUs, %zu placements, "
      "%s, %.3f s → %s",
      scene.preset.c_str(),
      static_cast<unsigned long long>(scene.seed),
      size.x(),
      size.y(),
      scene.fixtures.size(),
      store->catalogue.skus.size(),
      scene.placements.size(),
      scenarios.c_str(),
      store->generation_time_s,
      out.c_str());
  ctx.Info(line);
  return 0;
}

}  // namespace

void AddGenerateCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* cmd = app.add_subcommand("generate",
                                     "Generate a procedural store: scene.json, "
                                     "ground truth, scenarios.csv, figures");
  cmd->add_option(
         "--preset", args->preset, "Embedded preset (see --list-presets)")
      ->capture_default_str();
  cmd->add_option(
         "--spec", args->spec, "Store spec JSON file (instead of --preset)")
      ->check(NonEmptyPath());
  cmd->add_option("--seed",
                  args->seed,
                  "Random seed; same spec + seed → identical output")
      ->capture_default_str()
      ->check(SeedValue());
  cmd->add_option(
         "--out", args->out, "Output folder (default out/<preset>-seed<N>)")
      ->check(NonEmptyPath());
  cmd->add_flag(
      "--force",
      args->force,
      "Replace an existing non-empty --out folder that gist did not write "
      "(never an input, /, the home folder or a git work tree)");
  cmd->add_option(
      "--set",
      args->overrides,
      "Override a spec field, e.g. --set aisles.width_min_m=1.2 (repeatable)");
  cmd->add_flag("--list-presets",
                args->list_presets,
                "List the embedded presets and exit");
  cmd->callback(
      [args, &ctx, exit_code] { *exit_code = RunGenerate(*args, ctx); });
}

}  // namespace gist::harness
