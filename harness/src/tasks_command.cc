// gist tasks: the benchmark as something another system can enter (issue
// 27). A task pack holds what a method may see of a bench run; a submission
// holds its answers; `gist score` grades them against the bench's truth.
//
//   gist tasks export BENCH_OUT --out PACK
//   gist tasks submission BENCH_OUT --out DIR      GIST's own answers
//   gist map PACK/capture --out MAP                 (any system's map)
//   gist tasks baseline PACK --map MAP --out DIR   geometry only, random
//                                                  poses, "Find X."
//   gist score PACK --truth BENCH_OUT --submission DIR
//
// Formats: tasks/task_pack.h (the pack), tasks/submission.h (a submission).
#include <filesystem>
#include <numbers>
#include <system_error>

#include "cli_flags.h"
#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "tasks/grading.h"
#include "tasks/submission.h"
#include "tasks/task_pack.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

struct TasksArgs {
  std::string bench_out;  // export, submission
  std::string pack;       // baseline
  std::string map;        // baseline
  std::string out;
  uint64_t seed = 1;
  int hypotheses = 5;
  bool force = false;
};

int RunExport(const TasksArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("tasks export", e); };
  auto run = tasks::OpenBenchRun(args.bench_out);
  if (!run) return fail(run.error());
  const io::OutputOptions options{
      .kind = "task-pack",
      .inputs = {run->out, run->capture_dir, run->map_dir},
      .force = args.force};
  if (auto s = io::ClaimOutputFolder(args.out, options); !s)
    return fail(s.error());
  auto truth = tasks::LoadTaskTruth(run->capture_dir, run->map_dir, run->route);
  if (!truth) return fail(truth.error());
  auto stage = io::StagedDirectory::Create(args.out, options);
  if (!stage) return fail(stage.error());
  if (auto s = tasks::ExportTaskPack(*run, *truth, stage->path()); !s)
    return fail(s.error());
  if (auto s = stage->Commit(); !s) return fail(s.error());
  auto ids = tasks::IdsOf(*truth);
  if (!ids) return fail(ids.error());
  ctx.Info(StrFormat(
      "%s seed %llu: the capture, %zu search queries, %d localization "
      "frames, %zu scenarios → %s",
      truth->store.scene.preset.c_str(),
      static_cast<unsigned long long>(truth->store.scene.seed),
      ids->queries.size(),
      ids->walk_frames,
      ids->scenarios.size(),
      args.out.c_str()));
  return 0;
}

int RunSubmission(const TasksArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("tasks submission", e); };
  auto run = tasks::OpenBenchRun(args.bench_out);
  if (!run) return fail(run.error());
  const fs::path from = run->map_dir / "submission";
  std::error_code ec;
  if (!fs::is_directory(from, ec)) {
    return fail(FailedPrecondition(run->map_dir.string() +
                                   ": no submission/ (mapped by an older gist, "
                                   "or without scoring); run "
                                   "gist bench again")
                    .error());
  }
  const io::OutputOptions options{.kind = "submission",
                                  .inputs = {run->out, run->map_dir},
                                  .force = args.force};
  if (auto s = io::ClaimOutputFolder(args.out, options); !s)
    return fail(s.error());
  auto stage = io::StagedDirectory::Create(args.out, options);
  if (!stage) return fail(stage.error());
  for (const auto& entry : fs::directory_iterator(from, ec)) {
    if (entry.path().filename() == std::string(io::kOutputMarker)) continue;
    fs::copy_file(entry.path(), stage->path() / entry.path().filename(), ec);
    if (ec) {
      return fail(
          Error{ErrorCode::kIo,
                entry.path().string() + ": cannot copy: " + ec.message()});
    }
  }
  if (ec)
    return fail(Error{ErrorCode::kIo, from.string() + ": " + ec.message()});
  if (auto s = stage->Commit(); !s) return fail(s.error());
  ctx.Info("GIST's answers from " + run->map_dir.string() + " → " + args.out);
  return 0;
}

// A floor for every table: the map's geometry without products, a localizer
// that draws poses uniformly over the map's free cells, and instructions
// that name the target and nothing else.
int RunBaseline(const TasksArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("tasks baseline", e); };
  auto pack = tasks::ReadTaskPack(args.pack);
  if (!pack) return fail(pack.error());
  auto map = bundle::ReadMapBundle(args.map);
  if (!map) return fail(map.error());
  const io::OutputOptions options{.kind = "submission",
                                  .inputs = {args.pack, args.map},
                                  .force = args.force};
  if (auto s = io::ClaimOutputFolder(args.out, options); !s)
    return fail(s.error());
  tasks::Submission s;
  s.name = "Baseline: geometry only, random poses, target name only";
  s.description = StrFormat(
      "the occupancy and graph of %s, no products; %d poses per frame drawn "
      "uniformly over its free cells (seed %llu); instructions that name "
      "the target only",
      args.map.c_str(),
      args.hypotheses,
      static_cast<unsigned long long>(args.seed));
  s.occupancy = map->grid;
  s.graph = map->graph;
  std::vector<Eigen::Vector2d> free;
  for (int row = 0; row < map->grid.height(); ++row)
    for (int col = 0; col < map->grid.width(); ++col)
      if (map->grid.at(col, row) == map::Cell::kFree)
        free.push_back(map->grid.CenterOf(col, row));
  if (pack->ids.walk_frames > 0) {
    if (free.empty()) {
      return fail(FailedPrecondition(args.map +
                                     ": the map has no free cell to draw "
                                     "poses from")
                      .error());
    }
    Rng rng(args.seed);
    auto& poses = s.localization.emplace();
    for (int f = 0; f < pack->ids.walk_frames; ++f) {
      for (int k = 0; k < args.hypotheses; ++k) {
        const auto i = rng.UniformInt(0, static_cast<int64_t>(free.size()) - 1);
        poses[f].push_back(
            {free[i], rng.Uniform(-std::numbers::pi, std::numbers::pi)});
      }
    }
  }
  if (!pack->ids.scenarios.empty()) {
    auto& texts = s.instructions.emplace();
    for (size_t i = 0; i < pack->ids.scenarios.size(); ++i)
      texts[pack->ids.scenarios[i]] = "Find " + pack->scenario_targets[i] + ".";
  }
  auto stage = io::StagedDirectory::Create(args.out, options);
  if (!stage) return fail(stage.error());
  if (auto st = tasks::WriteSubmission(s, stage->path()); !st)
    return fail(st.error());
  if (auto st = stage->Commit(); !st) return fail(st.error());
  ctx.Info(s.name + " → " + args.out);
  return 0;
}

}  // namespace

void AddTasksCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<TasksArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tasks",
      "Task packs and submissions: the benchmark for another system (see "
      "gist score)");
  cmd->require_subcommand(1);
  auto force_flag = [&](CLI::App* sub) {
    sub->add_flag("--force",
                  args->force,
                  "Replace an existing non-empty --out folder that gist did "
                  "not write (never an input)");
  };

  CLI::App* exp = cmd->add_subcommand(
      "export",
      "Write a task pack from a gist bench folder: the capture without its "
      "ground truth, the search queries, the localization walk, the "
      "scenarios");
  exp->add_option(
         "bench_out", args->bench_out, "A finished gist bench --out folder")
      ->required()
      ->check(NonEmptyPath());
  exp->add_option("--out", args->out, "Task pack folder to write")
      ->required()
      ->check(NonEmptyPath());
  force_flag(exp);
  exp->callback(
      [args, &ctx, exit_code] { *exit_code = RunExport(*args, ctx); });

  CLI::App* sub = cmd->add_subcommand(
      "submission",
      "Write GIST's own answers of a gist bench folder as a submission (what "
      "gist score grades exactly as the bench did)");
  sub->add_option(
         "bench_out", args->bench_out, "A finished gist bench --out folder")
      ->required()
      ->check(NonEmptyPath());
  sub->add_option("--out", args->out, "Submission folder to write")
      ->required()
      ->check(NonEmptyPath());
  force_flag(sub);
  sub->callback(
      [args, &ctx, exit_code] { *exit_code = RunSubmission(*args, ctx); });

  CLI::App* base = cmd->add_subcommand(
      "baseline",
      "Write the baseline submission: a map's geometry (no products), random "
      "poses for the pack's localization frames, instructions that only name "
      "the target");
  base->add_option("pack", args->pack, "The task pack")
      ->required()
      ->check(NonEmptyPath());
  base->add_option("--map",
                   args->map,
                   "A map bundle of the pack's capture (e.g. gist map "
                   "PACK/capture --out MAP)")
      ->required()
      ->check(NonEmptyPath());
  base->add_option("--out", args->out, "Submission folder to write")
      ->required()
      ->check(NonEmptyPath());
  base->add_option("--seed", args->seed, "Seed of the random poses")
      ->capture_default_str()
      ->check(SeedValue());
  base->add_option("--hypotheses", args->hypotheses, "Random poses per frame")
      ->capture_default_str()
      ->check(IntegerIn(1, 100));
  force_flag(base);
  base->callback(
      [args, &ctx, exit_code] { *exit_code = RunBaseline(*args, ctx); });
}

}  // namespace gist::harness
