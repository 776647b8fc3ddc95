// gist score: another system's answers to a task pack, graded against the
// bench run the pack came from, as a row beside GIST's (issue 27).
//
//   gist score PACK --truth BENCH_OUT --submission DIR [--submission DIR2]
//              [--json] [--out DIR]
//
// GIST's row is the bench's own grade of GIST's answers (metrics.json
// "tasks", tasks/grading.h); each submission is graded by the same code. A
// task a submission does not answer is listed as missing, never scored 0.
// Prints one markdown table per task (or, with --json, {"pack", "rows"});
// --out also writes OUT/score.json and OUT/report.md.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli_flags.h"
#include "commands.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "tasks/grading.h"
#include "tasks/submission.h"
#include "tasks/task_pack.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ScoreArgs {
  std::string pack;
  std::string truth;
  std::vector<std::string> submissions;
  bool json = false;
  std::string out;
  bool force = false;
};

// A column of a task's table: a JSON pointer into the task's block.
struct Column {
  const char* header;
  const char* pointer;
  enum Format { kRatio, kPercent, kMetres, kInt } format;
};

struct TaskTable {
  const char* task;
  const char* title;
  std::vector<Column> columns;
};

const std::vector<TaskTable>& Tables() {
  static const std::vector<TaskTable> tables = {
      {"mapping",
       "Mapping: occupancy and graph against the store",
       {{"Occupied IoU", "/occupancy/occupied/iou", Column::kRatio},
        {"Free IoU", "/occupancy/free/iou", Column::kRatio},
        {"Aisle coverage", "/topology/coverage", Column::kPercent},
        {"Edges through obstacles",
         "/topology/edges_through_obstacles",
         Column::kInt},
        {"Scenarios routed", "/scenarios/routed", Column::kInt},
        {"Mean reach (m)", "/scenarios/mean_reach_m", Column::kMetres}}},
      {"products",
       "Product map: entries that name a stocked placement within 1 m",
       {{"Entries", "/entries", Column::kInt},
        {"Placement recall", "/placement_recall", Column::kPercent},
        {"SKU recall", "/sku_recall", Column::kPercent},
        {"Label precision", "/label_precision", Column::kPercent},
        {"Position error, median (m)",
         "/position_error_median_m",
         Column::kMetres}}},
      {"search",
       "Product search: the store's query set (strict; lenient beside it)",
       {{"Queries", "/queries", Column::kInt},
        {"Success", "/success_rate", Column::kPercent},
        {"Exact hit", "/exact_hit_rate", Column::kPercent},
        {"Correct zone fallback", "/fallback_correct_rate", Column::kPercent},
        {"Success, lenient", "/lenient/success_rate", Column::kPercent},
        {"Mean route (m)", "/mean_route_m", Column::kMetres}}},
      {"localization",
       "Localization: the second walk's shelf-facing frames",
       {{"Frames", "/scored_frames", Column::kInt},
        {"Top-1 mean (m)", "/top1_m", Column::kMetres},
        {"Top-1 median (m)", "/all/top1/median", Column::kMetres},
        {"Top-5 mean (m)", "/top5_m", Column::kMetres},
        {"R@1 ≤ 1 m", "/recall/top1_within_1m/rate", Column::kPercent},
        {"R@1 ≤ 2 m", "/recall/top1_within_2m/rate", Column::kPercent},
        {"R@5 ≤ 2 m", "/recall/top5_within_2m/rate", Column::kPercent},
        {"Zone accuracy", "/zone_accuracy", Column::kPercent}}},
      {"instructions",
       "Route instructions: rubric judge and simulated follower",
       {{"Scenarios", "/scenarios", Column::kInt},
        {"Judge avg", "/avg", Column::kMetres},
        {"Landmark", "/landmark", Column::kMetres},
        {"Safety", "/safety", Column::kMetres},
        {"Follower success", "/follower_success", Column::kPercent},
        {"SPL", "/spl", Column::kRatio},
        {"nDTW", "/ndtw", Column::kRatio}}},
  };
  return tables;
}

std::string Cell(const json& block, const Column& c) {
  const json::json_pointer ptr(c.pointer);
  if (!block.contains(ptr)) return "—";
  const json& v = block.at(ptr);
  if (!v.is_number()) return "—";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "—";
  switch (c.format) {
    case Column::kRatio:
      return StrFormat("%.3f", x);
    case Column::kPercent:
      return StrFormat("%.1f %%", 100.0 * x);
    case Column::kMetres:
      return StrFormat("%.2f", x);
    case Column::kInt:
      return StrFormat("%.0f", x);
  }
  return "—";
}

std::string Markdown(const json& doc) {
  std::string md = StrFormat(
      "# gist score: %s seed %llu (store %s)\n\nGIST's row is the bench's own "
      "grade of "
      "its answers; every row is graded by the same code "
      "(harness/src/tasks/grading.h). \"not submitted\": the submission does "
      "not answer the task.\n",
      doc["pack"]["preset"].get<std::string>().c_str(),
      static_cast<unsigned long long>(doc["pack"]["seed"].get<uint64_t>()),
      doc["pack"]["store_id"].get<std::string>().c_str());
  for (const TaskTable& t : Tables()) {
    bool any = false;
    for (const auto& row : doc["rows"])
      any = any || row["grade"].contains(t.task);
    if (!any) continue;
    md += StrFormat("\n## %s\n\n| System |", t.title);
    for (const Column& c : t.columns) md += StrFormat(" %s |", c.header);
    md += "\n| --- |";
    for (size_t i = 0; i < t.columns.size(); ++i) md += " ---: |";
    md += "\n";
    for (const auto& row : doc["rows"]) {
      md += "| " + row["name"].get<std::string>() + " |";
      if (!row["grade"].contains(t.task)) {
        md += " not submitted |";
        for (size_t i = 1; i < t.columns.size(); ++i) md += " |";
      } else {
        for (const Column& c : t.columns)
          md += " " + Cell(row["grade"][t.task], c) + " |";
      }
      md += "\n";
    }
  }
  return md;
}

int RunScore(const ScoreArgs& args, CliContext& ctx) {
  RemoveStagingOnInterrupt();
  auto fail = [&](const Error& e) { return ctx.Fail("score", e); };
  // Every folder the command reads, submissions too: --out may be none of
  // them, even with --force.
  io::OutputOptions options{
      .kind = "score", .inputs = {args.pack, args.truth}, .force = args.force};
  for (const std::string& dir : args.submissions) options.inputs.push_back(dir);
  if (!args.out.empty()) {
    if (auto s = io::ClaimOutputFolder(args.out, options); !s)
      return fail(s.error());
  }
  auto pack = tasks::ReadTaskPack(args.pack);
  if (!pack) return fail(pack.error());
  auto run = tasks::OpenBenchRun(args.truth);
  if (!run) return fail(run.error());
  auto truth = tasks::LoadTaskTruth(run->capture_dir, run->map_dir, run->route);
  if (!truth) return fail(truth.error());
  if (auto s = tasks::CheckPackMatches(*pack, *truth); !s)
    return fail(s.error());
  const fs::path metrics_file = run->map_dir / "metrics.json";
  auto metrics = ReadJsonFile(metrics_file.string());
  if (!metrics) return fail(metrics.error());
  if (!metrics->contains("tasks")) {
    return fail(
        FailedPrecondition(
            metrics_file.string() +
            ": no \"tasks\" (scored by an older gist); run gist bench again")
            .error());
  }
  json rows = json::array();
  rows.push_back({{"name", "GIST (bench)"},
                  {"source", metrics_file.string()},
                  {"grade", (*metrics)["tasks"]}});
  for (const std::string& dir : args.submissions) {
    auto sub = tasks::ReadSubmission(dir, pack->ids);
    if (!sub) return fail(sub.error());
    auto grade = tasks::GradeSubmission(*sub, *truth);
    if (!grade) return fail(grade.error());
    rows.push_back(
        {{"name", sub->name}, {"source", dir}, {"grade", std::move(*grade)}});
  }
  const json doc = {{"pack",
                     {{"dir", args.pack},
                      {"preset", pack->preset},
                      {"store_id", pack->store_id},
                      {"seed", truth->store.scene.seed}}},
                    {"truth", args.truth},
                    {"tasks_version", tasks::kTasksVersion},
                    {"rows", std::move(rows)}};
  const std::string md = Markdown(doc);
  if (!args.out.empty()) {
    auto stage = io::StagedDirectory::Create(args.out, options);
    if (!stage) return fail(stage.error());
    if (auto s = io::WriteFileAtomic(stage->path() / "score.json",
                                     doc.dump(1) + "\n");
        !s)
      return fail(s.error());
    if (auto s = io::WriteFileAtomic(stage->path() / "report.md", md); !s)
      return fail(s.error());
    if (auto s = stage->Commit(); !s) return fail(s.error());
  }
  std::fputs(args.json ? (doc.dump(1) + "\n").c_str() : md.c_str(), stdout);
  return 0;
}

}  // namespace

void AddScoreCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<ScoreArgs>();
  CLI::App* cmd = app.add_subcommand(
      "score",
      "Grade submissions to a task pack against the bench run it came from, "
      "beside GIST's row");
  cmd->add_option("pack", args->pack, "The task pack (gist tasks export)")
      ->required()
      ->check(NonEmptyPath());
  cmd->add_option(
         "--truth", args->truth, "The gist bench folder the pack came from")
      ->required()
      ->check(NonEmptyPath());
  cmd->add_option("--submission",
                  args->submissions,
                  "A submission folder (repeatable: one row each)")
      ->required()
      ->check(NonEmptyPath());
  cmd->add_flag("--json", args->json, "Print JSON instead of markdown tables");
  cmd->add_option(
         "--out", args->out, "Also write OUT/score.json and OUT/report.md")
      ->check(NonEmptyPath());
  cmd->add_flag("--force",
                args->force,
                "Replace an existing non-empty --out folder that gist did not "
                "write (never an input)");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunScore(*args, ctx); });
}

}  // namespace gist::harness
