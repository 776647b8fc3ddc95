#include "bench/bench_seeds.h"

#include <cmath>
#include <set>

#include "gist/common/strings.h"

namespace gist::harness::bench {
namespace {

using nlohmann::json;

enum class SeedFormat { kNumber, kPercent, kMetres, kCount };

struct SeedFigure {
  const char* key;  // results.json path
  const char* label;
  SeedFormat format;
};

// The bench report's headline figures and the ones each later section
// leads with (reports/src/bench_report.cc), in report order.
constexpr SeedFigure kSeedFigures[] = {
    {"occupancy.iou_occupied", "Occupancy IoU (occupied)", SeedFormat::kNumber},
    {"occupancy.iou_occupied_aligned",
     "Occupancy IoU, map frame aligned to the truth",
     SeedFormat::kNumber},
    {"topology.gt_aisle_coverage",
     "Ground-truth aisle coverage",
     SeedFormat::kPercent},
    {"topology.edges_through_obstacles",
     "Graph edges through obstacles",
     SeedFormat::kCount},
    {"trajectory.ate_odometry_m",
     "Trajectory ATE, odometry (m)",
     SeedFormat::kMetres},
    {"trajectory.ate_refined_m",
     "Trajectory ATE, refined (m)",
     SeedFormat::kMetres},
    {"scenarios.routed", "Scenarios routed", SeedFormat::kCount},
    {"scenarios.within_tolerance",
     "Scenarios within tolerance",
     SeedFormat::kCount},
    {"reach.virtual_median_m",
     "Reach, median, virtual nodes (m)",
     SeedFormat::kMetres},
    {"semantic_map.sku_recall",
     "SKU recall of the product map",
     SeedFormat::kPercent},
    {"semantic_map.position_error_median_m",
     "Product position error, median (m)",
     SeedFormat::kMetres},
    {"zones.pixel_accuracy", "Zone pixel accuracy", SeedFormat::kPercent},
    {"zones.macro_f1", "Zone macro-F1", SeedFormat::kNumber},
    {"search.success_rate", "Search success (strict)", SeedFormat::kPercent},
    {"search.lenient.success_rate",
     "Search success (lenient)",
     SeedFormat::kPercent},
    {"localization.headline.recall.top1_within_1m.rate",
     "Localization R@1 within 1 m (second walk)",
     SeedFormat::kPercent},
    {"localization.headline.recall.top5_within_2m.rate",
     "Localization R@5 within 2 m (second walk)",
     SeedFormat::kPercent},
    {"localization.headline.top1_m",
     "Localization top-1 error, mean (m) (second walk)",
     SeedFormat::kMetres},
    {"instructions.gist.avg", "Judge average, GIST", SeedFormat::kNumber},
    {"instructions.navcomposer.avg",
     "Judge average, NavComposer",
     SeedFormat::kNumber},
    {"instructions.naive.avg", "Judge average, Naive", SeedFormat::kNumber},
    {"instructions.gist.follower_success",
     "Follower success (sighted), GIST",
     SeedFormat::kPercent},
    {"instructions.navcomposer.follower_success",
     "Follower success (sighted), NavComposer",
     SeedFormat::kPercent},
    {"instructions.naive.follower_success",
     "Follower success (sighted), Naive",
     SeedFormat::kPercent},
    {"keyframes.keyframes", "Keyframes", SeedFormat::kCount},
};

const json* FigureAt(const json& j, const std::string& dotted) {
  const json* cur = &j;
  size_t start = 0;
  while (start <= dotted.size()) {
    const size_t dot = dotted.find('.', start);
    const std::string part = dotted.substr(
        start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!cur->is_object() || !cur->contains(part)) return nullptr;
    cur = &(*cur)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return cur;
}

std::string ShowFigure(const json& v, SeedFormat f) {
  if (!v.is_number()) return "—";
  const double x = v.get<double>();
  switch (f) {
    case SeedFormat::kPercent:
      return StrFormat("%.1f %%", 100.0 * x);
    case SeedFormat::kMetres:
      return StrFormat("%.2f", x);
    case SeedFormat::kCount:
      return std::abs(x - std::round(x)) < 1e-9 ? StrFormat("%.0f", x)
                                                : StrFormat("%.1f", x);
    case SeedFormat::kNumber:
      break;
  }
  return StrFormat("%.3f", x);
}

}  // namespace

Result<std::vector<uint64_t>> ParseSeedList(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return InvalidArgument("--seeds " + text + ": " + why);
  };
  auto number = [](const std::string& s) -> std::optional<uint64_t> {
    if (s.empty() || s.size() > 19 ||
        s.find_first_not_of("0123456789") != std::string::npos)
      return std::nullopt;
    return std::stoull(s);
  };
  std::vector<uint64_t> seeds;
  std::set<uint64_t> seen;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(
        start, comma == std::string::npos ? std::string::npos : comma - start);
    const size_t dash = item.find('-');
    const auto lo = number(item.substr(0, dash));
    const auto hi =
        dash == std::string::npos ? lo : number(item.substr(dash + 1));
    if (!lo || !hi)
      return bad("'" + item +
                 "' is not a seed or a range of seeds (e.g. 1,2,3 or 1-5)");
    if (*hi < *lo) return bad("'" + item + "': the range runs backwards");
    if (*hi - *lo >= 100) return bad("more than 100 seeds");
    for (uint64_t s = *lo; s <= *hi; ++s) {
      if (!seen.insert(s).second)
        return bad(StrFormat("seed %llu is given twice",
                             static_cast<unsigned long long>(s)));
      seeds.push_back(s);
    }
    if (seeds.size() > 100) return bad("more than 100 seeds");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return seeds;
}

double StudentT975(int dof) {
  // Two-sided 95 % quantiles (e.g. NIST/SEMATECH e-Handbook, Table 1.4.2.7).
  static constexpr double kT[] = {
      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return std::nan("");
  if (dof <= 30) return kT[dof - 1];
  return dof <= 60 ? 2.000 : (dof <= 120 ? 1.980 : 1.960);
}

json SummariseSeeds(const std::string& preset,
                    const std::vector<SeedRun>& runs) {
  json seeds = json::array(), dirs = json::array();
  for (const SeedRun& r : runs) {
    seeds.push_back(r.seed);
    dirs.push_back({{"seed", r.seed}, {"dir", r.dir}});
  }
  json headline = json::array();
  for (const SeedFigure& f : kSeedFigures) {
    json values = json::array();
    std::vector<double> xs;
    for (const SeedRun& r : runs) {
      const json* v = FigureAt(r.results, f.key);
      if (v != nullptr && v->is_number() && !v->is_boolean()) {
        values.push_back(*v);
        xs.push_back(v->get<double>());
      } else {
        values.push_back(nullptr);
      }
    }
    json row = {{"key", f.key},
                {"label", f.label},
                {"n", xs.size()},
                {"values", values},
                {"mean", nullptr},
                {"sd", nullptr},
                {"ci95", nullptr}};
    if (!xs.empty()) {
      double mean = 0.0;
      for (double x : xs) mean += x;
      mean /= static_cast<double>(xs.size());
      row["mean"] = mean;
      if (xs.size() >= 2) {
        double ss = 0.0;
        for (double x : xs) ss += (x - mean) * (x - mean);
        const double sd = std::sqrt(ss / static_cast<double>(xs.size() - 1));
        const double half = StudentT975(static_cast<int>(xs.size()) - 1) * sd /
                            std::sqrt(static_cast<double>(xs.size()));
        row["sd"] = sd;
        row["ci95"] = {mean - half, mean + half};
      }
    }
    headline.push_back(std::move(row));
  }
  return {{"format_version", kSeedsFormatVersion},
          {"kind", "seeds"},
          {"preset", preset},
          {"seeds", seeds},
          {"runs", dirs},
          {"interval",
           "mean over seeds ± t(0.975, n − 1) · s / √n (Student's t, s the "
           "sample standard deviation of the per-seed values); null for "
           "fewer than 2 seeds with a value"},
          {"headline", headline}};
}

reports::ReportTable SeedsTable(const json& summary) {
  reports::ReportTable t;
  t.id = "seeds";
  t.title = "Headline over seeds";
  t.note =
      "Mean over the seeds with a 95 % Student-t interval (mean ± t · s / "
      "√n); n is the number of seeds that have the figure. Each seed is a "
      "full bench of its own store and walk (seed-N/), whose report has "
      "every table";
  t.columns = {"Figure", "Mean [95 % interval]", "SD", "n"};
  for (const json& s : summary.value("seeds", json::array()))
    t.columns.push_back("Seed " + std::to_string(s.get<uint64_t>()));
  for (const json& row : summary.value("headline", json::array())) {
    SeedFormat format = SeedFormat::kNumber;
    for (const SeedFigure& f : kSeedFigures)
      if (row.value("key", "") == f.key) format = f.format;
    std::string mean = ShowFigure(row["mean"], format);
    if (row["ci95"].is_array())
      mean += " [" + ShowFigure(row["ci95"][0], format) + ", " +
              ShowFigure(row["ci95"][1], format) + "]";
    std::vector<std::string> cells = {row.value("label", ""),
                                      mean,
                                      ShowFigure(row["sd"], format),
                                      std::to_string(row.value("n", 0))};
    for (const json& v : row["values"]) cells.push_back(ShowFigure(v, format));
    t.rows.push_back(std::move(cells));
  }
  return t;
}

std::string SeedsReportMarkdown(const json& summary,
                                const reports::ReportTable& table) {
  std::string seeds;
  for (const json& s : summary.value("seeds", json::array())) {
    if (!seeds.empty()) seeds += ", ";
    seeds += std::to_string(s.get<uint64_t>());
  }
  std::string o = "# " + summary.value("preset", std::string()) + ", seeds " +
                  seeds + "\n\n";
  o += "### " + table.title + "\n\n" + reports::TableMarkdown(table) + "\n" +
       table.note + " (`tables/seeds.csv`; every value in `results.json`).\n";
  o += "\nPer seed: ";
  bool first = true;
  for (const json& run : summary.value("runs", json::array())) {
    o += (first ? "" : ", ") +
         StrFormat("[seed %llu](",
                   static_cast<unsigned long long>(run.value("seed", 0ull))) +
         run.value("dir", std::string()) + "/report.md)";
    first = false;
  }
  return o + ".\n";
}

}  // namespace gist::harness::bench
