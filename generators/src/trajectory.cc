#include "gist/generators/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <queue>
#include <sstream>
#include <string>
#include <utility>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/generators/scene_mesh.h"

namespace gist::generators {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kGravity = 9.81;

// Walk shape constants (not options: they describe how people scan).
constexpr double kCornerRadiusM = 0.6;      // rounding of aisle corners
constexpr double kMergeDistanceM = 0.3;     // route vertices closer are merged
constexpr double kPivotCos = -0.866;        // turns over 150° are U-turns
constexpr double kSampleStepM = 0.02;       // dense path resolution
constexpr double kWanderAmplitudeM = 0.06;  // lateral wander
constexpr double kWanderKnotM = 2.0;
constexpr double kWanderFadeM = 1.0;    // no wander near start, end and U-turns
constexpr double kRampS = 1.0;          // speed-up / slow-down at each stop
constexpr double kPivotRateRadS = 1.2;  // turning on the spot
constexpr double kSweepPeriodS = 8.0;
constexpr double kSideFilterS = 1.0;  // smoothing of "shelf on my left/right"
constexpr double kLookStopS = 3.0;    // standing and scanning a missed face
constexpr double kPauseSpacingM = 8.0;
constexpr double kMinPauseS = 1.5;
constexpr double kClearanceM = 0.3;  // detours keep this far from fixtures
constexpr double kViewHalfAngleRad = 45.0 * kDegToRad;

double Wrap(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string Field(const std::string& prefix, const char* name) {
  return prefix.empty() ? std::string(name) : prefix + "." + name;
}

Status ValidateFields(const std::string& prefix, const TrajectoryOptions& o) {
  auto range = [&](const char* name, double v, double lo, double hi) -> Status {
    if (!(v >= lo && v <= hi)) {
      return InvalidArgument(Field(prefix, name) + " = " + Num(v) +
                             ": must be in [" + Num(lo) + ", " + Num(hi) + "]");
    }
    return Ok();
  };
  GIST_RETURN_IF_ERROR(range("pose_rate_hz", o.pose_rate_hz, 1, 240));
  GIST_RETURN_IF_ERROR(range("frame_every", o.frame_every, 1, 600));
  GIST_RETURN_IF_ERROR(
      range("target_duration_s", o.target_duration_s, 0, 36000));
  GIST_RETURN_IF_ERROR(range("min_speed_m_s", o.min_speed_m_s, 0.05, 3));
  GIST_RETURN_IF_ERROR(
      range("max_speed_m_s", o.max_speed_m_s, o.min_speed_m_s, 3));
  GIST_RETURN_IF_ERROR(range("eye_height_m", o.eye_height_m, 0.2, 3));
  GIST_RETURN_IF_ERROR(range("bob_amplitude_m", o.bob_amplitude_m, 0, 0.2));
  GIST_RETURN_IF_ERROR(range("step_frequency_hz", o.step_frequency_hz, 0.1, 5));
  GIST_RETURN_IF_ERROR(range("pitch_down_deg", o.pitch_down_deg, -60, 60));
  GIST_RETURN_IF_ERROR(
      range("sweep_amplitude_deg", o.sweep_amplitude_deg, 0, 120));
  GIST_RETURN_IF_ERROR(
      range("coverage_distance_m", o.coverage_distance_m, 0.3, 5));
  GIST_RETURN_IF_ERROR(range(
      "drift_translation_fraction", o.drift_translation_fraction, 0, 0.5));
  GIST_RETURN_IF_ERROR(
      range("drift_yaw_deg_per_min", o.drift_yaw_deg_per_min, 0, 60));
  GIST_RETURN_IF_ERROR(range(
      "relocalization_rate_per_min", o.relocalization_rate_per_min, 0, 60));
  GIST_RETURN_IF_ERROR(range("relocalization_correction_fraction",
                             o.relocalization_correction_fraction,
                             0,
                             1));
  return Ok();
}

// C1 value noise in about [-1, 1]: Catmull-Rom through random knots.
class SmoothNoise {
 public:
  SmoothNoise(Rng rng, double spacing, double extent) : spacing_(spacing) {
    const int n =
        static_cast<int>(std::ceil(std::max(extent, 0.0) / spacing)) + 4;
    knots_.resize(static_cast<size_t>(n));
    for (double& k : knots_) k = rng.Uniform(-1.0, 1.0);
  }
  double operator()(double x) const {
    const double u = std::max(x, 0.0) / spacing_;
    const int last = static_cast<int>(knots_.size()) - 3;
    const int i = std::min(static_cast<int>(u), last);
    const double t = std::min(u - i, 1.0);
    const double p0 = knots_[static_cast<size_t>(std::max(i - 1, 0))];
    const double p1 = knots_[static_cast<size_t>(i)];
    const double p2 = knots_[static_cast<size_t>(i + 1)];
    const double p3 = knots_[static_cast<size_t>(i + 2)];
    return 0.5 * ((2 * p1) + (-p0 + p2) * t +
                  (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
  }

 private:
  double spacing_;
  std::vector<double> knots_;
};

Vector2d ClosestOnSegment(const Vector2d& a,
                          const Vector2d& b,
                          const Vector2d& p) {
  const Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return a + t * d;
}

// --- The route: every aisle edge, greedily, with shortest-path hops. --------

std::vector<Vector2d> RouteCoveringEdges(const scenes::Scene& scene) {
  const auto& g = scene.aisle_graph;
  std::vector<Vector2d> route{scene.entrance.p_m};
  if (g.nodes.empty()) return route;
  std::map<int, int> index;  // node id → position in g.nodes
  for (size_t i = 0; i < g.nodes.size(); ++i)
    index[g.nodes[i].id] = static_cast<int>(i);
  struct Adj {
    int to;
    int edge;
    double len;
  };
  std::vector<std::vector<Adj>> adj(g.nodes.size());
  for (size_t e = 0; e < g.edges.size(); ++e) {
    auto ia = index.find(g.edges[e].a), ib = index.find(g.edges[e].b);
    if (ia == index.end() || ib == index.end() || ia->second == ib->second)
      continue;
    const double len =
        (g.nodes[ia->second].p_m - g.nodes[ib->second].p_m).norm();
    adj[ia->second].push_back({ib->second, static_cast<int>(e), len});
    adj[ib->second].push_back({ia->second, static_cast<int>(e), len});
  }
  int cur = -1;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const double d = (g.nodes[i].p_m - scene.entrance.p_m).norm() -
                     (g.nodes[i].kind == "entrance" ? 1e6 : 0.0);
    if (d < best) best = d, cur = static_cast<int>(i);
  }
  route.push_back(g.nodes[cur].p_m);
  Vector2d heading(std::cos(scene.entrance.yaw_rad),
                   std::sin(scene.entrance.yaw_rad));
  std::vector<bool> done(g.edges.size(), false);
  auto has_open = [&](int n) {
    for (const Adj& a : adj[n])
      if (!done[a.edge]) return true;
    return false;
  };
  auto step = [&](int to) {
    const Vector2d d = g.nodes[to].p_m - g.nodes[cur].p_m;
    if (d.norm() > 1e-9) heading = d.normalized();
    route.push_back(g.nodes[to].p_m);
    cur = to;
  };
  while (true) {
    if (!has_open(cur)) {
      // Hop along the shortest path to the nearest node with an open edge.
      std::vector<double> dist(g.nodes.size(),
                               std::numeric_limits<double>::infinity());
      std::vector<int> prev(g.nodes.size(), -1);
      using Item = std::pair<double, int>;
      std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
      dist[cur] = 0;
      queue.push({0.0, cur});
      int target = -1;
      while (!queue.empty()) {
        auto [d, n] = queue.top();
        queue.pop();
        if (d > dist[n]) continue;
        if (has_open(n)) {
          target = n;
          break;
        }
        for (const Adj& a : adj[n]) {
          if (d + a.len < dist[a.to]) {
            dist[a.to] = d + a.len;
            prev[a.to] = n;
            queue.push({dist[a.to], a.to});
          }
        }
      }
      if (target < 0) break;  // every reachable edge walked
      std::vector<int> hop;
      for (int n = target; n != cur; n = prev[n]) hop.push_back(n);
      for (auto it = hop.rbegin(); it != hop.rend(); ++it) {
        // Walking an open edge on the way counts.
        for (const Adj& a : adj[cur])
          if (a.to == *it) {
            done[a.edge] = true;
            break;
          }
        step(*it);
      }
      continue;
    }
    // Take the open edge that turns least (walk straight on when possible).
    const Adj* pick = nullptr;
    double pick_cos = -2;
    for (const Adj& a : adj[cur]) {
      if (done[a.edge]) continue;
      const Vector2d d = g.nodes[a.to].p_m - g.nodes[cur].p_m;
      const double c = d.norm() > 1e-9 ? heading.dot(d.normalized()) : 1.0;
      if (c > pick_cos + 1e-9) pick_cos = c, pick = &a;
    }
    done[pick->edge] = true;
    step(pick->to);
  }
  return route;
}

// Drops vertices that nearly coincide with the previous one (short stubs
// between two junction nodes) and exact repeats.
std::vector<Vector2d> CleanRoute(const std::vector<Vector2d>& in) {
  std::vector<Vector2d> out;
  for (size_t i = 0; i < in.size(); ++i) {
    const bool last = i + 1 == in.size();
    if (!out.empty() &&
        (in[i] - out.back()).norm() < (last ? 1e-6 : kMergeDistanceM))
      continue;
    out.push_back(in[i]);
  }
  if (out.empty()) out.push_back(in.front());
  return out;
}

// --- The geometric walk: polyline with stops, rounded, sampled densely. -----

enum class StopKind { kPivot, kLook, kPause };

struct Stop {
  size_t sample = 0;  // dense sample where the walker stands
  double duration_s = 0;
  StopKind kind = StopKind::kPause;
  double h_in = 0, delta = 0;  // pivots: heading before, signed turn
  Vector2d look_at = Vector2d::Zero();
};

struct VertexLook {
  size_t vertex = 0;
  Vector2d look_at = Vector2d::Zero();
};

struct DensePath {
  std::vector<Vector2d> xy;     // final positions (with wander)
  std::vector<double> s;        // cumulative arc length of xy
  std::vector<double> heading;  // centreline tangent heading (rad)
  std::vector<uint8_t> side;    // bit 0: face on the left, bit 1: right
  std::vector<Stop> stops;      // pivots and looks, in sample order
};

DensePath BuildDensePath(const std::vector<Vector2d>& pts,
                         const std::vector<VertexLook>& looks,
                         const scenes::Scene& scene,
                         const TrajectoryOptions& o,
                         Rng rng) {
  DensePath path;
  const size_t n = pts.size();
  std::vector<Vector2d> centre;
  std::vector<double> heading;
  std::vector<size_t> vertex_sample(n, 0);
  std::vector<bool> pivot(n, false);
  std::vector<double> tangent_len(n, 0.0);
  auto dir = [&](size_t i) -> Vector2d {  // direction of segment i → i+1
    const Vector2d d = pts[i + 1] - pts[i];
    return d.norm() > 1e-12 ? Vector2d(d.normalized()) : Vector2d(1, 0);
  };
  for (size_t i = 1; i + 1 < n; ++i) {
    const Vector2d din = dir(i - 1), dout = dir(i);
    const double c = std::clamp(din.dot(dout), -1.0, 1.0);
    if (c < kPivotCos) {
      pivot[i] = true;
      continue;
    }
    const double theta = std::acos(c);
    const double lin = (pts[i] - pts[i - 1]).norm();
    const double lout = (pts[i + 1] - pts[i]).norm();
    tangent_len[i] = std::min(
        {kCornerRadiusM * std::tan(theta / 2), 0.45 * lin, 0.45 * lout});
  }
  double h0 = std::atan2(std::sin(scene.entrance.yaw_rad),
                         std::cos(scene.entrance.yaw_rad));
  if (n >= 2) {
    const Vector2d d0 = dir(0);
    h0 = std::atan2(d0.y(), d0.x());
  }
  auto push = [&](const Vector2d& p, double h) {
    centre.push_back(p);
    heading.push_back(h);
  };
  push(pts[0], h0);
  for (size_t i = 0; i + 1 < n; ++i) {
    const Vector2d d = dir(i);
    const double h = std::atan2(d.y(), d.x());
    const Vector2d a = pts[i] + d * tangent_len[i];
    const Vector2d b = pts[i + 1] - d * tangent_len[i + 1];
    if (pivot[i]) {
      // Turn on the spot: a duplicate sample carries the new heading.
      push(pts[i], h);
    }
    const double len = (b - a).norm();
    const int steps =
        std::max(1, static_cast<int>(std::ceil(len / kSampleStepM)));
    for (int k = 1; k <= steps; ++k) push(a + (b - a) * (double(k) / steps), h);
    if (i + 1 == n - 1) {
      vertex_sample[i + 1] = centre.size() - 1;
      break;
    }
    if (pivot[i + 1]) {
      vertex_sample[i + 1] = centre.size() - 1;
      continue;
    }
    // Rounded corner: quadratic Bézier from b through pts[i+1] to c.
    const Vector2d dn = dir(i + 1);
    const Vector2d c = pts[i + 1] + dn * tangent_len[i + 1];
    const double arc = 2 * tangent_len[i + 1];
    const int arc_steps =
        std::max(2, static_cast<int>(std::ceil(arc / kSampleStepM)));
    for (int k = 1; k <= arc_steps; ++k) {
      const double u = double(k) / arc_steps;
      const Vector2d p =
          (1 - u) * (1 - u) * b + 2 * u * (1 - u) * pts[i + 1] + u * u * c;
      const Vector2d t =
          2 * (1 - u) * (pts[i + 1] - b) + 2 * u * (c - pts[i + 1]);
      const double ht = t.norm() > 1e-12 ? std::atan2(t.y(), t.x())
                                         : std::atan2(dn.y(), dn.x());
      push(p, ht);
      if (k == arc_steps / 2) vertex_sample[i + 1] = centre.size() - 1;
    }
  }
  const size_t m = centre.size();

  // Centreline arc length, for the wander and its fade.
  std::vector<double> sc(m, 0.0);
  for (size_t k = 1; k < m; ++k)
    sc[k] = sc[k - 1] + (centre[k] - centre[k - 1]).norm();
  std::vector<double> calm{0.0, sc.back()};  // where the wander fades out
  for (size_t i = 1; i + 1 < n; ++i)
    if (pivot[i]) calm.push_back(sc[vertex_sample[i]]);
  const SmoothNoise wx(rng.Fork("wander_x"), kWanderKnotM, sc.back() + 1);
  const SmoothNoise wy(rng.Fork("wander_y"), kWanderKnotM, sc.back() + 1);
  path.xy.resize(m);
  for (size_t k = 0; k < m; ++k) {
    double gap = std::numeric_limits<double>::infinity();
    for (double c : calm) gap = std::min(gap, std::abs(sc[k] - c));
    const double fade = Smoothstep(gap / kWanderFadeM);
    path.xy[k] =
        centre[k] + kWanderAmplitudeM * fade * Vector2d(wx(sc[k]), wy(sc[k]));
  }
  path.s.assign(m, 0.0);
  for (size_t k = 1; k < m; ++k)
    path.s[k] = path.s[k - 1] + (path.xy[k] - path.xy[k - 1]).norm();
  path.heading = std::move(heading);

  // Which sides have a shelf face within reach, to sweep toward them.
  path.side.assign(m, 0);
  const double reach = 0.9 * o.coverage_distance_m;
  for (size_t k = 0; k < m; ++k) {
    const Vector2d& p = centre[k];
    const Vector2d f(std::cos(path.heading[k]), std::sin(path.heading[k]));
    for (const auto& fx : scene.fixtures) {
      for (const auto& face : fx.faces) {
        const Vector2d q = ClosestOnSegment(face.a, face.b, p);
        const Vector2d v = q - p;
        if (v.norm() > reach || face.normal.dot(-v) <= 0) continue;
        const double cross = f.x() * v.y() - f.y() * v.x();
        if (cross > 0.05) path.side[k] |= 1;
        if (cross < -0.05) path.side[k] |= 2;
      }
    }
  }

  // Stops at vertices: U-turns, then scans of faces that a fix-up asked for.
  Rng turn_rng = rng.Fork("pivot");
  for (size_t i = 1; i + 1 < n; ++i) {
    if (!pivot[i]) continue;
    Stop st;
    st.kind = StopKind::kPivot;
    st.sample = vertex_sample[i];
    const Vector2d din = dir(i - 1), dout = dir(i);
    st.h_in = std::atan2(din.y(), din.x());
    st.delta = Wrap(std::atan2(dout.y(), dout.x()) - st.h_in);
    if (std::abs(st.delta) > 0.9 * kPi)
      st.delta = (turn_rng.Bernoulli(0.5) ? 1 : -1) * std::abs(st.delta);
    st.duration_s = std::abs(st.delta) / kPivotRateRadS + 0.5;
    path.stops.push_back(st);
  }
  for (const VertexLook& l : looks) {
    Stop st;
    st.kind = StopKind::kLook;
    st.sample = vertex_sample[std::min(l.vertex, n - 1)];
    st.duration_s = kLookStopS;
    st.look_at = l.look_at;
    path.stops.push_back(st);
  }
  return path;
}

// --- Timing: constant cruise speed with ramps at every stop. ----------------

struct Move {
  double s0 = 0, s1 = 0;
  double duration_s = 0;
};

double MoveDuration(double len, double v) {
  if (len <= 0) return 0;
  if (len >= v * kRampS) return len / v + kRampS;
  const double a = v / kRampS;
  return 2 * std::sqrt(len / a);
}

// Arc length covered after tau seconds of a move, and the speed then.
std::pair<double, double> MoveProgress(const Move& mv, double v, double tau) {
  const double len = mv.s1 - mv.s0;
  const double a = v / kRampS;
  const double d = mv.duration_s;
  tau = std::clamp(tau, 0.0, d);
  if (len >= v * kRampS) {
    if (tau < kRampS) return {0.5 * a * tau * tau, a * tau};
    if (tau < d - kRampS) return {0.5 * v * kRampS + v * (tau - kRampS), v};
    const double r = d - tau;
    return {len - 0.5 * a * r * r, a * r};
  }
  if (tau < d / 2) return {0.5 * a * tau * tau, a * tau};
  const double r = d - tau;
  return {len - 0.5 * a * r * r, a * r};
}

struct Event {
  bool is_stop = false;
  Move move;
  Stop stop;
  double t0 = 0;
};

std::vector<Event> Timeline(const DensePath& path,
                            std::vector<Stop> stops,
                            double v) {
  std::stable_sort(
      stops.begin(), stops.end(), [](const Stop& a, const Stop& b) {
        return a.sample < b.sample;
      });
  std::vector<Event> events;
  double t = 0, s = 0;
  auto add_move = [&](double s1) {
    if (s1 - s <= 1e-9) return;
    Event e;
    e.move = {s, s1, MoveDuration(s1 - s, v)};
    e.t0 = t;
    t += e.move.duration_s;
    s = s1;
    events.push_back(e);
  };
  for (const Stop& st : stops) {
    add_move(path.s[st.sample]);
    Event e;
    e.is_stop = true;
    e.stop = st;
    e.t0 = t;
    t += st.duration_s;
    events.push_back(e);
  }
  add_move(path.s.back());
  return events;
}

double TotalTime(const std::vector<Event>& events) {
  if (events.empty()) return 0;
  const Event& e = events.back();
  return e.t0 + (e.is_stop ? e.stop.duration_s : e.move.duration_s);
}

// Interpolation on the dense path at arc length s.
struct PathPoint {
  Vector2d xy;
  double heading;
  uint8_t side;
};

class PathCursor {
 public:
  explicit PathCursor(const DensePath& p) : p_(p) {}
  PathPoint At(double s) {
    const size_t m = p_.s.size();
    if (m == 1) return {p_.xy[0], p_.heading[0], p_.side[0]};
    // Monotone queries: advance; back up only if asked (never in practice).
    while (k_ > 0 && p_.s[k_] > s) --k_;
    while (k_ + 2 < m && p_.s[k_ + 1] <= s) ++k_;
    const double ds = p_.s[k_ + 1] - p_.s[k_];
    const double t = ds > 0 ? std::clamp((s - p_.s[k_]) / ds, 0.0, 1.0) : 1.0;
    const Vector2d xy = p_.xy[k_] + t * (p_.xy[k_ + 1] - p_.xy[k_]);
    const double h =
        p_.heading[k_] + t * Wrap(p_.heading[k_ + 1] - p_.heading[k_]);
    return {xy, h, p_.side[t < 0.5 ? k_ : k_ + 1]};
  }

 private:
  const DensePath& p_;
  size_t k_ = 0;
};

Eigen::Matrix3d CameraRotation(double yaw, double pitch_down, double roll) {
  // Plan yaw ψ → world forward (cos ψ, 0, −sin ψ); right (sin ψ, 0, cos ψ).
  const Vector3d fwd(std::cos(yaw), 0, -std::sin(yaw));
  const Vector3d right(std::sin(yaw), 0, std::cos(yaw));
  const Vector3d z =
      std::cos(pitch_down) * fwd - std::sin(pitch_down) * Vector3d::UnitY();
  const Vector3d x0 = right;
  const Vector3d y0 = z.cross(x0);
  const Vector3d x = std::cos(roll) * x0 + std::sin(roll) * y0;
  const Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return r;
}

struct Realised {
  std::vector<TimedPose> truth;
  std::vector<double> walked_m;  // arc length at each pose
  double length_m = 0;
};

Realised Realise(const DensePath& path, const TrajectoryOptions& o, Rng rng) {
  // Choose the cruise speed so that the walk lasts about the target.
  const double length = path.s.back();
  const double vmin = o.min_speed_m_s, vmax = o.max_speed_m_s;
  std::vector<Stop> stops = path.stops;
  auto total = [&](double v) { return TotalTime(Timeline(path, stops, v)); };
  double v = 0.5 * (vmin + vmax);
  if (o.target_duration_s > 0) {
    if (total(vmax) >= o.target_duration_s) {
      v = vmax;
    } else if (total(vmin) <= o.target_duration_s) {
      v = vmin;
      // Scanning pauses spread along the walk make up the difference.
      const double deficit = o.target_duration_s - total(vmin);
      int count =
          std::max(1, static_cast<int>(std::round(length / kPauseSpacingM)));
      while (count > 1 && (deficit - count * kRampS) / count < kMinPauseS)
        --count;
      const double each = (deficit - count * kRampS) / count;
      if (each >= kMinPauseS && path.s.size() > 2) {
        for (int i = 0; i < count; ++i) {
          const double s = length * (i + 0.5) / count;
          Stop st;
          st.kind = StopKind::kPause;
          st.sample = static_cast<size_t>(
              std::lower_bound(path.s.begin(), path.s.end(), s) -
              path.s.begin());
          st.sample = std::min(st.sample, path.s.size() - 1);
          st.duration_s = each;
          stops.push_back(st);
        }
      }
    } else {
      double lo = vmin, hi = vmax;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (total(mid) > o.target_duration_s ? lo : hi) = mid;
      }
      v = 0.5 * (lo + hi);
    }
  }
  const std::vector<Event> events = Timeline(path, stops, v);
  const double duration = TotalTime(events);
  const double dt = 1.0 / o.pose_rate_hz;
  const size_t count =
      static_cast<size_t>(std::floor(duration * o.pose_rate_hz + 1e-9)) + 1;

  const SmoothNoise pitch_noise(rng.Fork("pitch"), 1.5, duration + 2);
  const SmoothNoise roll_noise(rng.Fork("roll"), 0.7, duration + 2);
  const SmoothNoise yaw_noise(rng.Fork("yaw"), 1.0, duration + 2);
  Rng phase_rng = rng.Fork("phase");
  double sweep_phase = phase_rng.Uniform(0, 2 * kPi);
  double bob_phase = phase_rng.Uniform(0, 2 * kPi);
  const double amp = o.sweep_amplitude_deg * kDegToRad;
  const double pitch = o.pitch_down_deg * kDegToRad;

  Realised out;
  out.truth.resize(count);
  out.walked_m.resize(count);
  out.length_m = length;
  PathCursor cursor(path);
  size_t e = 0;
  double wl = 0, wr = 0;
  bool first = true;
  for (size_t i = 0; i < count; ++i) {
    const double t = static_cast<double>(i) * dt;
    while (e + 1 < events.size() && t >= events[e + 1].t0) ++e;
    const Event& ev = events[e];
    double s = 0, speed_frac = 0;
    double look_weight = 0, look_yaw = 0;
    std::optional<double> pivot_heading;
    if (events.empty()) {
      s = 0;
    } else if (!ev.is_stop) {
      auto [ds, speed] = MoveProgress(ev.move, v, t - ev.t0);
      s = ev.move.s0 + ds;
      speed_frac = speed / v;
    } else {
      s = path.s[ev.stop.sample];
      const double u =
          ev.stop.duration_s > 0 ? (t - ev.t0) / ev.stop.duration_s : 1.0;
      if (ev.stop.kind == StopKind::kPivot) {
        pivot_heading = ev.stop.h_in + ev.stop.delta * Smoothstep(u);
      } else if (ev.stop.kind == StopKind::kLook) {
        look_weight = Smoothstep(u / 0.3) * Smoothstep((1 - u) / 0.3);
        const Vector2d d = ev.stop.look_at - path.xy[ev.stop.sample];
        look_yaw = std::atan2(d.y(), d.x());
      }
    }
    const PathPoint pp = cursor.At(s);
    const double heading = pivot_heading ? *pivot_heading : pp.heading;

    // Sweep toward the sides that have shelves.
    const double target_l = (pp.side & 1) ? 1.0 : 0.0;
    const double target_r = (pp.side & 2) ? 1.0 : 0.0;
    if (first) {
      wl = target_l, wr = target_r;
      first = false;
    } else {
      const double k = std::min(1.0, dt / kSideFilterS);
      wl += (target_l - wl) * k;
      wr += (target_r - wr) * k;
    }
    sweep_phase += 2 * kPi * dt / kSweepPeriodS;
    const double centre = 0.5 * (wl - wr);
    const double swing = 0.15 + 0.85 * wl * wr + 0.35 * std::abs(wl - wr);
    double yaw = heading + amp * (centre + swing * std::sin(sweep_phase)) +
                 1.0 * kDegToRad * yaw_noise(t);
    if (look_weight > 0) yaw += look_weight * Wrap(look_yaw - yaw);

    bob_phase += 2 * kPi * o.step_frequency_hz * speed_frac * dt;
    const double z =
        o.eye_height_m + o.bob_amplitude_m * speed_frac * std::sin(bob_phase);
    const double pitch_i = pitch + 2.0 * kDegToRad * pitch_noise(t);
    const double roll_i = 1.5 * kDegToRad * roll_noise(t);

    TimedPose& pose = out.truth[i];
    pose.timestamp_s = t;
    pose.world_T_camera.setIdentity();
    pose.world_T_camera.linear() = CameraRotation(yaw, pitch_i, roll_i);
    pose.world_T_camera.translation() = WorldFromPlan(pp.xy.x(), pp.xy.y(), z);
    out.walked_m[i] = s;
  }
  return out;
}

// --- Coverage: is every shelf face seen from close by? ----------------------

bool FaceSeen(const scenes::ShelfFace& face,
              const std::vector<TimedPose>& poses,
              double coverage_m) {
  const double len = (face.b - face.a).norm();
  const int n = std::max(2, static_cast<int>(std::ceil(len / 0.1)) + 1);
  const Vector2d lo = face.a.cwiseMin(face.b).array() - coverage_m;
  const Vector2d hi = face.a.cwiseMax(face.b).array() + coverage_m;
  const double cos_half = std::cos(kViewHalfAngleRad);
  for (size_t i = 0; i < poses.size(); i += 2) {
    const Vector3d p = poses[i].world_T_camera.translation();
    const Vector2d pp(p.x(), -p.z());
    if ((pp.array() < lo.array()).any() || (pp.array() > hi.array()).any())
      continue;
    const Vector3d z = poses[i].world_T_camera.linear().col(2);
    Vector2d f(z.x(), -z.z());
    if (f.norm() < 1e-9) continue;
    f.normalize();
    for (int k = 0; k < n; ++k) {
      const Vector2d q = face.a + (face.b - face.a) * (double(k) / (n - 1));
      const Vector2d v = q - pp;
      const double d = v.norm();
      if (d > coverage_m || d < 1e-9 || face.normal.dot(-v) <= 0) continue;
      if (f.dot(v) / d >= cos_half) return true;
    }
  }
  return false;
}

double ClearanceAt(const scenes::Scene& scene, const Vector2d& p) {
  double c = std::numeric_limits<double>::infinity();
  for (const auto& fx : scene.fixtures) {
    const Vector2d d =
        (fx.min_m - p).cwiseMax(p - fx.max_m).cwiseMax(Vector2d::Zero());
    const bool inside = (p.array() >= fx.min_m.array()).all() &&
                        (p.array() <= fx.max_m.array()).all();
    c = std::min(c, inside ? 0.0 : d.norm());
  }
  const Vector2d lo = scene.min_m(), hi = scene.max_m();
  c = std::min(
      {c, p.x() - lo.x(), hi.x() - p.x(), p.y() - lo.y(), hi.y() - p.y()});
  return c;
}

bool SegmentClear(const scenes::Scene& scene,
                  const Vector2d& a,
                  const Vector2d& b) {
  const int n =
      std::max(2, static_cast<int>(std::ceil((b - a).norm() / 0.05)) + 1);
  for (int k = 0; k < n; ++k) {
    if (ClearanceAt(scene, a + (b - a) * (double(k) / (n - 1))) < kClearanceM)
      return false;
  }
  return true;
}

// Adds a scan stop (and, when the route passes too far, an out-and-back
// detour) for a face the walk missed. Returns false when nothing can be done.
bool FixFace(const scenes::ShelfFace& face,
             const scenes::Scene& scene,
             double coverage_m,
             std::vector<Vector2d>& pts,
             std::vector<VertexLook>& looks) {
  struct Candidate {
    double d;
    size_t seg;
    Vector2d q, c;
  };
  std::vector<Candidate> candidates;
  double best = std::numeric_limits<double>::infinity();
  size_t best_seg = 0;
  Vector2d best_q = pts.front(), best_c = face.a;
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const double len = (pts[i + 1] - pts[i]).norm();
    const int n = std::max(2, static_cast<int>(std::ceil(len / 0.1)) + 1);
    for (int k = 0; k < n; ++k) {
      const Vector2d q = pts[i] + (pts[i + 1] - pts[i]) * (double(k) / (n - 1));
      const Vector2d c = ClosestOnSegment(face.a, face.b, q);
      const double d = (q - c).norm();
      if (face.normal.dot(q - c) <= 0.05) continue;
      candidates.push_back({d, i, q, c});
      best = std::min(best, d);
    }
  }
  if (!std::isfinite(best)) return false;
  // Of the (near-)closest route points, the one across from the face's middle.
  const Vector2d mid = 0.5 * (face.a + face.b);
  double best_off = std::numeric_limits<double>::infinity();
  for (const Candidate& c : candidates) {
    if (c.d > best + 0.05) continue;
    const double off = (c.c - mid).norm();
    if (off < best_off)
      best_off = off, best_seg = c.seg, best_q = c.q, best_c = c.c;
  }
  auto shift_looks = [&](size_t at, size_t by) {
    for (VertexLook& l : looks)
      if (l.vertex >= at) l.vertex += by;
  };
  const Vector2d view = best_c + face.normal * std::min(1.0, 0.6 * coverage_m);
  const bool detour = best > 0.9 * coverage_m;
  if (detour && !SegmentClear(scene, best_q, view)) return false;
  // The route vertex at best_q (inserted unless one is already there).
  size_t v = best_seg + 1;
  if ((best_q - pts[best_seg]).norm() < 0.05) {
    v = best_seg;
  } else if ((best_q - pts[best_seg + 1]).norm() >= 0.05) {
    pts.insert(pts.begin() + static_cast<long>(v), best_q);
    shift_looks(v, 1);
  }
  if (!detour) {
    // Stand at the nearest point of the route and turn toward the face.
    looks.push_back({v, mid});
    return true;
  }
  // Out to a viewpoint in front of the face and back.
  const Vector2d back = pts[v];
  pts.insert(pts.begin() + static_cast<long>(v + 1), {view, back});
  shift_looks(v + 1, 2);
  looks.push_back({v + 1, mid});
  return true;
}

// Odometry: drift ∘ truth, the drift a random walk with distance (translation)
// and a slowly varying yaw rate about world +y, both about the start.
// Relocalisation events (rate > 0) scale the drift state (yaw offset and
// translation offset) by 1 − fraction; increments after an event add to the
// reduced state. That state is the raw drift minus what the events removed,
// so between events the odometry is as continuous as without them.
std::vector<TimedPose> ApplyDrift(const Realised& walk,
                                  const TrajectoryOptions& o,
                                  Rng rng) {
  if (o.drift_translation_fraction == 0 && o.drift_yaw_deg_per_min == 0)
    return walk.truth;
  std::vector<TimedPose> odo = walk.truth;
  if (walk.truth.empty()) return odo;
  const double length = walk.length_m;
  // Per-metre random walk around a bias direction, scaled to the end target.
  Rng trng = rng.Fork("translation");
  const int knots = static_cast<int>(std::ceil(length)) + 2;
  const double bias_angle = trng.Uniform(0, 2 * kPi);
  const Vector3d bias(
      std::cos(bias_angle), 0.1 * trng.Normal(), std::sin(bias_angle));
  std::vector<Vector3d> walk_knots(static_cast<size_t>(knots),
                                   Vector3d::Zero());
  for (int k = 1; k < knots; ++k) {
    const Vector3d noise(trng.Normal(), 0.3 * trng.Normal(), trng.Normal());
    walk_knots[static_cast<size_t>(k)] =
        walk_knots[static_cast<size_t>(k - 1)] + bias + noise;
  }
  auto at = [&](double d) -> Vector3d {
    const double u = std::clamp(d, 0.0, static_cast<double>(knots - 1));
    const int k = std::min(static_cast<int>(u), knots - 2);
    const double t = u - k;
    return (1 - t) * walk_knots[static_cast<size_t>(k)] +
           t * walk_knots[static_cast<size_t>(k + 1)];
  };
  const double end_norm = at(length).norm();
  const double target =
      o.drift_translation_fraction * length * trng.Uniform(0.8, 1.2);
  const double scale = end_norm > 1e-9 ? target / end_norm : 0.0;

  Rng yrng = rng.Fork("yaw");
  const double sign = yrng.Bernoulli(0.5) ? 1.0 : -1.0;
  const double rate = sign * o.drift_yaw_deg_per_min * kDegToRad / 60.0;
  const double duration = walk.truth.back().timestamp_s;
  const SmoothNoise rate_noise(yrng.Fork("rate"), 30.0, duration + 60);
  const Vector3d p0 = walk.truth.front().world_T_camera.translation();

  // Relocalisation: its own stream, so that the streams above (and with rate 0
  // the odometry, computed by the branch without it) do not change.
  const bool relocalize = o.relocalization_rate_per_min > 0;
  Rng rrng = rng.Fork("relocalization");
  const double events_per_s = o.relocalization_rate_per_min / 60.0;
  auto next_interval = [&] {
    return -std::log(1.0 - rrng.Uniform()) / events_per_s;  // exponential
  };
  double next_event_s = relocalize ? next_interval() : 0.0;
  double removed_yaw = 0;  // drift removed by events
  Vector3d removed_m = Vector3d::Zero();

  double yaw = 0;
  for (size_t i = 0; i < odo.size(); ++i) {
    if (i > 0) {
      const double dt =
          walk.truth[i].timestamp_s - walk.truth[i - 1].timestamp_s;
      yaw += rate * (1.0 + 0.4 * rate_noise(walk.truth[i].timestamp_s)) * dt;
    }
    const Eigen::Isometry3d& t = walk.truth[i].world_T_camera;
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    if (!relocalize) {
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(yaw, Vector3d::UnitY()).toRotationMatrix();
      d.linear() = r * t.linear();
      d.translation() =
          r * (t.translation() - p0) + p0 + scale * at(walk.walked_m[i]);
    } else {
      const Vector3d offset_m = scale * at(walk.walked_m[i]);
      // Every event up to this pose (the first pose has no drift to remove).
      while (i > 0 && next_event_s <= walk.truth[i].timestamp_s) {
        const double f = o.relocalization_correction_fraction;
        removed_yaw += f * (yaw - removed_yaw);
        removed_m += f * (offset_m - removed_m);
        next_event_s += next_interval();
      }
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(yaw - removed_yaw, Vector3d::UnitY())
              .toRotationMatrix();
      d.linear() = r * t.linear();
      d.translation() =
          r * (t.translation() - p0) + p0 + (offset_m - removed_m);
    }
    odo[i].world_T_camera = d;
  }
  return odo;
}

}  // namespace

Status TrajectoryOptions::Validate() const {
  return ValidateFields("trajectory", *this);
}

nlohmann::json ToJson(const TrajectoryOptions& o) {
  return nlohmann::json{
      {"pose_rate_hz", o.pose_rate_hz},
      {"frame_every", o.frame_every},
      {"target_duration_s", o.target_duration_s},
      {"min_speed_m_s", o.min_speed_m_s},
      {"max_speed_m_s", o.max_speed_m_s},
      {"eye_height_m", o.eye_height_m},
      {"bob_amplitude_m", o.bob_amplitude_m},
      {"step_frequency_hz", o.step_frequency_hz},
      {"pitch_down_deg", o.pitch_down_deg},
      {"sweep_amplitude_deg", o.sweep_amplitude_deg},
      {"coverage_distance_m", o.coverage_distance_m},
      {"drift_translation_fraction", o.drift_translation_fraction},
      {"drift_yaw_deg_per_min", o.drift_yaw_deg_per_min},
      {"relocalization_rate_per_min", o.relocalization_rate_per_min},
      {"relocalization_correction_fraction",
       o.relocalization_correction_fraction},
  };
}

Result<TrajectoryOptions> TrajectoryOptionsFromJson(const nlohmann::json& j,
                                                    const std::string& path) {
  TrajectoryOptions o;
  int64_t frame_every = o.frame_every;
  JsonReader r(j, path);
  r.Optional("pose_rate_hz", o.pose_rate_hz);
  r.Optional("frame_every", frame_every);
  r.Optional("target_duration_s", o.target_duration_s);
  r.Optional("min_speed_m_s", o.min_speed_m_s);
  r.Optional("max_speed_m_s", o.max_speed_m_s);
  r.Optional("eye_height_m", o.eye_height_m);
  r.Optional("bob_amplitude_m", o.bob_amplitude_m);
  r.Optional("step_frequency_hz", o.step_frequency_hz);
  r.Optional("pitch_down_deg", o.pitch_down_deg);
  r.Optional("sweep_amplitude_deg", o.sweep_amplitude_deg);
  r.Optional("coverage_distance_m", o.coverage_distance_m);
  r.Optional("drift_translation_fraction", o.drift_translation_fraction);
  r.Optional("drift_yaw_deg_per_min", o.drift_yaw_deg_per_min);
  r.Optional("relocalization_rate_per_min", o.relocalization_rate_per_min);
  r.Optional("relocalization_correction_fraction",
             o.relocalization_correction_fraction);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (frame_every < 1 || frame_every > 600) {
    return InvalidArgument(Field(path, "frame_every") + " = " +
                           std::to_string(frame_every) +
                           ": must be in [1, 600]");
  }
  o.frame_every = static_cast<int>(frame_every);
  GIST_RETURN_IF_ERROR(ValidateFields(path, o));
  return o;
}

Result<Trajectory> PlanScanWalk(const scenes::Scene& scene,
                                const TrajectoryOptions& options,
                                uint64_t seed) {
  GIST_RETURN_IF_ERROR(options.Validate());
  const Rng rng(seed);
  std::vector<Vector2d> pts = CleanRoute(RouteCoveringEdges(scene));
  std::vector<VertexLook> looks;
  Realised walk;
  // Plan, check every face is seen, fix the misses, plan again.
  constexpr int kFixRounds = 3;
  for (int round = 0; round <= kFixRounds; ++round) {
    const DensePath path =
        BuildDensePath(pts, looks, scene, options, rng.Fork("path"));
    walk = Realise(path, options, rng.Fork("walk"));
    if (round == kFixRounds) break;
    bool changed = false;
    for (const auto& fx : scene.fixtures) {
      for (const auto& face : fx.faces) {
        if (FaceSeen(face, walk.truth, options.coverage_distance_m)) continue;
        changed |=
            FixFace(face, scene, options.coverage_distance_m, pts, looks);
      }
    }
    if (!changed) break;
  }
  Trajectory out;
  out.odometry = ApplyDrift(walk, options, rng.Fork("drift"));
  out.truth = std::move(walk.truth);
  out.length_m = walk.length_m;
  return out;
}

std::vector<capture::ImuSample> ImuFromTrajectory(
    const std::vector<TimedPose>& truth) {
  const size_t n = truth.size();
  std::vector<capture::ImuSample> imu(n);
  if (n == 0) return imu;
  auto pos = [&](size_t i) -> Vector3d {
    return truth[i].world_T_camera.translation();
  };
  auto accel_at = [&](size_t i) -> Vector3d {  // central, i in [1, n-2]
    const double t0 = truth[i - 1].timestamp_s, t1 = truth[i].timestamp_s,
                 t2 = truth[i + 1].timestamp_s;
    if (t1 <= t0 || t2 <= t1) return Vector3d::Zero();
    const Vector3d v01 = (pos(i) - pos(i - 1)) / (t1 - t0);
    const Vector3d v12 = (pos(i + 1) - pos(i)) / (t2 - t1);
    return 2.0 * (v12 - v01) / (t2 - t0);
  };
  auto omega = [&](size_t a, size_t b) -> Vector3d {  // body rate over a→b
    const double dt = truth[b].timestamp_s - truth[a].timestamp_s;
    if (dt <= 0) return Vector3d::Zero();
    const Eigen::Matrix3d d = truth[a].world_T_camera.linear().transpose() *
                              truth[b].world_T_camera.linear();
    const Eigen::AngleAxisd aa(d);
    return aa.axis() * aa.angle() / dt;
  };
  const Vector3d up_specific(0, kGravity, 0);  // a − g with g = (0, −9.81, 0)
  for (size_t i = 0; i < n; ++i) {
    Vector3d a = Vector3d::Zero();
    if (n >= 3) a = accel_at(std::clamp<size_t>(i, 1, n - 2));
    const Eigen::Matrix3d r = truth[i].world_T_camera.linear();
    imu[i].timestamp_s = truth[i].timestamp_s;
    imu[i].accel_g = r.transpose() * (a + up_specific) / kGravity;
    if (n >= 2) {
      const size_t lo = i == 0 ? 0 : i - 1;
      const size_t hi = i + 1 == n ? n - 1 : i + 1;
      imu[i].gyro_rad_s = omega(lo, hi);
    }
  }
  return imu;
}

}  // namespace gist::generators
