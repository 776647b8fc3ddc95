// gist bench: the paper's tables and figures from one command. Stages
// generate → render → map → evaluate → report run in-process with the same
// library calls (and, for map, the same command code) as the subcommands; each
// of the first three is cached in OUT/cache/<stage>-<hash>/ by a hash of its
// parameters and its upstream stage's hash (bench/stage_cache.h), so a rerun
// after changing a mapping parameter re-maps without re-rendering.
//
//   gist bench --preset ci-small --seed 1 --every 60 --out out/ci
//   gist bench --out out/b --set topology.turn_threshold_deg=45
//   gist bench --compare out/a/results.json out/b/results.json
//
// OUT/results.json (bench/bench_results.h), OUT/report.md, OUT/report.html
// (self-contained), OUT/tables/*.csv and OUT/figures/*.png.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "bench/bench_config.h"
#include "bench/bench_results.h"
#include "bench/bench_seeds.h"
#include "bench/stage_cache.h"
#include "cli_flags.h"
#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/generators/store_generator.h"
#include "gist/io/atomic_file.h"
#include "gist/reports/bench_report.h"
#include "tasks/task_pack.h"

#ifndef GIST_VERSION
#define GIST_VERSION "0.0.0"
#endif

namespace gist::harness {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct BenchArgs {
  bench::ConfigRequest request;
  uint64_t seed = 1;
  std::string seeds;  // --seeds 1,2,3: one bench per seed and the headline
  std::string out;
  std::string cache;       // --cache DIR ("" = OUT/cache)
  std::string stop_after;  // --stop-after generate|render|map ("" = report)
  bool print_config = false;
  bool force = false;
  std::vector<std::string> compare;
};

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

// Runs `gist map` in-process through its own command code (flags and
// behaviour exactly those of the subcommand). Returns its stage timings.
Result<std::vector<std::pair<std::string, double>>> RunMapCommand(
    const fs::path& capture_dir,
    const fs::path& out_dir,
    const fs::path& config_file,
    uint64_t sensor_seed,
    const CliContext& parent) {
  CLI::App app{"gist"};
  CliContext ctx;
  ctx.quiet = parent.quiet;
  ctx.verbose = parent.verbose;
  int code = 0;
  AddMapCommand(app, ctx, &code);
  const std::vector<std::string> argv = {"gist",
                                         "map",
                                         capture_dir.string(),
                                         "--out",
                                         out_dir.string(),
                                         "--config",
                                         config_file.string(),
                                         "--sensor-seed",
                                         std::to_string(sensor_seed)};
  std::vector<const char*> ptrs;
  for (const auto& a : argv) ptrs.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(ptrs.size()), ptrs.data());
  } catch (const CLI::ParseError& e) {
    return InvalidArgument(std::string("map: ") + e.what());
  }
  // The map command printed its one-line error already.
  if (code != 0) return MakeError(ErrorCode::kFailedPrecondition, "");
  return ctx.timings();
}

// `p` relative to the working folder when it lies inside it.
std::string Shorten(const fs::path& p) {
  std::error_code ec;
  const fs::path rel = fs::relative(p, fs::current_path(ec), ec);
  if (ec || rel.empty() || rel.string().starts_with("..")) return p.string();
  return rel.string();
}

int RunCompare(const BenchArgs& args, CliContext& ctx) {
  if (args.compare.size() != 2) {
    return ctx.Fail("bench",
                    Error{ErrorCode::kInvalidArgument,
                          "--compare takes two results.json files"});
  }
  auto a = ReadJsonFile(args.compare[0]);
  if (!a) return ctx.Fail("bench", a.error());
  auto b = ReadJsonFile(args.compare[1]);
  if (!b) return ctx.Fail("bench", b.error());
  std::fputs(
      bench::CompareResultsTable(*a, *b, args.compare[0], args.compare[1])
          .c_str(),
      stdout);
  return 0;
}

int RunSeeds(const BenchArgs& args, CliContext& ctx);

int RunBench(const BenchArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  if (!args.compare.empty()) return RunCompare(args, ctx);
  if (!args.seeds.empty()) return RunSeeds(args, ctx);
  const auto t_start = std::chrono::steady_clock::now();
  auto fail = [&](const Error& e) { return ctx.Fail("bench", e); };
  auto config = bench::ResolveBenchConfig(args.request);
  if (!config) return fail(config.error());
  const bench::StageKeys keys =
      bench::MakeStageKeys(config->doc, args.seed, GIST_VERSION);
  if (args.print_config) {
    const json doc = {{"preset", config->spec.name},
                      {"seed", args.seed},
                      {"config", config->doc},
                      {"stages",
                       {{"generate", bench::StageHash(keys.generate)},
                        {"render", bench::StageHash(keys.render)},
                        {"map", bench::StageHash(keys.map)}}}};
    std::fputs((doc.dump(1) + "\n").c_str(), stdout);
    return 0;
  }
  const fs::path out =
      args.out.empty()
          ? fs::path(StrFormat("out/bench-%s-seed%llu",
                               config->spec.name.c_str(),
                               static_cast<unsigned long long>(args.seed)))
          : fs::path(args.out);
  std::error_code ec;
  // A bench folder from before output markers (results.json or report.md
  // beside its stage cache) is a previous bench output, claimed as if with
  // --force, so that `bash scripts/run.sh` runs again over it.
  const bool earlier_bench = !fs::exists(out / io::kOutputMarker, ec) &&
                             fs::is_directory(out / "cache", ec) &&
                             (fs::exists(out / "results.json", ec) ||
                              fs::exists(out / "report.md", ec));
  if (auto s = io::ClaimOutputFolder(
          out, {.kind = "bench", .force = args.force || earlier_bench});
      !s)
    return fail(s.error());
  fs::create_directories(out, ec);
  if (ec)
    return fail(
        Error{ErrorCode::kIo,
              out.string() + ": cannot create folder: " + ec.message()});
  if (auto s = io::WriteOutputMarker(out, "bench"); !s) return fail(s.error());
  // A failed run must not leave an earlier run's results looking current.
  if (args.stop_after.empty()) fs::remove(out / "results.json", ec);
  const bench::StageCache cache(args.cache.empty() ? out / "cache"
                                                   : fs::path(args.cache));
  // Holds a stage's lock from its look-up to its commit (stage_cache.h).
  auto lock = [&](const char* stage, const json& key) {
    return cache.Lock(stage, key, [&] {
      ctx.Info(StrFormat("%s: waiting for another run building it in %s",
                         stage,
                         Shorten(cache.root()).c_str()));
    });
  };
  const std::string name =
      StrFormat("%s-seed%llu",
                config->spec.name.c_str(),
                static_cast<unsigned long long>(args.seed));
  json timings = json::object();

  // generate
  const json& gen_key = keys.generate;
  auto gen_lock = lock("generate", gen_key);
  if (!gen_lock) return fail(gen_lock.error());
  bench::StageCache::Entry gen = cache.Find("generate", gen_key);
  const fs::path store_dir = gen.dir / name;
  const bool gen_hit = gen.hit;
  if (gen.hit) {
    ctx.Info(StrFormat("generate: cached (%s)", Shorten(gen.dir).c_str()));
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    auto store =
        generators::GenerateStore(config->spec, args.seed, ctx.progress());
    if (!store) return fail(store.error());
    if (auto s = generators::WriteStore(*store, store_dir); !s)
      return fail(s.error());
    const double seconds = Since(t0);
    if (auto s = cache.Commit(gen, gen_key, {{"seconds", seconds}}); !s)
      return fail(s.error());
    ctx.Info(StrFormat(
        "generate: %.1f s → %s", seconds, Shorten(store_dir).c_str()));
  }
  timings["generate"] = gen.record.value("seconds", 0.0);
  gen_lock->Release();

  if (args.stop_after == "generate") return 0;

  // render
  const json& render_key = keys.render;
  auto render_lock = lock("render", render_key);
  if (!render_lock) return fail(render_lock.error());
  bench::StageCache::Entry render = cache.Find("render", render_key);
  const fs::path capture_dir = render.dir / name;
  const bool render_hit = render.hit;
  if (render.hit) {
    ctx.Info(StrFormat("render: cached (%s, %d frames)",
                       Shorten(render.dir).c_str(),
                       render.record.value("frames", 0)));
  } else {
    auto summary = generators::RenderCapture(
        store_dir, capture_dir, config->render, args.seed, ctx.progress());
    if (!summary) return fail(summary.error());
    const json record = {{"seconds", summary->seconds_total},
                         {"seconds_rendering", summary->seconds_rendering},
                         {"frames", summary->frames},
                         {"poses", summary->poses},
                         {"walk_length_m", summary->walk_length_m},
                         {"walk_duration_s", summary->walk_duration_s}};
    if (auto s = cache.Commit(render, render_key, record); !s)
      return fail(s.error());
    ctx.Info(
        StrFormat("render: %d frames in %.1f s (%.1f frames/s) → %s",
                  summary->frames,
                  summary->seconds_total,
                  summary->frames / std::max(1e-9, summary->seconds_rendering),
                  Shorten(capture_dir).c_str()));
  }
  timings["render"] = render.record.value("seconds", 0.0);
  render_lock->Release();

  // map (+ the map command's scoring against ground truth)
  if (args.stop_after == "render") return 0;

  const json& map_key = keys.map;
  auto map_lock = lock("map", map_key);
  if (!map_lock) return fail(map_lock.error());
  bench::StageCache::Entry map = cache.Find("map", map_key);
  const fs::path map_dir = map.dir / "map";
  const bool map_hit = map.hit;
  if (map.hit) {
    ctx.Info(StrFormat("map: cached (%s)", Shorten(map.dir).c_str()));
  } else {
    const fs::path config_file =
        cache.root() / ("map-" + map.hash + ".config.json");
    if (auto s = io::WriteFileAtomic(config_file, config->doc["map"].dump(1));
        !s)
      return fail(s.error());
    const auto t0 = std::chrono::steady_clock::now();
    auto stages =
        RunMapCommand(capture_dir, map_dir, config_file, args.seed, ctx);
    fs::remove(config_file, ec);
    if (!stages) {
      if (stages.error().message.empty()) return 1;
      return fail(stages.error());
    }
    const double seconds = Since(t0);
    json parts = json::object();
    double metrics_s = 0.0;
    for (const auto& [stage, s] : *stages) {
      if (stage == "metrics") {
        metrics_s += s;
      } else {
        parts[stage] = parts.value(stage, 0.0) + s;
      }
    }
    const json record = {{"seconds", seconds - metrics_s},
                         {"metrics_seconds", metrics_s},
                         {"stages", parts}};
    if (auto s = cache.Commit(map, map_key, record); !s) return fail(s.error());
    ctx.Info(StrFormat("map: %.1f s (+ %.1f s scoring) → %s",
                       seconds - metrics_s,
                       metrics_s,
                       Shorten(map_dir).c_str()));
  }
  timings["map"] = map.record.value("seconds", 0.0);
  timings["map_stages"] = map.record.value("stages", json::object());
  map_lock->Release();
  // Where gist tasks export and gist score find this run's stages.
  if (auto s = tasks::WriteBenchStages(out, store_dir, capture_dir, map_dir);
      !s)
    return fail(s.error());
  if (args.stop_after == "map") return 0;

  // evaluate
  const auto t_eval = std::chrono::steady_clock::now();
  json results = {{"format_version", bench::kResultsFormatVersion},
                  {"preset", config->spec.name},
                  {"seed", args.seed},
                  {"config", config->doc},
                  {"provenance", bench::Provenance(GIST_VERSION)}};
  results["config"]["map_sensor_seed"] = args.seed;
  if (auto s = bench::CollectResults({store_dir, map_dir}, results); !s)
    return fail(s.error());
  bench::MarkPending(results);
  bench::LabelCalibrations(results);
  timings["evaluate"] =
      map.record.value("metrics_seconds", 0.0) + Since(t_eval);
  ctx.Info(
      StrFormat("evaluate: %.1f s (scoring in the map stage%s + collecting)",
                timings["evaluate"].get<double>(),
                map_hit ? ", cached" : ""));

  // report
  const auto t_report = std::chrono::steady_clock::now();
  struct FigureSource {
    const char* id;
    fs::path png;
    std::string title, alt;
  };
  const std::vector<FigureSource> sources = {
      {"store",
       store_dir / "store.png",
       "The generated store: fixtures, products coloured by zone, entrance, "
       "scenario targets and the aisle graph",
       "Top-down plan of the generated store with its fixtures, products "
       "coloured by zone, the entrance, the scenario targets and the aisle "
       "graph"},
      {"routes",
       map_dir / "routes.png",
       "The scenarios routed on our map from the entrance",
       "The built occupancy map with the navigation graph and each "
       "scenario's route from the entrance to its product"},
      {"occupancy",
       map_dir / "occupancy.png",
       "Occupancy grid built from the capture's depth and poses",
       "Occupancy grid built from the capture: free, occupied and unknown "
       "cells"},
      {"topology",
       map_dir / "topology.png",
       "Skeleton of the free space and the navigation graph",
       "The free space's skeleton and the navigation graph's nodes and "
       "edges over the occupancy grid"},
      {"products",
       map_dir / "products.png",
       "Semantic topology: the product map over the graph",
       "The navigation graph with every product of the product map as a "
       "dot; sharp and blurred entries distinguished"},
      {"recall_vs_calls",
       map_dir / "recall_vs_calls.png",
       "SKU recall against labeller calls: the paper's crop rule and "
       "product tracks over the same detections",
       "A line chart of SKU recall against the number of labeller calls, one "
       "line for the paper's crop rule and one for product tracks"},
      {"zones",
       map_dir / "zones.png",
       "Zones voted by the mapped products (k = 5 nearest), with the "
       "largest zones in the legend",
       "The free space of the map coloured by predicted zone, the voting "
       "products as dots and a legend of the zones by area"},
      {"localization",
       map_dir / "localization.png",
       "One-shot localization: true and predicted poses, mirrored-aisle "
       "confusions highlighted",
       "The map with an arrow for each query frame's true pose and its "
       "top-1 predicted pose, mirrored confusions in another colour"},
  };
  auto figures_stage =
      io::StagedDirectory::Create(out / "figures", {.kind = "figures"});
  if (!figures_stage) return fail(figures_stage.error());
  std::vector<reports::ReportFigure> figures;
  const bool has_scenarios = results["scenarios"].value("count", 0) > 0;
  for (const FigureSource& f : sources) {
    if (!fs::is_regular_file(f.png, ec)) continue;
    if (std::string_view(f.id) == "routes" && !has_scenarios) continue;
    const fs::path dst = figures_stage->path() / (std::string(f.id) + ".png");
    fs::copy_file(f.png, dst, fs::copy_options::overwrite_existing, ec);
    if (ec)
      return fail(
          Error{ErrorCode::kIo,
                dst.string() + ": cannot copy the figure: " + ec.message()});
    figures.push_back({f.id,
                       f.title,
                       f.alt,
                       out / "figures" / (std::string(f.id) + ".png"),
                       "figures/" + std::string(f.id) + ".png"});
  }
  if (auto s = figures_stage->Commit(); !s) return fail(s.error());

  // Whether each stage was found in the cache at the start of this run.
  const json cached = {
      {"generate", gen_hit}, {"render", render_hit}, {"map", map_hit}};
  results["run"] = {{"cached", cached}};
  timings["report"] = 0.0;
  timings["total"] =
      timings["generate"].get<double>() + timings["render"].get<double>() +
      timings["map"].get<double>() + timings["evaluate"].get<double>();
  // Over what CollectResults put there (evaluate_parts).
  if (!results["timings_s"].is_object()) results["timings_s"] = json::object();
  results["timings_s"].update(timings);
  if (render.record.contains("seconds_rendering")) {
    results["run"]["render_frames_per_s"] =
        render.record.value("frames", 0) /
        std::max(1e-9, render.record.value("seconds_rendering", 0.0));
  }

  auto write_report = [&]() -> Status {
    GIST_ASSIGN_OR_RETURN(const std::vector<reports::ReportTable> tables,
                          reports::BenchTables(results));
    GIST_ASSIGN_OR_RETURN(
        auto tables_stage,
        io::StagedDirectory::Create(out / "tables", {.kind = "tables"}));
    for (const auto& t : tables) {
      GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
          tables_stage.path() / (t.id + ".csv"), reports::TableCsv(t)));
    }
    GIST_RETURN_IF_ERROR(tables_stage.Commit());
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
        out / "report.md",
        reports::BenchReportMarkdown(results, tables, figures)));
    GIST_ASSIGN_OR_RETURN(std::string html,
                          reports::BenchReportHtml(results, tables, figures));
    return io::WriteFileAtomic(out / "report.html", html);
  };
  // The report shows this run's report time and wall time, so the figures are
  // settled first and the report written once with them.
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  results["timings_s"]["report"] = Since(t_report);
  results["timings_s"]["total"] = results["timings_s"]["total"].get<double>() +
                                  results["timings_s"]["report"].get<double>();
  results["run"]["wall_s"] = Since(t_start);
  results["run"]["peak_rss_mb"] = usage.ru_maxrss / 1024.0;
  if (auto s = write_report(); !s) return fail(s.error());
  if (auto s =
          io::WriteFileAtomic(out / "results.json", results.dump(1) + "\n");
      !s)
    return fail(s.error());
  auto number = [](const json& v, const char* format) {
    return v.is_number() ? StrFormat(format, v.get<double>())
                         : std::string("—");
  };
  ctx.Info(StrFormat(
      "%s seed %llu: occupied IoU %s, aisle coverage %s, scenarios %d/%d "
      "within "
      "tolerance, %s keyframes of %s frames, SKU recall %s; %.1f s → %s",
      config->spec.name.c_str(),
      static_cast<unsigned long long>(args.seed),
      number(results["occupancy"]["iou_occupied"], "%.3f").c_str(),
      number(results["topology"]["gt_aisle_coverage"], "%.3f").c_str(),
      results["scenarios"]["within_tolerance"].get<int>(),
      results["scenarios"]["count"].get<int>(),
      number(results["keyframes"]["keyframes"], "%.0f").c_str(),
      number(results["keyframes"]["frames"], "%.0f").c_str(),
      number(results["semantic_map"]["sku_recall"], "%.3f").c_str(),
      Since(t_start),
      Shorten(out / "report.html").c_str()));
  return 0;
}

// `--seeds`: one bench per seed in OUT/seed-N, sharing the stage cache, then
// the headline over seeds (bench/bench_seeds.h) in OUT/results.json,
// OUT/report.md and OUT/tables/seeds.csv. Fails at the first seed that
// fails, leaving no OUT/results.json.
int RunSeeds(const BenchArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("bench", e); };
  if (args.print_config || !args.stop_after.empty())
    return fail(
        InvalidArgument(
            "--seeds runs whole benches: it takes neither --print-config nor "
            "--stop-after (use --seed N for one)")
            .error());
  auto seeds = bench::ParseSeedList(args.seeds);
  if (!seeds) return fail(seeds.error());
  auto config = bench::ResolveBenchConfig(args.request);
  if (!config) return fail(config.error());
  std::string list;
  for (uint64_t s : *seeds)
    list += (list.empty() ? "" : "-") + std::to_string(s);
  const fs::path out =
      args.out.empty()
          ? fs::path("out/bench-" + config->spec.name + "-seeds" + list)
          : fs::path(args.out);
  if (auto s = io::ClaimOutputFolder(
          out, {.kind = "bench-seeds", .force = args.force});
      !s)
    return fail(s.error());
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec)
    return fail(
        Error{ErrorCode::kIo,
              out.string() + ": cannot create folder: " + ec.message()});
  if (auto s = io::WriteOutputMarker(out, "bench-seeds"); !s)
    return fail(s.error());
  fs::remove(out / "results.json", ec);
  std::vector<bench::SeedRun> runs;
  for (uint64_t seed : *seeds) {
    BenchArgs one = args;
    one.seeds.clear();
    one.seed = seed;
    one.out = (out / ("seed-" + std::to_string(seed))).string();
    if (one.cache.empty()) one.cache = (out / "cache").string();
    if (const int rc = RunBench(one, ctx); rc != 0) return rc;
    auto results = ReadJsonFile(fs::path(one.out) / "results.json");
    if (!results) return fail(results.error());
    runs.push_back({seed, "seed-" + std::to_string(seed), *std::move(results)});
  }
  const json summary = bench::SummariseSeeds(config->spec.name, runs);
  const reports::ReportTable table = bench::SeedsTable(summary);
  auto tables_stage =
      io::StagedDirectory::Create(out / "tables", {.kind = "tables"});
  if (!tables_stage) return fail(tables_stage.error());
  if (auto s = io::WriteFileAtomic(tables_stage->path() / "seeds.csv",
                                   reports::TableCsv(table));
      !s)
    return fail(s.error());
  if (auto s = tables_stage->Commit(); !s) return fail(s.error());
  if (auto s = io::WriteFileAtomic(out / "report.md",
                                   bench::SeedsReportMarkdown(summary, table));
      !s)
    return fail(s.error());
  if (auto s =
          io::WriteFileAtomic(out / "results.json", summary.dump(1) + "\n");
      !s)
    return fail(s.error());
  ctx.Info(StrFormat("%s seeds %s: headline over %zu seeds → %s",
                     config->spec.name.c_str(),
                     args.seeds.c_str(),
                     seeds->size(),
                     Shorten(out / "report.md").c_str()));
  return 0;
}

}  // namespace

void AddBenchCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Generate → render → map → evaluate → report: the paper's tables and "
      "figures from one command (stages cached by their parameters)");
  cmd->add_option("--preset",
                  args->request.preset,
                  "Store preset (gist generate --list-presets)")
      ->capture_default_str();
  CLI::Option* seed_option =
      cmd->add_option("--seed",
                      args->seed,
                      "Seed of the store, the walk and the sensors")
          ->capture_default_str()
          ->check(SeedValue());
  CLI::Option* seeds_option =
      cmd->add_option("--seeds",
                      args->seeds,
                      "Run one bench per seed (\"1,2,3\", \"1-5\") into "
                      "OUT/seed-N and report every headline figure as the mean "
                      "and 95 % interval over seeds (OUT/results.json, "
                      "OUT/report.md)");
  seeds_option->excludes(seed_option);
  cmd->add_option("--out",
                  args->out,
                  "Output folder (default out/bench-<preset>-seed<N>); stage "
                  "caches go to OUT/cache/ unless --cache")
      ->check(NonEmptyPath());
  cmd->add_flag(
      "--force",
      args->force,
      "Replace an existing non-empty --out folder that gist did not write "
      "(never an input, /, the home folder or a git work tree)");
  cmd->add_option("--cache",
                  args->cache,
                  "Stage cache folder (default OUT/cache); runs may share one "
                  "at once: a stage is built by one run, the others wait and "
                  "reuse it")
      ->check(NonEmptyPath());
  cmd->add_option("--stop-after",
                  args->stop_after,
                  "Stop after this stage, writing only the cache (a sweep's "
                  "prepare step renders once for many maps)")
      ->check(CLI::IsMember({"generate", "render", "map"}));
  cmd->add_flag("--print-config",
                args->print_config,
                "Print the effective configuration and the stage hashes as "
                "JSON and exit (validates --config and --set)");
  cmd->add_option("--config",
                  args->request.config,
                  "JSON file {\"generate\": {spec fields}, \"render\": {...}, "
                  "\"map\": {...}} merged over the defaults (see results.json "
                  "→ config)");
  cmd->add_option(
      "--set",
      args->request.overrides,
      "Override a parameter, e.g. --set topology.turn_threshold_deg=45, "
      "render.lidar.max_range_m=4, generate.aisles.width_min_m=1.2 "
      "(repeatable; unprefixed keys are looked up in map, render, "
      "generate)");
  cmd->add_option("--frames",
                  args->request.frames,
                  "Render only the first N frames (default: all)")
      ->check(IntegerIn(1, 2147483647));
  cmd->add_option("--every",
                  args->request.every,
                  "Render a frame every K poses (default 6: 10 fps; ci-small "
                  "60: 1 fps, as "
                  "CI runs it)")
      ->check(IntegerIn(1, 100000));
  cmd->add_option("--threads",
                  args->request.threads,
                  "Worker threads for render and map (default: every core for "
                  "render, 2 for map)")
      ->check(IntegerIn(1, 1024));
  CLI::Option* compare_option =
      cmd->add_option("--compare",
                      args->compare,
                      "Compare two results.json files: each numeric key, A, B, "
                      "difference, relative difference")
          ->expected(2);
  seeds_option->excludes(compare_option);
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunBench(*args, ctx); });
}

}  // namespace gist::harness
