// `gist bench --seeds 1,2,3`: the headline over several stores and walks.
// Each seed's bench is a complete bench output in OUT/seed-N (one stage cache
// shared by all); OUT/results.json holds, per headline figure, the mean over
// the seeds, the sample standard deviation, a 95 % Student-t interval
// (mean ± t(0.975, n − 1) · s / √n; null for one seed) and the per-seed
// values; OUT/report.md and OUT/tables/seeds.csv show the same table.
//
//   GIST_ASSIGN_OR_RETURN(std::vector<uint64_t> seeds, ParseSeedList("1,2,3"));
//   json summary = SummariseSeeds("paper-grocery", runs);
//   reports::ReportTable t = SeedsTable(summary);
//
// A seed whose store cannot fill a figure (null there) is left out of that
// figure's mean, and its n says how many seeds it rests on.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/reports/bench_report.h"

namespace gist::harness::bench {

inline constexpr int kSeedsFormatVersion = 1;

// "1,2,3" or "1-5" (inclusive), or a mix: "1-3,7". Errors: empty, not whole
// numbers, a descending range, a seed given twice, more than 100 seeds.
Result<std::vector<uint64_t>> ParseSeedList(const std::string& text);

// t(0.975, dof) of Student's t distribution, dof ≥ 1 (tabled to 30, then
// the normal's 1.96 as the limit; 1.960 at dof = ∞).
double StudentT975(int dof);

struct SeedRun {
  uint64_t seed = 0;
  std::string dir;  // the seed's bench folder, relative to OUT
  nlohmann::json results;
};

nlohmann::json SummariseSeeds(const std::string& preset,
                              const std::vector<SeedRun>& runs);

// The headline table: figure, mean [95 % interval], sd, n, one column per
// seed.
reports::ReportTable SeedsTable(const nlohmann::json& summary);

std::string SeedsReportMarkdown(const nlohmann::json& summary,
                                const reports::ReportTable& table);

}  // namespace gist::harness::bench
