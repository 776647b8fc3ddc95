#include "gist/localize/particle_filter.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "gist/common/json_reader.h"
#include "gist/common/option_checks.h"
#include "gist/common/strings.h"

namespace gist::localize {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double Wrap(double a) {
  a = std::fmod(a + std::numbers::pi, 2 * std::numbers::pi);
  if (a < 0) a += 2 * std::numbers::pi;
  return a - std::numbers::pi;
}

Status ValidateFields(std::string_view prefix, const ParticleFilterOptions& o) {
  auto range =
      [&](const char* name, double v, double lo, double hi, bool open_lo) {
        return CheckOptionRange(prefix, name, v, lo, hi, open_lo);
      };
  GIST_RETURN_IF_ERROR(range("particles", o.particles, 10, 1e6, false));
  GIST_RETURN_IF_ERROR(range("init_k", o.init_k, 1, 1000, false));
  GIST_RETURN_IF_ERROR(
      range("init_uniform_fraction", o.init_uniform_fraction, 0, 1, false));
  GIST_RETURN_IF_ERROR(range("init_sigma_m", o.init_sigma_m, 0, 10, false));
  GIST_RETURN_IF_ERROR(
      range("init_sigma_heading_deg", o.init_sigma_heading_deg, 0, 180, false));
  GIST_RETURN_IF_ERROR(
      range("motion_sigma_fraction", o.motion_sigma_fraction, 0, 1, false));
  GIST_RETURN_IF_ERROR(
      range("motion_sigma_min_m", o.motion_sigma_min_m, 0, 1, false));
  GIST_RETURN_IF_ERROR(range(
      "motion_sigma_heading_deg", o.motion_sigma_heading_deg, 0, 90, false));
  GIST_RETURN_IF_ERROR(range("motion_sigma_heading_fraction",
                             o.motion_sigma_heading_fraction,
                             0,
                             1,
                             false));
  GIST_RETURN_IF_ERROR(
      range("score_temperature", o.score_temperature, 0, 10, true));
  GIST_RETURN_IF_ERROR(range("off_map_score", o.off_map_score, -1, 1, false));
  GIST_RETURN_IF_ERROR(
      range("resample_ess_fraction", o.resample_ess_fraction, 0, 1, true));
  GIST_RETURN_IF_ERROR(
      range("random_fraction", o.random_fraction, 0, 1, false));
  GIST_RETURN_IF_ERROR(
      range("converged_spread_m", o.converged_spread_m, 0, 100, true));
  return Ok();
}

}  // namespace

Status ParticleFilterOptions::Validate() const {
  return ValidateFields("ParticleFilterOptions", *this);
}

nlohmann::json ToJson(const ParticleFilterOptions& o) {
  return {{"particles", o.particles},
          {"init_uniform", o.init_uniform},
          {"init_k", o.init_k},
          {"init_uniform_fraction", o.init_uniform_fraction},
          {"init_sigma_m", o.init_sigma_m},
          {"init_sigma_heading_deg", o.init_sigma_heading_deg},
          {"motion_sigma_fraction", o.motion_sigma_fraction},
          {"motion_sigma_min_m", o.motion_sigma_min_m},
          {"motion_sigma_heading_deg", o.motion_sigma_heading_deg},
          {"motion_sigma_heading_fraction", o.motion_sigma_heading_fraction},
          {"score_temperature", o.score_temperature},
          {"off_map_score", o.off_map_score},
          {"resample_ess_fraction", o.resample_ess_fraction},
          {"random_fraction", o.random_fraction},
          {"converged_spread_m", o.converged_spread_m},
          {"seed", o.seed}};
}

Result<ParticleFilterOptions> ParticleFilterOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  ParticleFilterOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("particles", o.particles);
  r.Optional("init_uniform", o.init_uniform);
  r.Optional("init_k", o.init_k);
  r.Optional("init_uniform_fraction", o.init_uniform_fraction);
  r.Optional("init_sigma_m", o.init_sigma_m);
  r.Optional("init_sigma_heading_deg", o.init_sigma_heading_deg);
  r.Optional("motion_sigma_fraction", o.motion_sigma_fraction);
  r.Optional("motion_sigma_min_m", o.motion_sigma_min_m);
  r.Optional("motion_sigma_heading_deg", o.motion_sigma_heading_deg);
  r.Optional("motion_sigma_heading_fraction", o.motion_sigma_heading_fraction);
  r.Optional("score_temperature", o.score_temperature);
  r.Optional("off_map_score", o.off_map_score);
  r.Optional("resample_ess_fraction", o.resample_ess_fraction);
  r.Optional("random_fraction", o.random_fraction);
  r.Optional("converged_spread_m", o.converged_spread_m);
  r.Optional("seed", o.seed);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

Pose2d CameraPose2d(const Eigen::Isometry3d& world_T_camera) {
  const Eigen::Vector3d t = world_T_camera.translation();
  const Eigen::Vector3d f = world_T_camera.linear().col(2);
  return {Eigen::Vector2d(t.x(), -t.z()), std::atan2(-f.z(), f.x())};
}

Eigen::Vector3d OdometryDelta(const Pose2d& from, const Pose2d& to) {
  const Eigen::Vector2d d = to.p_m - from.p_m;
  const double c = std::cos(from.heading_rad), s = std::sin(from.heading_rad);
  return {c * d.x() + s * d.y(),
          -s * d.x() + c * d.y(),
          Wrap(to.heading_rad - from.heading_rad)};
}

SemanticParticleFilter::SemanticParticleFilter(
    const PoseMap& map, const ParticleFilterOptions& options)
    : map_(map), options_(options), rng_(options.seed) {
  const Status s = options.Validate();
  GIST_CHECK(s.has_value(), s ? "" : s.error().message);
  GIST_CHECK(map.size() > 0, "SemanticParticleFilter: empty pose map");
  const int h = map.options.headings;
  for (size_t c = 0; c < map.lattice.size() / h; ++c) {
    if (map.lattice[c * h] >= 0) free_cells_.push_back(static_cast<int32_t>(c));
  }
}

SemanticParticleFilter::Particle SemanticParticleFilter::UniformParticle() {
  const int32_t cell = free_cells_[rng_.UniformInt(
      0, static_cast<int64_t>(free_cells_.size()) - 1)];
  const double cs = map_.options.cell_size_m;
  const int col = cell % map_.cols, row = cell / map_.cols;
  return {map_.origin_m.x() + cs * (col + rng_.Uniform()),
          map_.origin_m.y() + cs * (row + rng_.Uniform()),
          rng_.Uniform(-std::numbers::pi, std::numbers::pi)};
}

void SemanticParticleFilter::InitUniform() {
  particles_.assign(options_.particles, {});
  for (auto& p : particles_) p = UniformParticle();
  log_w_.assign(particles_.size(), 0.0);
  last_ess_ = static_cast<double>(particles_.size());
}

void SemanticParticleFilter::InitFromHypotheses(
    const std::vector<Hypothesis>& top) {
  if (top.empty()) {
    InitUniform();
    return;
  }
  const int n = options_.particles;
  const int uniform =
      static_cast<int>(std::lround(options_.init_uniform_fraction * n));
  particles_.assign(n, {});
  for (int i = 0; i < n; ++i) {
    if (i < uniform) {
      particles_[i] = UniformParticle();
      continue;
    }
    const Hypothesis& h = top[rng_.UniformInt(
        0,
        static_cast<int64_t>(std::min<size_t>(top.size(), options_.init_k)) -
            1)];
    particles_[i] = {
        h.p_m.x() + rng_.Normal(0, options_.init_sigma_m),
        h.p_m.y() + rng_.Normal(0, options_.init_sigma_m),
        Wrap(h.heading_rad +
             rng_.Normal(0, options_.init_sigma_heading_deg * kDeg))};
  }
  log_w_.assign(particles_.size(), 0.0);
  last_ess_ = static_cast<double>(n);
}

void SemanticParticleFilter::Predict(const Eigen::Vector3d& delta) {
  const double dist = std::hypot(delta.x(), delta.y());
  const double sd_t =
      options_.motion_sigma_min_m + options_.motion_sigma_fraction * dist;
  const double sd_h =
      options_.motion_sigma_heading_deg * kDeg +
      options_.motion_sigma_heading_fraction * std::abs(delta.z());
  for (Particle& p : particles_) {
    const double dx = delta.x() + rng_.Normal(0, sd_t);
    const double dy = delta.y() + rng_.Normal(0, sd_t);
    const double c = std::cos(p.heading), s = std::sin(p.heading);
    p.x += c * dx - s * dy;
    p.y += s * dx + c * dy;
    p.heading = Wrap(p.heading + delta.z() + rng_.Normal(0, sd_h));
  }
}

void SemanticParticleFilter::Update(std::span<const float> scores) {
  GIST_CHECK(static_cast<int>(scores.size()) == map_.size(),
             "SemanticParticleFilter::Update: one score per pose expected");
  const double inv_t = 1.0 / options_.score_temperature;
  double max_lw = -1e300;
  for (size_t i = 0; i < particles_.size(); ++i) {
    const Particle& p = particles_[i];
    const int pose = map_.PoseAt({p.x, p.y}, p.heading);
    const double s = pose >= 0 ? scores[pose] : options_.off_map_score;
    log_w_[i] += s * inv_t;
    max_lw = std::max(max_lw, log_w_[i]);
  }
  double sum = 0, sum_sq = 0;
  for (double& lw : log_w_) {
    lw -= max_lw;
    const double w = std::exp(lw);
    sum += w;
    sum_sq += w * w;
  }
  last_ess_ = sum * sum / sum_sq;
  if (last_ess_ < options_.resample_ess_fraction * particles_.size())
    Resample();
}

void SemanticParticleFilter::Resample() {
  const size_t n = particles_.size();
  std::vector<double> cdf(n);
  double acc = 0;
  for (size_t i = 0; i < n; ++i) {
    acc += std::exp(log_w_[i]);
    cdf[i] = acc;
  }
  std::vector<Particle> next(n);
  const double step = acc / n;
  double u = rng_.Uniform() * step;
  size_t j = 0;
  for (size_t i = 0; i < n; ++i, u += step) {
    while (j + 1 < n && cdf[j] < u) ++j;
    next[i] = particles_[j];
  }
  const size_t redraw =
      static_cast<size_t>(std::lround(options_.random_fraction * n));
  for (size_t i = 0; i < redraw; ++i)
    next[rng_.UniformInt(0, static_cast<int64_t>(n) - 1)] = UniformParticle();
  particles_ = std::move(next);
  log_w_.assign(n, 0.0);
}

ParticleStep SemanticParticleFilter::Estimate() const {
  ParticleStep step;
  step.ess = last_ess_;
  if (particles_.empty()) return step;
  const double cs = map_.options.cell_size_m;
  const int cols = map_.cols + 2, rows = map_.rows + 2;  // one-cell border
  std::vector<double> w(particles_.size());
  std::vector<double> hist(static_cast<size_t>(cols) * rows, 0.0);
  std::vector<int> cell_of(particles_.size(), -1);
  for (size_t i = 0; i < particles_.size(); ++i) {
    w[i] = std::exp(log_w_[i]);
    const int c = static_cast<int>(
                      std::floor((particles_[i].x - map_.origin_m.x()) / cs)) +
                  1;
    const int r = static_cast<int>(
                      std::floor((particles_[i].y - map_.origin_m.y()) / cs)) +
                  1;
    if (c < 0 || r < 0 || c >= cols || r >= rows) continue;
    cell_of[i] = r * cols + c;
    hist[cell_of[i]] += w[i];
  }
  int best = -1;
  double best_w = -1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      double s = 0;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if (rr >= 0 && cc >= 0 && rr < rows && cc < cols)
            s += hist[rr * cols + cc];
        }
      if (s > best_w) {
        best_w = s;
        best = r * cols + c;
      }
    }
  }
  const int bc = best % cols, br = best / cols;
  double sw = 0, sx = 0, sy = 0, sc = 0, ss = 0;
  for (size_t i = 0; i < particles_.size(); ++i) {
    if (cell_of[i] < 0) continue;
    const int c = cell_of[i] % cols, r = cell_of[i] / cols;
    if (std::abs(c - bc) > 1 || std::abs(r - br) > 1) continue;
    sw += w[i];
    sx += w[i] * particles_[i].x;
    sy += w[i] * particles_[i].y;
    sc += w[i] * std::cos(particles_[i].heading);
    ss += w[i] * std::sin(particles_[i].heading);
  }
  if (sw <= 0) {  // every particle off the lattice's border: plain mean
    for (size_t i = 0; i < particles_.size(); ++i) {
      sw += w[i];
      sx += w[i] * particles_[i].x;
      sy += w[i] * particles_[i].y;
      sc += w[i] * std::cos(particles_[i].heading);
      ss += w[i] * std::sin(particles_[i].heading);
    }
  }
  step.estimate = {{sx / sw, sy / sw}, std::atan2(ss, sc)};
  double tw = 0, d2 = 0;
  for (size_t i = 0; i < particles_.size(); ++i) {
    tw += w[i];
    d2 += w[i] * (Eigen::Vector2d(particles_[i].x, particles_[i].y) -
                  step.estimate.p_m)
                     .squaredNorm();
  }
  step.spread_m = std::sqrt(d2 / tw);
  step.converged = step.spread_m < options_.converged_spread_m;
  return step;
}

Result<std::vector<ParticleStep>> RunParticleFilter(
    const Localizer& localizer,
    const std::vector<Pose2d>& odometry,
    const std::vector<std::vector<float>>& queries,
    const ParticleFilterOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (odometry.size() != queries.size()) {
    return InvalidArgument(
        StrFormat("RunParticleFilter: %zu odometry poses but %zu queries",
                  odometry.size(),
                  queries.size()));
  }
  const PoseMap& map = localizer.map();
  if (map.size() == 0)
    return FailedPrecondition("RunParticleFilter: the pose map has no poses");
  for (size_t i = 0; i < queries.size(); ++i) {
    if (!queries[i].empty() && static_cast<int>(queries[i].size()) != map.dim)
      return InvalidArgument(
          StrFormat("RunParticleFilter: query %zu has %zu floats, the map %d",
                    i,
                    queries[i].size(),
                    map.dim));
  }
  SemanticParticleFilter pf(map, options);
  std::vector<ParticleStep> steps(odometry.size());
  std::vector<float> scores;
  bool started = false;
  for (size_t i = 0; i < odometry.size(); ++i) {
    const bool measure = !queries[i].empty();
    if (!started) {
      if (!measure && !options.init_uniform) {
        steps[i].estimate = odometry[i];
        continue;
      }
      if (options.init_uniform || !measure) {
        pf.InitUniform();
      } else {
        pf.InitFromHypotheses(localizer.TopK(queries[i], options.init_k));
      }
      started = true;
    } else {
      pf.Predict(OdometryDelta(odometry[i - 1], odometry[i]));
    }
    if (measure) {
      localizer.ScoreAll(queries[i], &scores);
      pf.Update(scores);
    }
    steps[i] = pf.Estimate();
    steps[i].measured = measure;
  }
  return steps;
}

}  // namespace gist::localize
