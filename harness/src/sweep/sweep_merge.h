// `gist sweep merge`: the jobs' results.json files as one table, a figure per
// (metric, swept parameter) and a short markdown summary. Deterministic: the
// same results give byte-identical outputs (rows in job order, columns in key
// order, numbers printed with %.10g), whatever ran the jobs.
//
//   GIST_ASSIGN_OR_RETURN(MergedSweep m, MergeSweep(plan, results_by_job));
//   WriteFileAtomic(dir / "results.csv", MergedCsv(m));
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/reports/sweep_figure.h"
#include "sweep/sweep_plan.h"

namespace gist::harness::sweep {

// The results.json sections that are not metrics: the configuration, where
// and how the run went (timings differ between equal runs).
bool IsMetricSection(const std::string& key);

// A latency measured on the wall clock (a leaf named *_ms, e.g.
// search.query_p99_ms): differs between equal runs, so not merged.
bool IsWallClock(const std::string& dotted_key);

struct MergedSweep {
  std::string name, description;
  std::string series;  // SweepSpec::series
  std::vector<std::string> parameters;
  // Every numeric leaf of the metric sections found in any job, in key
  // order ("semantic_map.recall_by_level[0].recall").
  std::vector<std::string> metrics;
  struct Row {
    int job = 0;
    std::string preset;
    uint64_t seed = 1;
    std::vector<nlohmann::json> values;          // per parameter
    std::vector<std::optional<double>> metrics;  // per metric; null: empty
  };
  std::vector<Row> rows;     // jobs with a results.json, by id
  std::vector<int> missing;  // jobs without one
  size_t jobs = 0;           // in the plan
  // Metrics outside arrays that differ between two jobs of one preset and
  // seed: the ones the swept parameters move (plotted and summarised).
  std::vector<std::string> moved;
};

// `results` maps a job id to its results.json; jobs without an entry are
// missing. A results.json whose preset or seed is not its job's is an error.
Result<MergedSweep> MergeSweep(const SweepPlan& plan,
                               const std::map<int, nlohmann::json>& results);

// job, preset, seed, each parameter, each metric.
std::string MergedCsv(const MergedSweep& m);

struct SweepFigure {
  std::string
      file;  // "semantic_map.sku_recall--topology.turn_threshold_deg.png"
  std::string metric, parameter;
  reports::PlotAxes axes;
  std::vector<reports::PlotSeries> series;
};

// One figure per (moved metric, parameter): x the parameter's values, a
// series per preset and combination of the other parameters (when there are
// at most 6; else per preset, the spread then covering the other parameters
// too), mean and min–max over the rest (the seeds).
std::vector<SweepFigure> SweepFigures(const MergedSweep& m);

// summary.md: what ran, what is missing, per parameter the metrics it moves
// most (mean per value), the figures.
std::string SweepSummaryMarkdown(const MergedSweep& m,
                                 const std::vector<SweepFigure>& figures);

}  // namespace gist::harness::sweep
