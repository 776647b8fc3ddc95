#include "gist/metrics/zone_metrics.h"

#include <cmath>
#include <limits>
#include <unordered_map>

#include "gist/common/strings.h"

namespace gist::metrics {
namespace {

double Ratio(int64_t num, int64_t den) {
  return den == 0 ? std::numeric_limits<double>::quiet_NaN()
                  : static_cast<double>(num) / static_cast<double>(den);
}

double F1(double p, double r) {
  if (!std::isfinite(p) || !std::isfinite(r))
    return std::numeric_limits<double>::quiet_NaN();
  return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
}

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

Result<ZoneScore> ScoreZones(const semantic::ZoneMap& zones,
                             const map::OccupancyGrid& built,
                             const map::OccupancyGrid& truth_grid,
                             const cv::Mat& truth_zone_raster,
                             const std::vector<std::string>& truth_zone_ids,
                             const ZoneScoreOptions& options) {
  const cv::Mat& raster = truth_zone_raster;
  if (raster.channels() != 1 ||
      (raster.depth() != CV_8U && raster.depth() != CV_16U)) {
    return InvalidArgument(
        "truth zone raster: must be single-channel 8- or 16-bit");
  }
  if (raster.cols != truth_grid.width() || raster.rows != truth_grid.height()) {
    return InvalidArgument(
        StrFormat("truth zone raster is %dx%d but the truth grid is %dx%d",
                  raster.cols,
                  raster.rows,
                  truth_grid.width(),
                  truth_grid.height()));
  }
  if (zones.labels.cols != built.width() ||
      zones.labels.rows != built.height() ||
      (!zones.labels.empty() && zones.labels.type() != CV_16SC1)) {
    return InvalidArgument(
        StrFormat("zone labels are %dx%d but the built grid is %dx%d "
                  "(CV_16SC1 expected)",
                  zones.labels.cols,
                  zones.labels.rows,
                  built.width(),
                  built.height()));
  }
  const int num_truth = static_cast<int>(truth_zone_ids.size());
  const int num_pred = static_cast<int>(zones.zone_ids.size());

  // One id space: truth ids first, then predicted-only ids.
  ZoneScore out;
  out.options = options;
  out.resolution_m = truth_grid.resolution_m();
  std::unordered_map<std::string, int> id_index;
  std::vector<std::string> ids;
  auto intern = [&](const std::string& id) {
    auto [it, added] = id_index.emplace(id, static_cast<int>(ids.size()));
    if (added) ids.push_back(id);
    return it->second;
  };
  std::vector<int> truth_to_id, pred_to_id;
  for (const auto& id : truth_zone_ids) truth_to_id.push_back(intern(id));
  for (const auto& id : zones.zone_ids) pred_to_id.push_back(intern(id));
  const int n = static_cast<int>(ids.size());
  // confusion[truth][pred + 1]; column 0 = no prediction.
  std::vector<std::vector<int64_t>> m(static_cast<size_t>(n),
                                      std::vector<int64_t>(n + 1, 0));

  const bool has_built = built.width() > 0 && built.height() > 0;
  for (int r = 0; r < raster.rows; ++r) {
    for (int c = 0; c < raster.cols; ++c) {
      const int t = raster.depth() == CV_8U ? raster.at<uint8_t>(r, c)
                                            : raster.at<uint16_t>(r, c);
      if (t == 0) continue;
      if (t > num_truth) {
        return InvalidArgument(
            StrFormat("truth zone raster: cell (%d, %d) = %d but there are %d "
                      "truth zones",
                      c,
                      r,
                      t,
                      num_truth));
      }
      int p = -1;
      if (has_built) {
        const Eigen::Vector2i b = built.CellOf(truth_grid.CenterOf(c, r));
        if (built.Contains(b.x(), b.y()))
          p = zones.labels.at<int16_t>(b.y(), b.x());
      }
      if (p >= num_pred) p = -1;  // not a zone of the map: no prediction
      ++m[truth_to_id[t - 1]][p < 0 ? 0 : pred_to_id[p] + 1];
    }
  }

  std::vector<int64_t> truth_n(n, 0), pred_n(n, 0);
  for (int t = 0; t < n; ++t) {
    for (int p = 0; p <= n; ++p) {
      const int64_t v = m[t][p];
      out.truth_cells += v;
      truth_n[t] += v;
      if (p == 0) continue;
      out.scored_cells += v;
      pred_n[p - 1] += v;
      if (p - 1 == t) out.correct_cells += v;
      if (v > 0) out.confusion[ids[t]][ids[p - 1]] = v;
    }
    if (m[t][0] > 0) out.confusion[ids[t]][""] = m[t][0];
  }
  out.accuracy = Ratio(out.correct_cells, out.scored_cells);
  out.coverage = Ratio(out.scored_cells, out.truth_cells);

  double f1_sum = 0;
  int f1_count = 0;
  for (int z = 0; z < n; ++z) {
    ZoneClassScore s;
    s.id = ids[z];
    s.truth_cells = truth_n[z];
    s.predicted_cells = pred_n[z];
    s.true_positive = m[z][z + 1];
    s.precision = Ratio(s.true_positive, s.predicted_cells);
    s.recall = Ratio(s.true_positive, s.truth_cells);
    s.f1 = F1(s.precision, s.recall);
    if (s.truth_cells > 0) {
      // A zone never predicted has no precision; it still scores F1 0.
      f1_sum += std::isfinite(s.f1) ? s.f1 : 0.0;
      ++f1_count;
    }
    out.zones.push_back(std::move(s));
  }
  out.macro_f1 = f1_count > 0 ? f1_sum / f1_count
                              : std::numeric_limits<double>::quiet_NaN();

  FocusZoneScore& f = out.focus;
  f.id = options.focus_zone_id;
  if (auto it = id_index.find(f.id); it != id_index.end()) {
    const int z = it->second;
    f.truth_cells = truth_n[z];
    f.predicted_cells = pred_n[z];
    f.true_positive = m[z][z + 1];
    for (int p = 0; p <= n; ++p) {
      if (m[z][p] > 0) f.truth_predicted_as[p == 0 ? "" : ids[p - 1]] = m[z][p];
    }
    for (int t = 0; t < n; ++t) {
      if (m[t][z + 1] > 0) f.predicted_truth_is[ids[t]] = m[t][z + 1];
    }
  }
  f.truth_predicted_share = Ratio(f.true_positive, f.truth_cells);
  f.predicted_truth_share = Ratio(f.true_positive, f.predicted_cells);
  return out;
}

nlohmann::json ToJson(const ZoneScore& s) {
  auto name = [](const std::string& id) { return id.empty() ? "none" : id; };
  nlohmann::json per_zone = nlohmann::json::array();
  for (const ZoneClassScore& z : s.zones) {
    per_zone.push_back({{"id", z.id},
                        {"truth_cells", z.truth_cells},
                        {"predicted_cells", z.predicted_cells},
                        {"true_positive", z.true_positive},
                        {"precision", Number(z.precision)},
                        {"recall", Number(z.recall)},
                        {"f1", Number(z.f1)}});
  }
  nlohmann::json confusion = nlohmann::json::object();
  for (const auto& [truth, row] : s.confusion) {
    nlohmann::json r = nlohmann::json::object();
    for (const auto& [pred, cells] : row) r[name(pred)] = cells;
    confusion[truth] = std::move(r);
  }
  nlohmann::json as = nlohmann::json::object(), is = nlohmann::json::object();
  for (const auto& [id, cells] : s.focus.truth_predicted_as)
    as[name(id)] = cells;
  for (const auto& [id, cells] : s.focus.predicted_truth_is)
    is[name(id)] = cells;
  return {{"resolution_m", s.resolution_m},
          {"truth_cells", s.truth_cells},
          {"scored_cells", s.scored_cells},
          {"correct_cells", s.correct_cells},
          {"accuracy", Number(s.accuracy)},
          {"coverage", Number(s.coverage)},
          {"macro_f1", Number(s.macro_f1)},
          {"zones", std::move(per_zone)},
          {"focus",
           {{"id", s.focus.id},
            {"truth_cells", s.focus.truth_cells},
            {"predicted_cells", s.focus.predicted_cells},
            {"true_positive", s.focus.true_positive},
            {"truth_predicted_share", Number(s.focus.truth_predicted_share)},
            {"predicted_truth_share", Number(s.focus.predicted_truth_share)},
            {"truth_predicted_as", std::move(as)},
            {"predicted_truth_is", std::move(is)}}},
          {"confusion", std::move(confusion)}};
}

}  // namespace gist::metrics
