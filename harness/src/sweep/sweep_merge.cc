#include "sweep/sweep_merge.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "bench/bench_results.h"
#include "gist/common/strings.h"

namespace gist::harness::sweep {
namespace {

using nlohmann::json;

constexpr size_t kMaxSeries = 6;

// The bench report's headline figures (reports/bench_report.cc), shown for
// every parameter in summary.md when the results have them.
const char* const kHeadline[] = {"scenarios.within_tolerance",
                                 "occupancy.iou_occupied",
                                 "topology.gt_aisle_coverage",
                                 "reach.virtual_median_m",
                                 "semantic_map.sku_recall",
                                 "semantic_map.position_error_median_m",
                                 "zones.pixel_accuracy",
                                 "search.success_rate",
                                 "keyframes.keyframes",
                                 "keyframes.mosaics"};
constexpr size_t kSummaryMetrics = 12;

std::string Number(double v) { return StrFormat("%.10g", v); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// File-name-safe text: [A-Za-z0-9._-], anything else as '_'.
std::string Safe(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
    out += ok ? c : '_';
  }
  return out;
}

struct Stats {
  double mean = 0, low = 0, high = 0;
  int n = 0;
};

Stats Of(const std::vector<double>& v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.low = *std::min_element(v.begin(), v.end());
  s.high = *std::max_element(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  return s;
}

// A parameter's values in plot order: numbers ascending, else as first seen
// in the plan (categories).
struct Axis {
  std::vector<json> values;
  bool numeric = true;
  size_t IndexOf(const json& v) const {
    for (size_t i = 0; i < values.size(); ++i)
      if (values[i] == v) return i;
    return values.size();
  }
};

Axis AxisOf(const MergedSweep& m, size_t p) {
  Axis a;
  for (const auto& row : m.rows) {
    if (a.IndexOf(row.values[p]) == a.values.size())
      a.values.push_back(row.values[p]);
    if (!row.values[p].is_number()) a.numeric = false;
  }
  if (a.numeric) {
    std::sort(
        a.values.begin(), a.values.end(), [](const json& x, const json& y) {
          return x.get<double>() < y.get<double>();
        });
  }
  return a;
}

size_t MetricIndex(const MergedSweep& m, const std::string& metric) {
  return static_cast<size_t>(
      std::lower_bound(m.metrics.begin(), m.metrics.end(), metric) -
      m.metrics.begin());
}

}  // namespace

bool IsMetricSection(const std::string& key) {
  static const std::set<std::string> kNot = {"format_version",
                                             "preset",
                                             "seed",
                                             "config",
                                             "provenance",
                                             "timings_s",
                                             "run",
                                             "pending"};
  return !kNot.contains(key);
}

bool IsWallClock(const std::string& key) {
  const size_t dot = key.rfind('.');
  const std::string leaf = dot == std::string::npos ? key : key.substr(dot + 1);
  return leaf.ends_with("_ms");
}

Result<MergedSweep> MergeSweep(const SweepPlan& plan,
                               const std::map<int, json>& results) {
  MergedSweep m;
  m.name = plan.spec.name;
  m.description = plan.spec.description;
  m.series = plan.spec.series;
  m.parameters = plan.parameters;
  m.jobs = plan.jobs.size();
  std::vector<std::map<std::string, double>> leaves;
  std::set<std::string> metrics;
  for (const SweepJob& job : plan.jobs) {
    auto it = results.find(job.id);
    if (it == results.end()) {
      m.missing.push_back(job.id);
      continue;
    }
    const json& r = it->second;
    const std::string where = "jobs/" + JobFolderName(job.id) + "/results.json";
    if (!r.is_object() || r.value("preset", "") != job.preset ||
        !r.contains("seed") || !r["seed"].is_number_unsigned() ||
        r["seed"].get<uint64_t>() != job.seed)
      return InvalidArgument(where + ": preset or seed is not the job's (" +
                             job.preset + ", seed " + std::to_string(job.seed) +
                             ")");
    std::map<std::string, double> values;
    for (auto s = r.begin(); s != r.end(); ++s) {
      if (!IsMetricSection(s.key())) continue;
      json section = {{s.key(), s.value()}};
      for (const auto& [k, v] : bench::NumericLeaves(section)) {
        if (IsWallClock(k)) continue;
        values[k] = v;
        metrics.insert(k);
      }
    }
    MergedSweep::Row row;
    row.job = job.id;
    row.preset = job.preset;
    row.seed = job.seed;
    row.values = job.values;
    m.rows.push_back(std::move(row));
    leaves.push_back(std::move(values));
  }
  m.metrics.assign(metrics.begin(), metrics.end());
  for (size_t i = 0; i < m.rows.size(); ++i) {
    for (const std::string& k : m.metrics) {
      auto it = leaves[i].find(k);
      m.rows[i].metrics.push_back(it == leaves[i].end()
                                      ? std::nullopt
                                      : std::optional<double>(it->second));
    }
  }
  // Moved: two jobs of one preset and seed disagree.
  for (size_t k = 0; k < m.metrics.size(); ++k) {
    if (m.metrics[k].find('[') != std::string::npos) continue;
    std::map<std::pair<std::string, uint64_t>, std::set<double>> seen;
    bool moved = false;
    for (const auto& row : m.rows) {
      if (!row.metrics[k]) continue;
      auto& s = seen[{row.preset, row.seed}];
      s.insert(*row.metrics[k]);
      if (s.size() > 1) {
        moved = true;
        break;
      }
    }
    if (moved) m.moved.push_back(m.metrics[k]);
  }
  return m;
}

std::string MergedCsv(const MergedSweep& m) {
  std::string out = "job,preset,seed";
  // Appended piecewise: GCC 12's -Wrestrict misfires on "," + string.
  for (const auto& p : m.parameters) out.append(",").append(CsvField(p));
  for (const auto& k : m.metrics) out.append(",").append(CsvField(k));
  out += "\n";
  for (const auto& row : m.rows) {
    out.append(std::to_string(row.job))
        .append(",")
        .append(CsvField(row.preset))
        .append(",")
        .append(std::to_string(row.seed));
    for (const auto& v : row.values)
      out.append(",").append(CsvField(ValueText(v)));
    for (const auto& v : row.metrics)
      out.append(",").append(v ? Number(*v) : std::string());
    out += "\n";
  }
  return out;
}

std::vector<SweepFigure> SweepFigures(const MergedSweep& m) {
  std::vector<SweepFigure> out;
  std::set<std::string> presets;
  std::set<uint64_t> seeds;
  for (const auto& row : m.rows) {
    presets.insert(row.preset);
    seeds.insert(row.seed);
  }
  for (size_t p = 0; p < m.parameters.size(); ++p) {
    const Axis axis = AxisOf(m, p);
    // Series keys: preset + the other parameters' values.
    auto full_key = [&](const MergedSweep::Row& row) {
      std::string key = presets.size() > 1 ? row.preset : "";
      for (size_t q = 0; q < m.parameters.size(); ++q) {
        if (q == p) continue;
        if (!key.empty()) key += ", ";
        // The key's last part: "turn_threshold_deg=30" fits a legend.
        const std::string& name = m.parameters[q];
        key.append(name.substr(name.rfind('.') + 1))
            .append("=")
            .append(ValueText(row.values[q]));
      }
      return key;
    };
    std::set<std::string> keys;
    for (const auto& row : m.rows) keys.insert(full_key(row));
    const bool collapse = keys.size() > kMaxSeries;
    // Collapsed, the lines are the presets and the spec's series parameter
    // (unless it is this figure's x axis).
    const auto kept = std::ranges::find(m.parameters, m.series);
    const size_t kept_index = static_cast<size_t>(kept - m.parameters.begin());
    const bool split = kept != m.parameters.end() && kept_index != p;
    auto series_key = [&](const MergedSweep::Row& row) {
      if (!collapse) return full_key(row);
      std::string key = presets.size() > 1 || !split ? row.preset : "";
      if (split) {
        if (!key.empty()) key += ", ";
        key.append(m.series.substr(m.series.rfind('.') + 1))
            .append("=")
            .append(ValueText(row.values[kept_index]));
      }
      return key;
    };
    for (const std::string& metric : m.moved) {
      const size_t k = MetricIndex(m, metric);
      // series key → x index → values
      std::map<std::string, std::map<size_t, std::vector<double>>> groups;
      for (const auto& row : m.rows) {
        if (!row.metrics[k]) continue;
        groups[series_key(row)][axis.IndexOf(row.values[p])].push_back(
            *row.metrics[k]);
      }
      SweepFigure f;
      f.metric = metric;
      f.parameter = m.parameters[p];
      f.file = Safe(metric) + "--" + Safe(m.parameters[p]) + ".png";
      f.axes.title = metric;
      f.axes.subtitle =
          StrFormat("%s: mean over %zu seed%s, bar min-max%s",
                    m.name.c_str(),
                    seeds.size(),
                    seeds.size() == 1 ? "" : "s",
                    collapse ? " (over the other parameters too)" : "");
      f.axes.x_label = m.parameters[p];
      f.axes.y_label = metric.substr(metric.rfind('.') + 1);
      if (!axis.numeric)
        for (const auto& v : axis.values)
          f.axes.x_categories.push_back(ValueText(v));
      for (const auto& [key, points] : groups) {
        reports::PlotSeries s;
        s.label = key.empty() ? *presets.begin() : key;
        for (const auto& [xi, values] : points) {
          const Stats st = Of(values);
          s.x.push_back(axis.numeric ? axis.values[xi].get<double>()
                                     : static_cast<double>(xi));
          s.mean.push_back(st.mean);
          s.low.push_back(st.low);
          s.high.push_back(st.high);
        }
        f.series.push_back(std::move(s));
      }
      out.push_back(std::move(f));
    }
  }
  return out;
}

std::string SweepSummaryMarkdown(const MergedSweep& m,
                                 const std::vector<SweepFigure>& figures) {
  std::set<std::string> presets;
  std::set<uint64_t> seeds;
  for (const auto& row : m.rows) {
    presets.insert(row.preset);
    seeds.insert(row.seed);
  }
  std::string out = "# Sweep " + m.name + "\n\n";
  if (!m.description.empty()) out += m.description + "\n\n";
  out += StrFormat("%zu of %zu jobs have results", m.rows.size(), m.jobs);
  if (!m.missing.empty()) {
    out += "; missing: jobs";
    for (size_t i = 0; i < m.missing.size(); ++i)
      out += (i ? ", " : " ") + std::to_string(m.missing[i]);
  }
  out += ".\nPresets:";
  for (const auto& p : presets) out.append(" ").append(p);
  out += "; seeds:";
  for (uint64_t s : seeds) out.append(" ").append(std::to_string(s));
  out += StrFormat(
      ".\n%zu metrics in `results.csv`, %zu of them moved by the swept "
      "parameters (differ between jobs of one preset and seed).\n",
      m.metrics.size(),
      m.moved.size());
  for (size_t p = 0; p < m.parameters.size(); ++p) {
    const Axis axis = AxisOf(m, p);
    out.append("\n## ").append(m.parameters[p]).append("\n\n");
    // The headline figures: mean (min–max) per value.
    {
      std::string table = "| headline |";
      for (const auto& v : axis.values)
        table.append(" ").append(ValueText(v)).append(" |");
      table += "\n|---|";
      for (size_t i = 0; i < axis.values.size(); ++i) table += "---:|";
      table += "\n";
      int rows = 0;
      for (const char* metric : kHeadline) {
        const size_t k = MetricIndex(m, metric);
        if (k == m.metrics.size() || m.metrics[k] != metric) continue;
        std::vector<std::vector<double>> by_value(axis.values.size());
        for (const auto& row : m.rows)
          if (row.metrics[k])
            by_value[axis.IndexOf(row.values[p])].push_back(*row.metrics[k]);
        table.append("| `").append(metric).append("` |");
        for (const auto& v : by_value) {
          const Stats st = Of(v);
          table.append(" ")
              .append(
                  st.n == 0 ? std::string("—")
                  : st.low == st.high
                      ? StrFormat("%.4g", st.mean)
                      : StrFormat("%.4g (%.4g–%.4g)", st.mean, st.low, st.high))
              .append(" |");
        }
        table += "\n";
        ++rows;
      }
      if (rows > 0)
        out.append(
               "Headline figures: mean (min–max) over seeds and the "
               "other parameters.\n\n")
            .append(table)
            .append("\n");
    }
    // Mean per value over every other parameter and seed; metrics ranked by
    // the effect against the spread between runs of one value (seeds and
    // the other parameters): d = (max − min mean) / pooled within-value sd.
    // An effect is within noise when the two extreme means are less than
    // 2 standard errors of their difference apart (about a 95 % two-sample
    // test), or when there is no spread to measure it against (one run per
    // value): those rank below every effect that clears the noise, a tiny
    // noisy count no longer tops the list by its relative range.
    struct Line {
      std::string metric;
      std::vector<std::optional<double>> means;
      double range = 0, relative = 0, d = 0;
      bool measured = false, within_noise = true;
    };
    std::vector<Line> lines;
    for (const std::string& metric : m.moved) {
      const size_t k = MetricIndex(m, metric);
      std::vector<std::vector<double>> by_value(axis.values.size());
      for (const auto& row : m.rows)
        if (row.metrics[k])
          by_value[axis.IndexOf(row.values[p])].push_back(*row.metrics[k]);
      Line line{metric, {}};
      double lo = INFINITY, hi = -INFINITY, scale = 0, ss = 0;
      int dof = 0, n_lo = 0, n_hi = 0;
      for (const auto& v : by_value) {
        if (v.empty()) {
          line.means.push_back(std::nullopt);
          continue;
        }
        const double mean = Of(v).mean;
        line.means.push_back(mean);
        for (double x : v) ss += (x - mean) * (x - mean);
        dof += static_cast<int>(v.size()) - 1;
        if (mean < lo) {
          lo = mean;
          n_lo = static_cast<int>(v.size());
        }
        if (mean > hi) {
          hi = mean;
          n_hi = static_cast<int>(v.size());
        }
        scale = std::max(scale, std::abs(mean));
      }
      if (!(hi > lo)) continue;
      line.range = hi - lo;
      line.relative = line.range / std::max(scale, 1e-12);
      if (dof > 0) {
        const double sd = std::sqrt(ss / dof);
        line.measured = true;
        if (sd > 0) {
          line.d = line.range / sd;
          line.within_noise =
              line.range < 2.0 * sd * std::sqrt(1.0 / n_lo + 1.0 / n_hi);
        } else {
          line.d = INFINITY;  // every run of a value agrees
          line.within_noise = false;
        }
      }
      lines.push_back(std::move(line));
    }
    std::stable_sort(
        lines.begin(), lines.end(), [](const Line& a, const Line& b) {
          if (a.within_noise != b.within_noise) return !a.within_noise;
          if (a.d != b.d) return a.d > b.d;
          return a.relative > b.relative;
        });
    size_t shown = 0;
    std::string table = "| metric |";
    for (const auto& v : axis.values)
      table.append(" ").append(ValueText(v)).append(" |");
    table += " effect d | relative range | |\n|---|";
    for (size_t i = 0; i < axis.values.size(); ++i) table += "---:|";
    table += "---:|---:|---|\n";
    for (const Line& line : lines) {
      if (shown == kSummaryMetrics) break;
      ++shown;
      table.append("| `").append(line.metric).append("` |");
      for (const auto& mean : line.means)
        table.append(" ")
            .append(mean ? StrFormat("%.4g", *mean) : std::string("—"))
            .append(" |");
      table += StrFormat(
          " %s | %.1f %% | %s |\n",
          !line.measured       ? "—"
          : std::isinf(line.d) ? "∞"
                               : StrFormat("%.2f", line.d).c_str(),
          100.0 * line.relative,
          !line.measured      ? "no spread to test against (one run per value)"
          : line.within_noise ? "within noise"
                              : "");
    }
    if (shown == 0) {
      out += "No metric's mean changes with this parameter.\n";
    } else {
      out += StrFormat(
          "The %zu metrics whose mean (over seeds and the other parameters) "
          "changes most with it against the spread between runs: effect d = "
          "(max − min mean) / pooled sd within a value; \"within noise\": "
          "the extreme means lie less than 2 standard errors apart. Ranked "
          "by d, effects that clear the noise first; relative range = (max "
          "− min) / max |mean|.\n\n",
          shown);
      out += table;
    }
    std::set<std::string> listed;
    for (const Line& line : lines)
      if (listed.size() < kSummaryMetrics) listed.insert(line.metric);
    std::string links;
    for (const auto& f : figures)
      if (f.parameter == m.parameters[p] && listed.contains(f.metric))
        links += (links.empty() ? "" : ", ") +
                 ("[" + f.metric + "](plots/" + f.file + ")");
    if (!links.empty())
      out.append("\nFigures: ")
          .append(links)
          .append("; every moved metric in `plots/`.\n");
  }
  return out;
}

}  // namespace gist::harness::sweep
