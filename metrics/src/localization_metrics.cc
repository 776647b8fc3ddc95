#include "gist/metrics/localization_metrics.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double HeadingErrorDeg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * std::numbers::pi);
  if (d > std::numbers::pi) d = 2 * std::numbers::pi - d;
  return d * 180.0 / std::numbers::pi;
}

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

std::string Trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

}  // namespace

Result<TruePoses> ReadTruePoses(const std::filesystem::path& capture_dir) {
  const std::filesystem::path path = capture_dir / "ground_truth" / "poses.csv";
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, uint64_t{1} << 30, "a pose table"));
  std::istringstream in(text);
  TruePoses out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 || Trim(line).empty()) continue;  // header
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      try {
        size_t used = 0;
        const std::string t = Trim(cell);
        v.push_back(std::stod(t, &used));
        if (used != t.size()) throw std::invalid_argument(t);
      } catch (const std::exception&) {
        return ParseError(StrFormat("%s:%d: not a number: \"%s\"",
                                    path.string().c_str(),
                                    line_no,
                                    Trim(cell).c_str()));
      }
    }
    if (v.size() != 9) {
      return ParseError(StrFormat("%s:%d: %zu columns, expected 9",
                                  path.string().c_str(),
                                  line_no,
                                  v.size()));
    }
    Eigen::Quaterniond q(v[8], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      return ParseError(StrFormat(
          "%s:%d: quaternion not normalised", path.string().c_str(), line_no));
    }
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q.normalized().toRotationMatrix();
    t.translation() = Eigen::Vector3d(v[2], v[3], v[4]);
    out.poses.push_back(localize::CameraPose2d(t));
    out.world_T_camera.push_back(t);
    out.timestamps_s.push_back(v[0]);
  }
  if (out.poses.empty()) return ParseError(path.string() + ": no poses");
  return out;
}

std::vector<int> ShelfFacingFrames(const scenes::Scene& scene,
                                   const std::vector<localize::Pose2d>& truth,
                                   const LocalizationScoreOptions& options) {
  struct Face {
    Eigen::Vector2d a, b, n;
  };
  std::set<std::pair<std::string, int>> stocked;
  for (const auto& p : scene.placements) stocked.insert({p.fixture_id, p.face});
  std::vector<Face> faces;
  for (const auto& f : scene.fixtures) {
    for (size_t i = 0; i < f.faces.size(); ++i) {
      if (!stocked.count({f.id, static_cast<int>(i)})) continue;
      faces.push_back(
          {f.faces[i].a, f.faces[i].b, f.faces[i].normal.normalized()});
    }
  }
  const double cos_max =
      std::cos(options.shelf_max_angle_deg * std::numbers::pi / 180);
  std::vector<int> out;
  for (size_t i = 0; i < truth.size(); ++i) {
    const Eigen::Vector2d o = truth[i].p_m;
    const Eigen::Vector2d d(std::cos(truth[i].heading_rad),
                            std::sin(truth[i].heading_rad));
    for (const Face& f : faces) {
      if (-d.dot(f.n) < cos_max) continue;  // not looking into the face
      // Ray o + t·d against segment a + s·(b − a).
      const Eigen::Vector2d e = f.b - f.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d w = f.a - o;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double s = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 0 && t <= options.shelf_max_distance_m && s >= 0 && s <= 1) {
        out.push_back(static_cast<int>(i));
        break;
      }
    }
  }
  return out;
}

std::vector<int> SampleFrames(const std::vector<int>& candidates,
                              int n,
                              uint64_t seed) {
  std::vector<int> c = candidates;
  Rng rng = Rng(seed).Fork("localization-frames");
  for (size_t i = c.size(); i > 1; --i)
    std::swap(c[i - 1], c[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
  if (n >= 0 && static_cast<size_t>(n) < c.size()) c.resize(n);
  std::sort(c.begin(), c.end());
  return c;
}

std::string TrueZoneAt(const map::OccupancyGrid& grid,
                       const cv::Mat& raster,
                       const std::vector<std::string>& zone_ids,
                       const Eigen::Vector2d& p_m,
                       double search_m) {
  auto zone = [&](int c, int r) -> int {
    if (c < 0 || r < 0 || c >= raster.cols || r >= raster.rows) return 0;
    return raster.depth() == CV_16U ? raster.at<uint16_t>(r, c)
                                    : raster.at<uint8_t>(r, c);
  };
  const Eigen::Vector2i c0 = grid.CellOf(p_m);
  int best = zone(c0.x(), c0.y());
  if (best == 0) {
    const int reach =
        static_cast<int>(std::ceil(search_m / grid.resolution_m()));
    double best_d = 1e18;
    for (int r = c0.y() - reach; r <= c0.y() + reach; ++r) {
      for (int c = c0.x() - reach; c <= c0.x() + reach; ++c) {
        const int z = zone(c, r);
        if (z == 0) continue;
        const double d = (grid.CenterOf(c, r) - p_m).squaredNorm();
        if (d <= search_m * search_m && d < best_d) {
          best_d = d;
          best = z;
        }
      }
    }
  }
  if (best <= 0 || best > static_cast<int>(zone_ids.size())) return {};
  return zone_ids[best - 1];
}

LocalizedFrame ScoreQuery(int frame,
                          const localize::Pose2d& truth,
                          const std::vector<localize::Hypothesis>& top,
                          int labels,
                          const std::string& true_zone,
                          const std::string& predicted_zone,
                          const std::vector<uint32_t>& seen_true,
                          const std::vector<uint32_t>& seen_top1,
                          const LocalizationScoreOptions& options) {
  LocalizedFrame f;
  f.frame = frame;
  f.truth = truth;
  f.labels = labels;
  f.true_zone = true_zone;
  f.has_labels = !top.empty();
  if (!f.has_labels) return f;
  f.top1 = {top[0].p_m, top[0].heading_rad};
  auto best_of = [&](size_t k) {
    double e = 1e18;
    for (size_t i = 0; i < std::min(k, top.size()); ++i)
      e = std::min(e, (top[i].p_m - truth.p_m).norm());
    return e;
  };
  f.error_top1_m = best_of(1);
  f.error_top3_m = best_of(3);
  f.error_top5_m = best_of(5);
  f.heading_error_deg = HeadingErrorDeg(truth.heading_rad, top[0].heading_rad);
  f.predicted_zone = predicted_zone;
  f.zone_correct = !true_zone.empty() && true_zone == predicted_zone;
  std::vector<uint32_t> inter, uni;
  std::set_intersection(seen_true.begin(),
                        seen_true.end(),
                        seen_top1.begin(),
                        seen_top1.end(),
                        std::back_inserter(inter));
  std::set_union(seen_true.begin(),
                 seen_true.end(),
                 seen_top1.begin(),
                 seen_top1.end(),
                 std::back_inserter(uni));
  f.overlap =
      uni.empty() ? 0.0 : static_cast<double>(inter.size()) / uni.size();
  f.top1_error = f.error_top1_m > options.error_threshold_m;
  if (f.top1_error && f.overlap >= options.mirror_min_overlap && !uni.empty()) {
    if (f.heading_error_deg > options.mirror_min_heading_deg) {
      f.mirrored = true;
    } else {
      f.repeated = true;
    }
  }
  return f;
}

ErrorStats Stats(std::vector<double> v) {
  ErrorStats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) {
    s.mean = s.sd = s.median = s.max = kNaN;
    return s;
  }
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = v.size() > 1 ? std::sqrt(ss / (v.size() - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2]
                          : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.max = v.back();
  return s;
}

nlohmann::json ToJson(const ErrorStats& s) {
  return {{"n", s.n},
          {"mean", Num(s.mean)},
          {"sd", Num(s.sd)},
          {"median", Num(s.median)},
          {"max", Num(s.max)}};
}

OneShotTable SummariseOneShot(const std::vector<LocalizedFrame>& frames) {
  OneShotTable t;
  t.frames = static_cast<int>(frames.size());
  std::vector<double> e1, e3, e5, z1, z3, z5, h;
  int labelled = 0, zone_ok = 0;
  for (const auto& f : frames) {
    if (!f.has_labels) {
      ++t.no_labels;
      continue;
    }
    ++labelled;
    e1.push_back(f.error_top1_m);
    e3.push_back(f.error_top3_m);
    e5.push_back(f.error_top5_m);
    h.push_back(f.heading_error_deg);
    if (f.zone_correct) {
      ++zone_ok;
      z1.push_back(f.error_top1_m);
      z3.push_back(f.error_top3_m);
      z5.push_back(f.error_top5_m);
    }
    t.top1_errors += f.top1_error;
    t.mirrored += f.mirrored;
    t.repeated += f.repeated;
  }
  t.top1 = Stats(e1);
  t.top3 = Stats(e3);
  t.top5 = Stats(e5);
  t.top1_zone = Stats(z1);
  t.top3_zone = Stats(z3);
  t.top5_zone = Stats(z5);
  t.heading_deg = Stats(h);
  t.zone_accuracy = labelled ? static_cast<double>(zone_ok) / labelled : kNaN;
  t.mirrored_share =
      t.top1_errors ? static_cast<double>(t.mirrored) / t.top1_errors : kNaN;
  return t;
}

nlohmann::json ToJson(const OneShotTable& t,
                      const std::vector<LocalizedFrame>* rows) {
  nlohmann::json j = {{"frames", t.frames},
                      {"no_labels", t.no_labels},
                      {"top1_m", Num(t.top1.mean)},
                      {"top3_m", Num(t.top3.mean)},
                      {"top5_m", Num(t.top5.mean)},
                      {"top1_correct_zone_m", Num(t.top1_zone.mean)},
                      {"top3_correct_zone_m", Num(t.top3_zone.mean)},
                      {"top5_correct_zone_m", Num(t.top5_zone.mean)},
                      {"zone_accuracy", Num(t.zone_accuracy)},
                      {"all",
                       {{"top1", ToJson(t.top1)},
                        {"top3", ToJson(t.top3)},
                        {"top5", ToJson(t.top5)}}},
                      {"correct_zone",
                       {{"top1", ToJson(t.top1_zone)},
                        {"top3", ToJson(t.top3_zone)},
                        {"top5", ToJson(t.top5_zone)}}},
                      {"heading_error_deg", ToJson(t.heading_deg)},
                      {"aliasing",
                       {{"top1_errors", t.top1_errors},
                        {"mirrored", t.mirrored},
                        {"repeated", t.repeated},
                        {"mirrored_share", Num(t.mirrored_share)}}}};
  if (rows) {
    nlohmann::json r = nlohmann::json::array();
    for (const auto& f : *rows) {
      nlohmann::json row = {
          {"frame", f.frame},
          {"true_m", {f.truth.p_m.x(), f.truth.p_m.y()}},
          {"true_heading_deg", f.truth.heading_rad * 180 / std::numbers::pi},
          {"labels", f.labels},
          {"true_zone", f.true_zone}};
      if (f.has_labels) {
        row["top1_m"] = {f.top1.p_m.x(), f.top1.p_m.y()};
        row["top1_heading_deg"] = f.top1.heading_rad * 180 / std::numbers::pi;
        row["error_top1_m"] = f.error_top1_m;
        row["error_top3_m"] = f.error_top3_m;
        row["error_top5_m"] = f.error_top5_m;
        row["heading_error_deg"] = f.heading_error_deg;
        row["predicted_zone"] = f.predicted_zone;
        row["zone_correct"] = f.zone_correct;
        row["overlap"] = f.overlap;
        row["mirrored"] = f.mirrored;
        row["repeated"] = f.repeated;
      }
      r.push_back(std::move(row));
    }
    j["rows"] = std::move(r);
  }
  return j;
}

FilterScore ScoreFilter(const std::vector<localize::Pose2d>& truth,
                        const std::vector<double>& timestamps_s,
                        const std::vector<localize::ParticleStep>& steps,
                        const std::vector<localize::Pose2d>& one_shot_top1,
                        const std::vector<bool>& has_one_shot,
                        const LocalizationScoreOptions& options) {
  FilterScore s;
  const size_t n = std::min({truth.size(),
                             timestamps_s.size(),
                             steps.size(),
                             one_shot_top1.size(),
                             has_one_shot.size()});
  s.frames = static_cast<int>(n);
  if (n == 0) {
    s.time_to_converge_s = s.final_error_m = kNaN;
    return s;
  }
  std::vector<double> os_valid;
  int f_in = 0, o_in = 0;
  for (size_t i = 0; i < n; ++i) {
    s.time_s.push_back(timestamps_s[i] - timestamps_s[0]);
    s.filter_error_m.push_back((steps[i].estimate.p_m - truth[i].p_m).norm());
    const double oe =
        has_one_shot[i] ? (one_shot_top1[i].p_m - truth[i].p_m).norm() : kNaN;
    s.one_shot_error_m.push_back(oe);
    if (std::isfinite(oe)) os_valid.push_back(oe);
    f_in += s.filter_error_m.back() < options.converge_error_m;
    o_in += std::isfinite(oe) && oe < options.converge_error_m;
  }
  // Convergence: the earliest frame from which the error stays below the
  // threshold for converge_hold_s (or to the end).
  for (size_t i = 0; i < n && s.converge_frame < 0; ++i) {
    bool holds = true;
    for (size_t j = i;
         j < n && s.time_s[j] - s.time_s[i] <= options.converge_hold_s;
         ++j) {
      if (s.filter_error_m[j] >= options.converge_error_m) {
        holds = false;
        break;
      }
    }
    if (holds) s.converge_frame = static_cast<int>(i);
  }
  s.converged = s.converge_frame >= 0;
  s.time_to_converge_s = s.converged ? s.time_s[s.converge_frame] : kNaN;
  s.final_error_m = s.filter_error_m.back();
  s.final_flag = steps[n - 1].converged;
  s.filter = Stats(s.filter_error_m);
  s.one_shot = Stats(os_valid);
  if (s.converged) {
    std::vector<double> fa, oa;
    for (size_t i = s.converge_frame; i < n; ++i) {
      fa.push_back(s.filter_error_m[i]);
      if (std::isfinite(s.one_shot_error_m[i]))
        oa.push_back(s.one_shot_error_m[i]);
    }
    s.filter_after = Stats(fa);
    s.one_shot_after = Stats(oa);
  } else {
    s.filter_after = Stats({});
    s.one_shot_after = Stats({});
  }
  s.filter_within_1m = static_cast<double>(f_in) / n;
  s.one_shot_within_1m = static_cast<double>(o_in) / n;
  return s;
}

nlohmann::json ToJson(const FilterScore& s) {
  nlohmann::json series = nlohmann::json::array();
  for (size_t i = 0; i < s.time_s.size(); ++i) {
    series.push_back({std::round(s.time_s[i] * 1000) / 1000,
                      std::round(s.filter_error_m[i] * 1000) / 1000,
                      Num(std::round(s.one_shot_error_m[i] * 1000) / 1000)});
  }
  return {{"frames", s.frames},
          {"converged", s.converged},
          {"converge_frame", s.converge_frame},
          {"time_to_converge_s", Num(s.time_to_converge_s)},
          {"final_error_m", Num(s.final_error_m)},
          {"final_converged_flag", s.final_flag},
          {"filter_error", ToJson(s.filter)},
          {"one_shot_top1_error", ToJson(s.one_shot)},
          {"filter_error_after_convergence", ToJson(s.filter_after)},
          {"one_shot_error_after_convergence", ToJson(s.one_shot_after)},
          {"filter_within_1m", s.filter_within_1m},
          {"one_shot_within_1m", s.one_shot_within_1m},
          {"error_over_time_columns", {"t_s", "filter_m", "one_shot_m"}},
          {"error_over_time", std::move(series)}};
}

nlohmann::json RecallWithin(const std::vector<LocalizedFrame>& frames,
                            const std::vector<double>& radii_m,
                            int draws,
                            uint64_t seed) {
  nlohmann::json out = {{"n", static_cast<int>(frames.size())}};
  for (const double r : radii_m) {
    for (const int k : {1, 5}) {
      std::vector<double> hit;
      for (const LocalizedFrame& f : frames) {
        const double e = k == 1 ? f.error_top1_m : f.error_top5_m;
        hit.push_back(f.has_labels && e <= r ? 1.0 : 0.0);
      }
      const std::string key = StrFormat("top%d_within_%gm", k, r);
      if (hit.empty()) {
        out[key] = {{"rate", nullptr}, {"ci95", nullptr}};
        continue;
      }
      double sum = 0;
      for (double h : hit) sum += h;
      out[key] = {
          {"rate", sum / hit.size()},
          {"ci95", ToJson(BootstrapMean(hit, draws, seed ^ SeedOf(key)))}};
    }
  }
  return out;
}

}  // namespace gist::metrics
