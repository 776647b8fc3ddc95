// gist sweep: ablation sweeps over `gist bench` parameters, presets and seeds,
// run by existing engines (GNU parallel, a Slurm job array); nothing here
// schedules.
//
//   gist sweep plan scenes/data/sweeps/ci-small.json --out out/sweep
//   bash out/sweep/run-parallel.sh           # or: bash
//   out/sweep/submit-slurm.sh gist sweep merge out/sweep               # →
//   out/sweep/merge/
//
// `plan` validates every job's overrides as bench would and writes jobs.json,
// jobs.tsv and the runner scripts (sweep/sweep_runners.h); `job DIR K` and
// `prepare DIR K` run one job (gist bench in-process, --out DIR/jobs/K, the
// sweep's shared --cache) and are what the runners call; `merge` collects
// the results (sweep/sweep_merge.h).
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <system_error>

#include "bench/bench_config.h"
#include "cli_flags.h"
#include "commands.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/scenes/embedded_data.h"
#include "sweep/sweep_merge.h"
#include "sweep/sweep_plan.h"
#include "sweep/sweep_runners.h"

#ifndef GIST_VERSION
#define GIST_VERSION "0.0.0"
#endif

namespace gist::harness {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kPlanFile = "jobs.json";

struct SweepArgs {
  std::string spec;
  std::string dir;
  std::string cache;
  std::string gist;
  std::vector<std::string> sbatch;
  int id = -1;
  std::string merge_out;
};

std::string Shorten(const fs::path& p) {
  std::error_code ec;
  const fs::path rel = fs::relative(p, fs::current_path(ec), ec);
  if (ec || rel.empty() || rel.string().starts_with("..")) return p.string();
  return rel.string();
}

std::string JobsTsv(const sweep::SweepPlan& plan) {
  std::string out = "job\tpreset\tseed\tprepare";
  for (const auto& p : plan.parameters) out.append("\t").append(p);
  out += "\n";
  for (const auto& job : plan.jobs) {
    out += StrFormat("%d\t%s\t%llu\t%d",
                     job.id,
                     job.preset.c_str(),
                     static_cast<unsigned long long>(job.seed),
                     job.prepare);
    for (const auto& v : job.values)
      out.append("\t").append(sweep::ValueText(v));
    out += "\n";
  }
  return out;
}

int RunPlan(const SweepArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("sweep plan", e); };
  auto fail_with = [&](std::unexpected<Error> e) { return fail(e.error()); };
  // A file, or the name of a shipped spec (scenes/data/sweeps/NAME.json).
  std::error_code ec;
  Result<json> spec_json = json();
  if (fs::is_regular_file(args.spec, ec)) {
    spec_json = ReadJsonFile(args.spec);
  } else if (auto text =
                 scenes::EmbeddedFile("sweeps/" + args.spec + ".json")) {
    spec_json = ParseJson(*text, "sweeps/" + args.spec + ".json");
  } else {
    std::string names;
    for (const auto& f : scenes::EmbeddedFiles())
      if (f.starts_with("sweeps/") && f.ends_with(".json"))
        names += (names.empty() ? "" : ", ") + f.substr(7, f.size() - 12);
    return fail_with(InvalidArgument(
        args.spec + ": no such file, nor a shipped sweep (" + names + ")"));
  }
  if (!spec_json) return fail(spec_json.error());
  auto spec = sweep::SweepSpecFromJson(*spec_json, args.spec);
  if (!spec) return fail(spec.error());
  auto plan = sweep::PlanSweep(*spec, *spec_json, args.spec, GIST_VERSION);
  if (!plan) return fail(plan.error());

  const fs::path dir = fs::absolute(args.dir, ec);
  const std::string cache =
      args.cache.empty() ? "cache" : fs::absolute(args.cache, ec).string();
  const json doc = sweep::PlanToJson(*plan, cache);
  const fs::path plan_file = dir / kPlanFile;
  if (fs::exists(plan_file, ec)) {
    auto old = ReadJsonFile(plan_file.string());
    if (!old || *old != doc)
      return fail_with(InvalidArgument(
          plan_file.string() +
          ": the folder holds another sweep's plan (plan into a new folder, "
          "or remove it)"));
  }
  std::string gist = args.gist;
  if (gist.empty()) {
    gist = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) return fail_with(IoError("/proc/self/exe: " + ec.message()));
  }
  gist = fs::absolute(gist, ec).string();
  for (const char* sub : {"logs", "jobs"}) {
    fs::create_directories(dir / sub, ec);
    if (ec)
      return fail_with(IoError((dir / sub).string() +
                               ": cannot create folder: " + ec.message()));
  }
  if (auto s = io::WriteFileAtomic(plan_file, doc.dump(1) + "\n"); !s)
    return fail(s.error());
  if (auto s = io::WriteFileAtomic(dir / "jobs.tsv", JobsTsv(*plan)); !s)
    return fail(s.error());
  const sweep::RunnerOptions options{gist, dir.string(), args.sbatch};
  for (const auto& script : sweep::RunnerScripts(*plan, options)) {
    const fs::path path = dir / script.file;
    if (auto s = io::WriteFileAtomic(path, script.text); !s)
      return fail(s.error());
    ::chmod(path.c_str(), 0755);
  }
  ctx.Info(StrFormat(
      "sweep plan: %s: %zu jobs (%zu preset%s × %zu seed%s × %zu point%s), "
      "%zu capture%s to prepare → %s",
      spec->name.c_str(),
      plan->jobs.size(),
      spec->presets.size(),
      spec->presets.size() == 1 ? "" : "s",
      spec->seeds.size(),
      spec->seeds.size() == 1 ? "" : "s",
      plan->jobs.size() / (spec->presets.size() * spec->seeds.size()),
      plan->jobs.size() / (spec->presets.size() * spec->seeds.size()) == 1
          ? ""
          : "s",
      plan->prepare.size(),
      plan->prepare.size() == 1 ? "" : "s",
      Shorten(dir).c_str()));
  ctx.Info(StrFormat("run: bash %s/run-parallel.sh, or bash %s/submit-slurm.sh",
                     Shorten(dir).c_str(),
                     Shorten(dir).c_str()));
  return 0;
}

Result<sweep::StoredPlan> LoadPlan(const fs::path& dir) {
  const fs::path file = dir / kPlanFile;
  GIST_ASSIGN_OR_RETURN(json doc, ReadJsonFile(file.string()));
  return sweep::PlanFromJson(doc, file.string());
}

fs::path CacheDir(const fs::path& dir, const std::string& cache) {
  const fs::path c(cache);
  return c.is_absolute() ? c : dir / c;
}

// Runs `gist bench ARGS` in-process through its own command code.
int RunBenchCommand(const std::vector<std::string>& bench_args,
                    const CliContext& parent) {
  CLI::App app{"gist"};
  CliContext ctx;
  ctx.quiet = parent.quiet;
  ctx.verbose = parent.verbose;
  int code = 0;
  AddBenchCommand(app, ctx, &code);
  std::vector<std::string> argv = {"gist", "bench"};
  argv.insert(argv.end(), bench_args.begin(), bench_args.end());
  std::vector<const char*> ptrs;
  for (const auto& a : argv) ptrs.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(ptrs.size()), ptrs.data());
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "gist sweep: error: bench: %s\n", e.what());
    return 2;
  }
  return code;
}

std::string CommandLine(const std::vector<std::string>& args) {
  std::string s = "gist bench";
  for (const auto& a : args) {
    const bool plain =
        a.find_first_of(" \t\"'\\$`*?[]{}()<>|&;!#~") == std::string::npos;
    s.append(" ").append((plain ? a : sweep::ShellQuote(a)));
  }
  return s;
}

// `what` is "job" or "prepare".
int RunOne(const SweepArgs& args, CliContext& ctx, const std::string& what) {
  const std::string command = "sweep " + what;
  auto fail = [&](const Error& e) { return ctx.Fail(command, e); };
  auto fail_with = [&](std::unexpected<Error> e) { return fail(e.error()); };
  const fs::path dir(args.dir);
  auto stored = LoadPlan(dir);
  if (!stored) return fail(stored.error());
  const sweep::SweepPlan& plan = stored->plan;
  const size_t count = what == "job" ? plan.jobs.size() : plan.prepare.size();
  if (args.id < 0 || static_cast<size_t>(args.id) >= count)
    return fail_with(
        InvalidArgument(StrFormat("%s: %s %d: the plan has %s 0-%zu",
                                  (dir / kPlanFile).c_str(),
                                  what.c_str(),
                                  args.id,
                                  what == "job" ? "jobs" : "prepare jobs",
                                  count - 1)));
  std::vector<std::string> bench_args = what == "job"
                                            ? plan.jobs[args.id].bench_args
                                            : plan.prepare[args.id].bench_args;
  const fs::path out = dir / (what == "job" ? "jobs" : "prepare") /
                       sweep::JobFolderName(args.id);
  bench_args.insert(bench_args.end(),
                    {"--out",
                     out.string(),
                     "--cache",
                     CacheDir(dir, stored->cache).string()});
  ctx.Info(StrFormat("%s %d of %s (%zu): %s",
                     what.c_str(),
                     args.id,
                     plan.spec.name.c_str(),
                     count,
                     CommandLine(bench_args).c_str()));
  return RunBenchCommand(bench_args, ctx);
}

int RunMerge(const SweepArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("sweep merge", e); };
  auto fail_with = [&](std::unexpected<Error> e) { return fail(e.error()); };
  const fs::path dir(args.dir);
  auto stored = LoadPlan(dir);
  if (!stored) return fail(stored.error());
  const sweep::SweepPlan& plan = stored->plan;
  std::map<int, json> results;
  std::error_code ec;
  for (const auto& job : plan.jobs) {
    const fs::path file =
        dir / "jobs" / sweep::JobFolderName(job.id) / "results.json";
    if (!fs::is_regular_file(file, ec)) continue;
    auto doc = ReadJsonFile(file.string());
    if (!doc) return fail(doc.error());
    results.emplace(job.id, std::move(*doc));
  }
  if (results.empty())
    return fail_with(FailedPrecondition(
        dir.string() + ": no job has a results.json yet (run the jobs first)"));
  auto merged = sweep::MergeSweep(plan, results);
  if (!merged) return fail(merged.error());
  const std::vector<sweep::SweepFigure> figures = sweep::SweepFigures(*merged);
  const fs::path out =
      args.merge_out.empty() ? dir / "merge" : fs::path(args.merge_out);
  auto write = [&]() -> Status {
    GIST_ASSIGN_OR_RETURN(
        auto stage, io::StagedDirectory::Create(out, {.kind = "sweep merge"}));
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(stage.path() / "results.csv",
                                             sweep::MergedCsv(*merged)));
    GIST_RETURN_IF_ERROR(
        io::WriteFileAtomic(stage.path() / "summary.md",
                            sweep::SweepSummaryMarkdown(*merged, figures)));
    fs::create_directories(stage.path() / "plots", ec);
    if (ec)
      return IoError((stage.path() / "plots").string() +
                     ": cannot create folder: " + ec.message());
    for (const auto& f : figures) {
      GIST_RETURN_IF_ERROR(
          io::WriteImageAtomic(stage.path() / "plots" / f.file,
                               reports::DrawSweepPlot(f.axes, f.series)));
    }
    return stage.Commit();
  };
  if (auto s = write(); !s) return fail(s.error());
  if (!merged->missing.empty()) {
    std::string ids;
    for (int id : merged->missing)
      ids += (ids.empty() ? "" : ",") + std::to_string(id);
    std::fprintf(stderr,
                 "gist sweep merge: warning: %zu of %zu jobs have no "
                 "results.json yet (jobs %s)\n",
                 merged->missing.size(),
                 merged->jobs,
                 ids.c_str());
  }
  ctx.Info(
      StrFormat("sweep merge: %zu of %zu jobs, %zu metrics (%zu moved by the "
                "parameters), %zu figures → %s",
                merged->rows.size(),
                merged->jobs,
                merged->metrics.size(),
                merged->moved.size(),
                figures.size(),
                Shorten(out).c_str()));
  return 0;
}

}  // namespace

void AddSweepCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Ablation sweeps: plan gist bench jobs over parameters × presets × "
      "seeds, run them with GNU parallel or a Slurm job array, merge");
  cmd->require_subcommand(1);

  CLI::App* plan = cmd->add_subcommand(
      "plan",
      "Expand a sweep spec into jobs (validated as gist bench would) and "
      "write DIR/jobs.json, jobs.tsv and the runner scripts");
  plan->add_option("spec",
                   args->spec,
                   "Sweep spec (JSON file), or a shipped one: paper-ablation, "
                   "ci-small-ablation, ci-small, drift, drift-ci-small")
      ->required();
  plan->add_option("--out", args->dir, "Sweep folder")
      ->required()
      ->check(NonEmptyPath());
  plan->add_option("--cache",
                   args->cache,
                   "Stage cache shared by the jobs (default DIR/cache); "
                   "another sweep's cache reuses its stores and captures");
  plan->add_option(
      "--gist", args->gist, "gist binary the scripts run (default: this one)");
  plan->add_option("--sbatch",
                   args->sbatch,
                   "Extra #SBATCH option for both arrays, e.g. "
                   "cpus-per-task=2, partition=batch, time=01:00:00 "
                   "(repeatable)");
  plan->callback([args, &ctx, exit_code] { *exit_code = RunPlan(*args, ctx); });

  for (const char* what : {"job", "prepare"}) {
    const bool job = std::string(what) == "job";
    CLI::App* one = cmd->add_subcommand(
        what,
        job ? "Run job K of a planned sweep: gist bench with its overrides, "
              "--out DIR/jobs/K, the sweep's cache (what the runners call)"
            : "Run prepare job K: store and capture of one preset and seed, "
              "into the sweep's cache (bench --stop-after render)");
    one->add_option("dir", args->dir, "Sweep folder (gist sweep plan --out)")
        ->required()
        ->check(CLI::ExistingDirectory);
    one->add_option("id", args->id, "Job number (0-based)")
        ->required()
        ->check(IntegerIn(0, 2147483647));
    one->callback([args, &ctx, exit_code, what] {
      *exit_code = RunOne(*args, ctx, what);
    });
  }

  CLI::App* merge = cmd->add_subcommand(
      "merge",
      "Collect the jobs' results.json into results.csv, plots/ and "
      "summary.md (DIR/merge/)");
  merge->add_option("dir", args->dir, "Sweep folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  merge->add_option(
      "--out", args->merge_out, "Output folder (default DIR/merge)");
  merge->callback(
      [args, &ctx, exit_code] { *exit_code = RunMerge(*args, ctx); });
}

}  // namespace gist::harness
