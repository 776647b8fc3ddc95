#include "gist/metrics/follower.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/instructions/landmarks.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

using Eigen::Vector2d;

double Cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double SignedAngleDeg(const Vector2d& from, const Vector2d& to) {
  return std::atan2(Cross(from, to), from.dot(to)) * 180.0 / M_PI;
}

Vector2d Rotate(const Vector2d& v, double deg) {
  const double a = deg * M_PI / 180.0;
  return {std::cos(a) * v.x() - std::sin(a) * v.y(),
          std::sin(a) * v.x() + std::cos(a) * v.y()};
}

Vector2d CardinalVector(const std::string& dir) {
  double x = 0, y = 0;
  if (dir.find("north") != std::string::npos) y += 1;
  if (dir.find("south") != std::string::npos) y -= 1;
  if (dir.find("east") != std::string::npos) x += 1;
  if (dir.find("west") != std::string::npos) x -= 1;
  Vector2d v(x, y);
  return v.norm() > 0 ? Vector2d(v.normalized()) : Vector2d(0, 1);
}

struct Graph {
  std::vector<Vector2d> p;
  std::vector<std::vector<int>> nb;
  std::vector<std::pair<int, int>> edges;
  int entrance = -1;
};

Graph MakeGraph(const scenes::Scene& scene) {
  Graph g;
  std::map<int, int> idx;
  for (const auto& n : scene.aisle_graph.nodes) {
    idx[n.id] = static_cast<int>(g.p.size());
    if (n.kind == "entrance" && g.entrance < 0)
      g.entrance = static_cast<int>(g.p.size());
    g.p.push_back(n.p_m);
  }
  g.nb.resize(g.p.size());
  for (const auto& e : scene.aisle_graph.edges) {
    auto a = idx.find(e.a), b = idx.find(e.b);
    if (a == idx.end() || b == idx.end() || a->second == b->second) continue;
    g.nb[a->second].push_back(b->second);
    g.nb[b->second].push_back(a->second);
    g.edges.emplace_back(a->second, b->second);
  }
  return g;
}

// Distance from p to the edge e, and whether it is the nearest edge.
double EdgeDistance(const Graph& g, int e, const Vector2d& q) {
  const Vector2d a = g.p[g.edges[e].first], b = g.p[g.edges[e].second];
  const Vector2d d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((q - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - q).norm();
}

int NearestEdge(const Graph& g, const Vector2d& q) {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const double d = EdgeDistance(g, static_cast<int>(e), q);
    if (d < bd) {
      bd = d;
      best = static_cast<int>(e);
    }
  }
  return best;
}

// On the edge a→b at s metres from a, heading along it (a == b at a node
// with a free heading).
struct Walker {
  int a = 0, b = 0;
  double s = 0.0;
  Vector2d u = Vector2d(0, 1);
  double walked = 0.0;
  std::vector<Vector2d> path;
};

double Len(const Graph& g, const Walker& w) {
  return (g.p[w.b] - g.p[w.a]).norm();
}
Vector2d Pos(const Graph& g, const Walker& w) {
  const double len = Len(g, w);
  if (len < 1e-9) return g.p[w.b];
  return g.p[w.a] + (g.p[w.b] - g.p[w.a]) * (w.s / len);
}
bool AtNode(const Graph& g, const Walker& w) { return w.s >= Len(g, w) - 1e-9; }

// Non-reversing branches at the walker's node with their signed angle.
std::vector<std::pair<int, double>> Branches(const Graph& g, const Walker& w) {
  std::vector<std::pair<int, double>> out;
  for (int n : g.nb[w.b]) {
    const Vector2d d = g.p[n] - g.p[w.b];
    if (d.norm() < 1e-9) continue;
    const double ang = SignedAngleDeg(w.u, d.normalized());
    if (std::abs(ang) > 150.0) continue;
    out.emplace_back(n, ang);
  }
  return out;
}

void Enter(const Graph& g, Walker& w, int next) {
  w.a = w.b;
  w.b = next;
  w.s = 0.0;
  const Vector2d d = g.p[w.b] - g.p[w.a];
  if (d.norm() > 1e-9) w.u = d.normalized();
}

// The straight continuation (|angle| < 35°), −1 when none.
int Straight(const Graph& g, const Walker& w) {
  int best = -1;
  double ba = 35.0;
  for (auto [n, ang] : Branches(g, w))
    if (std::abs(ang) < ba) {
      ba = std::abs(ang);
      best = n;
    }
  return best;
}

// Walks `d` metres forward: straight through junctions (with p_straight,
// else a random other branch), around corners with a single way on; stops
// early at a dead end.
void Forward(const Graph& g, Walker& w, double d, double p_straight, Rng& rng) {
  while (d > 1e-9) {
    const double rem = Len(g, w) - w.s;
    if (d < rem) {
      w.s += d;
      w.walked += d;
      w.path.push_back(Pos(g, w));
      return;
    }
    w.s = Len(g, w);
    w.walked += rem;
    d -= rem;
    w.path.push_back(g.p[w.b]);
    auto br = Branches(g, w);
    if (br.empty()) return;
    const int st = Straight(g, w);
    int next;
    if (st >= 0 && (br.size() == 1 || rng.Bernoulli(p_straight))) {
      next = st;
    } else if (br.size() == 1) {
      next = br[0].first;
    } else {
      std::vector<int> others;
      for (auto [n, ang] : br)
        if (n != st) others.push_back(n);
      next = others[static_cast<size_t>(
          rng.UniformInt(0, static_cast<int64_t>(others.size()) - 1))];
    }
    Enter(g, w, next);
  }
}

// A junction ahead on the straight run with a branch to one side.
struct Opening {
  double along_m = 0.0;  // from the walker's position
  Walker at;             // the walker arrived at the junction
  int branch = -1;       // the neighbour nearest a 90° turn
  int hops = 0;          // straight edges entered from the walker to it
  // Every branch on the side with its signed angle (turn magnitude).
  std::vector<std::pair<int, double>> side_branches;
};

std::vector<Opening> ScanOpenings(const Graph& g,
                                  const Walker& w0,
                                  const std::string& side,
                                  double max_m) {
  std::vector<Opening> out;
  Walker w = w0;
  double along = 0.0;
  int hops = 0;
  if (!AtNode(g, w)) {
    along = Len(g, w) - w.s;
    w.walked += along;
    w.s = Len(g, w);
    w.path.push_back(g.p[w.b]);
  }
  for (int guard = 0; guard < 200 && along <= max_m; ++guard) {
    int best = -1;
    double best_dev = 1e9;
    std::vector<std::pair<int, double>> side_branches;
    for (auto [n, ang] : Branches(g, w)) {
      const bool ok = side == "left"    ? (ang > 35.0)
                      : side == "right" ? (ang < -35.0)
                                        : false;
      if (!ok) continue;
      side_branches.emplace_back(n, ang);
      if (std::abs(std::abs(ang) - 90.0) < best_dev) {
        best_dev = std::abs(std::abs(ang) - 90.0);
        best = n;
      }
    }
    if (best >= 0)
      out.push_back({along, w, best, hops, std::move(side_branches)});
    const int st = Straight(g, w);
    if (st < 0) break;
    const double len = (g.p[st] - g.p[w.b]).norm();
    Enter(g, w, st);
    w.s = len;
    w.walked += len;
    along += len;
    ++hops;
    w.path.push_back(g.p[w.b]);
  }
  return out;
}

// Walks ahead looking for `target` (the person knows what they are looking
// for): one recognition attempt (p = recognition) when it first comes within
// r_vis in line of sight; recognised, the person walks on to the closest
// approach on that edge and stops there. Without a budget the walk is the
// straight run ahead (a stop with no distance: "the X is on your left");
// with one (the perceived distance of the stop's walk) it goes as Forward
// does, around corners with a single way on, and ends where the budget does
// when the target was not recognised.
void SearchAlongRun(const Graph& g,
                    Walker& w,
                    const Vector2d& target,
                    const TruthStore& truth,
                    const FollowerParams& prm,
                    double p_straight,
                    Rng& rng,
                    std::optional<double> budget_m = std::nullopt) {
  bool tried = false;
  double walked = 0.0;
  for (int guard = 0; guard < 4000; ++guard) {
    const Vector2d q = Pos(g, w);
    const double d = (q - target).norm();
    if (d <= prm.recognition_radius_m && !tried &&
        (!truth.grid ||
         instructions::LineOfSight(
             *truth.grid, q, target, prm.sight_end_tolerance_m))) {
      tried = true;
      if (rng.Bernoulli(prm.recognition)) {
        // Walk on to the closest approach along this edge.
        const Vector2d e = g.p[w.b] - g.p[w.a];
        const double len = e.norm();
        if (len > 1e-9) {
          const double t =
              std::clamp((target - g.p[w.a]).dot(e / len), w.s, len);
          w.walked += t - w.s;
          w.s = t;
        }
        w.path.push_back(Pos(g, w));
        return;
      }
    }
    if (budget_m && walked >= *budget_m - 1e-9) {
      w.path.push_back(q);
      return;
    }
    const double rem = Len(g, w) - w.s;
    if (rem > 1e-9) {
      double step = std::min(0.5, rem);
      if (budget_m) step = std::min(step, *budget_m - walked);
      w.s += step;
      w.walked += step;
      walked += step;
      continue;
    }
    w.path.push_back(g.p[w.b]);
    const auto br = Branches(g, w);
    int next = Straight(g, w);
    if (next >= 0 && br.size() > 1 && !rng.Bernoulli(p_straight)) {
      // A junction the text says nothing about: another branch.
      std::vector<int> others;
      for (auto [n, ang] : br)
        if (n != next) others.push_back(n);
      next = others[static_cast<size_t>(
          rng.UniformInt(0, static_cast<int64_t>(others.size()) - 1))];
    }
    if (next < 0 && budget_m && br.size() == 1) next = br[0].first;
    if (next < 0) return;
    Enter(g, w, next);
  }
}

}  // namespace

const std::vector<std::string>& FollowerPersonas() {
  static const std::vector<std::string> k = {
      "sighted_typical", "sighted_poor_sod", "low_vision", "blind_cane"};
  return k;
}

Result<FollowerParams> ApplyPersona(FollowerParams p,
                                    std::string_view persona) {
  if (persona == "sighted_typical") return p;
  if (persona == "sighted_poor_sod") {
    p.distance_sigma = 0.30;
    p.heading_known = 0.2;
    p.left_right_slip = 0.04;
    return p;
  }
  if (persona == "low_vision") {
    p.recognition_radius_m = 1.0;
    p.visual_landmark_usable = 0.5;
    return p;
  }
  if (persona == "blind_cane") {
    p.recognition = 0.3;
    p.recognition_radius_m = 1.0;
    p.opening_detection = 0.92;
    p.visual_landmark_usable = 0.0;
    return p;
  }
  std::string known;
  for (const std::string& k : FollowerPersonas())
    known += (known.empty() ? "" : ", ") + k;
  return InvalidArgument(StrFormat("follower persona \"%.*s\": unknown (%s)",
                                   static_cast<int>(persona.size()),
                                   persona.data(),
                                   known.c_str()));
}

Status FollowerParams::Validate() const {
  auto prob = [](const char* n, double v) -> Status {
    if (v >= 0.0 && v <= 1.0) return Ok();
    return InvalidArgument(
        StrFormat("follower.%s = %g: must be in [0, 1]", n, v));
  };
  auto range = [](const char* n, double v, double lo, double hi) -> Status {
    if (v >= lo && v <= hi) return Ok();
    return InvalidArgument(
        StrFormat("follower.%s = %g: must be in [%g, %g]", n, v, lo, hi));
  };
  GIST_RETURN_IF_ERROR(prob("opening_detection", opening_detection));
  GIST_RETURN_IF_ERROR(prob("count_error", count_error));
  GIST_RETURN_IF_ERROR(prob("left_right_slip", left_right_slip));
  GIST_RETURN_IF_ERROR(prob("heading_known", heading_known));
  GIST_RETURN_IF_ERROR(prob("recognition", recognition));
  GIST_RETURN_IF_ERROR(prob("transient_present", transient_present));
  GIST_RETURN_IF_ERROR(prob("visual_landmark_usable", visual_landmark_usable));
  GIST_RETURN_IF_ERROR(prob("close_turn_miss", close_turn_miss));
  GIST_RETURN_IF_ERROR(
      prob("straight_at_silent_junction", straight_at_silent_junction));
  GIST_RETURN_IF_ERROR(prob("forget_base", forget_base));
  GIST_RETURN_IF_ERROR(prob("forget_slope", forget_slope));
  GIST_RETURN_IF_ERROR(range("distance_sigma", distance_sigma, 0, 2));
  GIST_RETURN_IF_ERROR(range("person_scale_sigma", person_scale_sigma, 0, 2));
  GIST_RETURN_IF_ERROR(
      range("imperial_extra_sigma", imperial_extra_sigma, 0, 2));
  GIST_RETURN_IF_ERROR(
      range("step_length_mean_m", step_length_mean_m, 0.3, 1.2));
  GIST_RETURN_IF_ERROR(
      range("step_length_sigma_m", step_length_sigma_m, 0, 0.5));
  GIST_RETURN_IF_ERROR(range("step_count_cv", step_count_cv, 0, 1));
  GIST_RETURN_IF_ERROR(range("heading_sigma_deg", heading_sigma_deg, 0, 180));
  GIST_RETURN_IF_ERROR(
      range("turn_overshoot_mean_deg", turn_overshoot_mean_deg, -90, 90));
  GIST_RETURN_IF_ERROR(
      range("turn_overshoot_sigma_deg", turn_overshoot_sigma_deg, 0, 90));
  GIST_RETURN_IF_ERROR(
      range("close_turn_distance_m", close_turn_distance_m, 0, 50));
  GIST_RETURN_IF_ERROR(
      range("sight_end_tolerance_m", sight_end_tolerance_m, 0, 5));
  if (!(success_radius_m > 0) || !(r2r_radius_m > 0) ||
      !(ndtw_threshold_m > 0) || !(resample_m > 0) ||
      !(recognition_radius_m > 0))
    return InvalidArgument(
        "follower: radii, thresholds and resample_m must be > 0");
  if (forget_free_steps < 0)
    return InvalidArgument("follower.forget_free_steps: must be >= 0");
  if (trials < 1 || trials > 100000)
    return InvalidArgument(
        StrFormat("follower.trials = %d: must be in [1, 100000]", trials));
  return Ok();
}

nlohmann::json ToJson(const FollowerParams& p) {
  return {{"distance_sigma", p.distance_sigma},
          {"person_scale_sigma", p.person_scale_sigma},
          {"imperial_extra_sigma", p.imperial_extra_sigma},
          {"step_length_mean_m", p.step_length_mean_m},
          {"step_length_sigma_m", p.step_length_sigma_m},
          {"step_count_cv", p.step_count_cv},
          {"opening_detection", p.opening_detection},
          {"count_error", p.count_error},
          {"left_right_slip", p.left_right_slip},
          {"heading_known", p.heading_known},
          {"heading_sigma_deg", p.heading_sigma_deg},
          {"turn_overshoot_mean_deg", p.turn_overshoot_mean_deg},
          {"turn_overshoot_sigma_deg", p.turn_overshoot_sigma_deg},
          {"close_turn_distance_m", p.close_turn_distance_m},
          {"close_turn_miss", p.close_turn_miss},
          {"recognition", p.recognition},
          {"recognition_radius_m", p.recognition_radius_m},
          {"sight_end_tolerance_m", p.sight_end_tolerance_m},
          {"transient_present", p.transient_present},
          {"visual_landmark_usable", p.visual_landmark_usable},
          {"straight_at_silent_junction", p.straight_at_silent_junction},
          {"forget_base", p.forget_base},
          {"forget_slope", p.forget_slope},
          {"forget_free_steps", p.forget_free_steps},
          {"success_radius_m", p.success_radius_m},
          {"r2r_radius_m", p.r2r_radius_m},
          {"ndtw_threshold_m", p.ndtw_threshold_m},
          {"resample_m", p.resample_m},
          {"trials", p.trials},
          {"seed", p.seed}};
}

Result<FollowerParams> FollowerParamsFromJson(const nlohmann::json& j,
                                              std::string_view source) {
  FollowerParams p;
  JsonReader r(j, std::string(source));
  r.Optional("distance_sigma", p.distance_sigma);
  r.Optional("person_scale_sigma", p.person_scale_sigma);
  r.Optional("imperial_extra_sigma", p.imperial_extra_sigma);
  r.Optional("step_length_mean_m", p.step_length_mean_m);
  r.Optional("step_length_sigma_m", p.step_length_sigma_m);
  r.Optional("step_count_cv", p.step_count_cv);
  r.Optional("opening_detection", p.opening_detection);
  r.Optional("count_error", p.count_error);
  r.Optional("left_right_slip", p.left_right_slip);
  r.Optional("heading_known", p.heading_known);
  r.Optional("heading_sigma_deg", p.heading_sigma_deg);
  r.Optional("turn_overshoot_mean_deg", p.turn_overshoot_mean_deg);
  r.Optional("turn_overshoot_sigma_deg", p.turn_overshoot_sigma_deg);
  r.Optional("close_turn_distance_m", p.close_turn_distance_m);
  r.Optional("close_turn_miss", p.close_turn_miss);
  r.Optional("recognition", p.recognition);
  r.Optional("recognition_radius_m", p.recognition_radius_m);
  r.Optional("sight_end_tolerance_m", p.sight_end_tolerance_m);
  r.Optional("transient_present", p.transient_present);
  r.Optional("visual_landmark_usable", p.visual_landmark_usable);
  r.Optional("straight_at_silent_junction", p.straight_at_silent_junction);
  r.Optional("forget_base", p.forget_base);
  r.Optional("forget_slope", p.forget_slope);
  r.Optional("forget_free_steps", p.forget_free_steps);
  r.Optional("success_radius_m", p.success_radius_m);
  r.Optional("r2r_radius_m", p.r2r_radius_m);
  r.Optional("ndtw_threshold_m", p.ndtw_threshold_m);
  r.Optional("resample_m", p.resample_m);
  r.Optional("trials", p.trials);
  r.Optional("seed", p.seed);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = p.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return p;
}

std::string FollowerConfigHash() {
  nlohmann::json all = {{"defaults", ToJson(FollowerParams{})}};
  for (const std::string& name : FollowerPersonas()) {
    auto p = ApplyPersona(FollowerParams{}, name);
    all["personas"][name] = p ? ToJson(*p) : nlohmann::json(nullptr);
  }
  return StrFormat("%016llx",
                   static_cast<unsigned long long>(SeedOf(all.dump())));
}

std::vector<Vector2d> Resample(const std::vector<Vector2d>& p,
                               double spacing_m) {
  std::vector<Vector2d> out;
  if (p.empty()) return out;
  out.push_back(p[0]);
  double carry = 0.0;  // distance walked since the last sample
  for (size_t i = 1; i < p.size(); ++i) {
    const Vector2d d = p[i] - p[i - 1];
    const double len = d.norm();
    if (len < 1e-12) continue;
    double t = spacing_m - carry;
    while (t <= len + 1e-12) {
      out.push_back(p[i - 1] + d * (t / len));
      t += spacing_m;
    }
    carry = len - (t - spacing_m);
  }
  if ((out.back() - p.back()).norm() > 1e-9) out.push_back(p.back());
  return out;
}

double Dtw(const std::vector<Vector2d>& p, const std::vector<Vector2d>& r) {
  const size_t n = p.size(), m = r.size();
  if (n == 0 || m == 0) return std::numeric_limits<double>::infinity();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(m + 1, kInf), cur(m + 1, kInf);
  prev[0] = 0.0;
  for (size_t i = 1; i <= n; ++i) {
    cur[0] = kInf;
    for (size_t j = 1; j <= m; ++j)
      cur[j] = (p[i - 1] - r[j - 1]).norm() +
               std::min({prev[j], cur[j - 1], prev[j - 1]});
    std::swap(prev, cur);
  }
  return prev[m];
}

double Ndtw(const std::vector<Vector2d>& p,
            const std::vector<Vector2d>& r,
            double threshold_m) {
  if (p.empty() || r.empty()) return 0.0;
  return std::exp(-Dtw(p, r) / (static_cast<double>(r.size()) * threshold_m));
}

double Cls(const std::vector<Vector2d>& p,
           const std::vector<Vector2d>& r,
           double threshold_m) {
  // (prediction, reference), as r4r's cls.py __call__; its doctest passes
  // them swapped (research note §1.2).
  if (p.empty() || r.empty()) return 0.0;
  auto length = [](const std::vector<Vector2d>& v) {
    double l = 0.0;
    for (size_t i = 1; i < v.size(); ++i) l += (v[i] - v[i - 1]).norm();
    return l;
  };
  double pc = 0.0;
  for (const Vector2d& q : r) {
    double best = std::numeric_limits<double>::infinity();
    for (const Vector2d& x : p) best = std::min(best, (q - x).norm());
    pc += std::exp(-best / threshold_m);
  }
  pc /= static_cast<double>(r.size());
  const double epl = pc * length(r);
  const double den = epl + std::abs(epl - length(p));
  const double ls = den > 0 ? epl / den : 0.0;
  return pc * ls;
}

double Spl(bool success, double shortest_m, double walked_m) {
  if (!success) return 0.0;
  const double den = std::max(walked_m, shortest_m);
  return den > 0 ? shortest_m / den : 1.0;
}

FollowOutcome Follow(const FollowTask& task,
                     const TruthStore& truth,
                     const FollowerParams& prm) {
  FollowOutcome out;
  if (!truth.scene) return out;
  const Graph g = MakeGraph(*truth.scene);
  if (g.p.empty()) return out;
  int start = g.entrance;
  if (start < 0 || (g.p[start] - task.start.p_m).norm() > 1.0) {
    double bd = 1e18;
    for (size_t n = 0; n < g.p.size(); ++n) {
      const double d = (g.p[n] - task.start.p_m).squaredNorm();
      if (d < bd) {
        bd = d;
        start = static_cast<int>(n);
      }
    }
  }
  const Vector2d goal = task.route.goal_m;
  const int goal_edge = NearestEdge(g, goal);
  const std::vector<Vector2d> ref = Resample(
      task.route.polyline_m.empty() ? std::vector<Vector2d>{g.p[start], goal}
                                    : task.route.polyline_m,
      prm.resample_m);
  const std::vector<Step>& steps = task.instruction.steps;
  const int n_steps = static_cast<int>(steps.size());
  const double p_forget = std::min(
      1.0,
      prm.forget_base +
          prm.forget_slope * std::max(0, n_steps - prm.forget_free_steps));
  const Rng root = Rng(prm.seed).Fork(task.task_seed);
  double sum_s3 = 0, sum_osr = 0, sum_spl = 0, sum_ndtw = 0, sum_sdtw = 0,
         sum_cls = 0, sum_ne = 0, sum_nostop = 0;
  // "Then stop. The X is on your left, in the Y section": a stop and the
  // stop sentences right after it (with what they mention besides the X)
  // are one stop, which names the target when any of them does. A turn or a
  // stated walk ends the run.
  std::vector<bool> stop_names_target(steps.size(), false);
  for (int i = 0; i < n_steps; ++i) {
    if (steps[i].kind != StepKind::kStop) continue;
    bool names = steps[i].names_target;
    for (int k = i + 1; k < n_steps && !names; ++k) {
      const Step& n = steps[k];
      if (n.kind == StepKind::kTurn ||
          (n.kind == StepKind::kMove &&
           (n.distance_m || n.ordinal > 0 || n.frame != DirFrame::kNone)))
        break;
      names = n.kind == StepKind::kStop && n.names_target;
    }
    stop_names_target[i] = names;
  }
  // Decision points of the truth route: where the text meant its turns
  // (where a transient landmark it names stood when the text was written).
  std::vector<Vector2d> decision_points;
  for (const auto& seg : task.route.segments)
    if (!seg.turn.empty()) decision_points.push_back(seg.start_m);
  // A stated walk not yet executed.
  struct Walk {
    double m = 0.0;
    DistanceUnit unit = DistanceUnit::kNone;
    double count = 0.0;
    bool says_direction = false;  // "straight", "forward", "ahead"
  };
  auto walk_of = [](const Step& s) {
    Walk k;
    k.m = s.distance_m.value_or(0.0);
    k.unit = s.distance_unit;
    k.count = s.distance_count;
    k.says_direction = s.frame == DirFrame::kEgo && s.dir == "straight";
    return k;
  };
  auto p_silent = [&](bool says_direction) {
    return says_direction ? 1.0 : prm.straight_at_silent_junction;
  };
  for (int trial = 0; trial < prm.trials; ++trial) {
    Rng rng = root.Fork(static_cast<uint64_t>(trial));
    const double person = std::exp(rng.Normal(0.0, prm.person_scale_sigma));
    const double step_m = std::clamp(
        rng.Normal(prm.step_length_mean_m, prm.step_length_sigma_m), 0.3, 1.2);
    auto perceive = [&](const Walk& k) {
      if (k.unit == DistanceUnit::kSteps && k.count > 0)
        return k.count * step_m *
               std::max(0.0, 1.0 + rng.Normal(0.0, prm.step_count_cv));
      const double sigma =
          prm.distance_sigma +
          (k.unit == DistanceUnit::kImperial ? prm.imperial_extra_sigma : 0.0);
      return k.m * person * std::exp(rng.Normal(0.0, sigma));
    };
    Walker w;
    w.a = w.b = start;
    w.s = 0.0;
    w.u = Vector2d(std::cos(task.start.yaw_rad), std::sin(task.start.yaw_rad));
    w.path.push_back(g.p[start]);
    bool stopped = false;
    std::optional<Walk> pending;
    std::vector<Mention> pending_marks;
    std::optional<double> last_turn_walked;  // odometer at the last turn
    auto flush_pending = [&] {
      if (pending)
        Forward(
            g, w, perceive(*pending), p_silent(pending->says_direction), rng);
      pending.reset();
      pending_marks.clear();
    };
    for (int i = 0; i < n_steps && !stopped; ++i) {
      const Step& s = steps[i];
      if (rng.Bernoulli(p_forget)) continue;
      if (s.kind == StepKind::kMove) {
        // A cardinal direction: pick the branch nearest it if the heading is
        // known, else guess.
        if (s.frame == DirFrame::kAllo || s.frame == DirFrame::kStoreRel) {
          flush_pending();
          Walker probe = w;
          if (!AtNode(g, probe))
            Forward(g, probe, Len(g, probe) - probe.s, 1.0, rng);
          std::vector<int> opts;
          for (int n : g.nb[probe.b]) opts.push_back(n);
          if (!opts.empty()) {
            int pick = -1;
            if (s.frame == DirFrame::kAllo &&
                rng.Bernoulli(prm.heading_known)) {
              const Vector2d want =
                  Rotate(CardinalVector(s.dir),
                         rng.Normal(0.0, prm.heading_sigma_deg));
              double best = -2;
              for (int n : opts) {
                const double c = (g.p[n] - g.p[probe.b]).normalized().dot(want);
                if (c > best) {
                  best = c;
                  pick = n;
                }
              }
            } else {
              pick = opts[static_cast<size_t>(
                  rng.UniformInt(0, static_cast<int64_t>(opts.size()) - 1))];
            }
            w = probe;
            Enter(g, w, pick);
          }
        }
        if (pending) flush_pending();
        if (s.distance_m) pending = walk_of(s);
        pending_marks = s.landmarks;
        // A walk without a distance or a following turn ends at the next
        // junction (MARCO's "travel until"), unless a turn or a stop with
        // the target follows and takes it as its locator.
        const bool next_consumes =
            i + 1 < n_steps &&
            (steps[i + 1].kind == StepKind::kTurn || stop_names_target[i + 1]);
        if (!s.distance_m && !next_consumes) {
          Walker probe = w;
          auto left = ScanOpenings(g, probe, "left", 60.0);
          auto right = ScanOpenings(g, probe, "right", 60.0);
          double d = 1e9;
          for (auto* v : {&left, &right})
            for (const Opening& o : *v)
              if (o.along_m > 0.5) {
                d = std::min(d, o.along_m);
                break;
              }
          if (d < 1e9) {
            Forward(g, w, d, 1.0, rng);
          } else {
            Forward(g, w, 30.0, 1.0, rng);  // to the end of the aisle
          }
          pending_marks.clear();
        }
        continue;
      }
      if (s.kind == StepKind::kTurn) {
        std::string side = s.dir;
        if (s.frame == DirFrame::kAllo) {
          // A cardinal turn: resolved only when the heading is known.
          const Vector2d want = CardinalVector(s.dir);
          if (rng.Bernoulli(prm.heading_known)) {
            side = Cross(w.u, want) > 0 ? "left" : "right";
          } else {
            side = rng.Bernoulli(0.5) ? "left" : "right";
          }
        }
        if (side == "around") {
          flush_pending();
          std::swap(w.a, w.b);
          w.s = Len(g, w) - w.s;
          w.u = -w.u;
          last_turn_walked = w.walked;
          continue;
        }
        if (side != "left" && side != "right") continue;
        if (rng.Bernoulli(prm.left_right_slip))
          side = side == "left" ? "right" : "left";
        std::vector<Opening> all = ScanOpenings(g, w, side, 80.0);
        std::vector<Opening> seen;
        for (const Opening& o : all)
          if (rng.Bernoulli(prm.opening_detection)) seen.push_back(o);
        if (seen.empty()) {
          flush_pending();
          continue;
        }
        int pick = 0;
        std::vector<Mention> marks = pending_marks;
        for (const Mention& m : s.landmarks) marks.push_back(m);
        bool transient = false, category = false;
        for (const Mention& m : marks) {
          if (m.cls == MentionClass::kTransient ||
              m.cls == MentionClass::kVisual)
            transient = true;
          if (m.cls == MentionClass::kMapCategory) category = true;
        }
        const int ordinal = s.ordinal;
        if (ordinal > 0) {
          int idx = ordinal - 1;
          for (int k = 0; k < ordinal; ++k)
            if (rng.Bernoulli(prm.count_error))
              idx += rng.Bernoulli(0.7) ? 1 : -1;
          pick = std::clamp(idx, 0, static_cast<int>(seen.size()) - 1);
        } else if (pending) {
          const double want = perceive(*pending);
          double best = 1e18;
          for (size_t k = 0; k < seen.size(); ++k) {
            const double d = std::abs(seen[k].along_m - want);
            if (d < best) {
              best = d;
              pick = static_cast<int>(k);
            }
          }
        } else if (category) {
          // The first opening where a stated category is recognised.
          bool found = false;
          for (size_t k = 0; k < seen.size() && !found; ++k) {
            const Vector2d q = g.p[seen[k].at.b];
            for (const Mention& m : marks) {
              if (m.cls != MentionClass::kMapCategory) continue;
              for (const TruthPlacement& p : truth.placements) {
                const bool match =
                    (!m.category.empty() && p.category == m.category) ||
                    (!m.zone.empty() && p.zone == m.zone);
                if (match &&
                    (p.position_m - q).norm() <= prm.recognition_radius_m) {
                  if (rng.Bernoulli(prm.recognition)) {
                    pick = static_cast<int>(k);
                    found = true;
                  }
                  break;
                }
              }
              if (found) break;
            }
          }
        } else if (transient && rng.Bernoulli(prm.visual_landmark_usable)) {
          // The object is where the text says (at the opening nearest the
          // route's decision point) with p, else at a random opening. An
          // unusable one (a colour for a blind person) leaves the turn at
          // the first opening, as with no locator.
          if (rng.Bernoulli(prm.transient_present)) {
            double best = 2.0;
            for (size_t k = 0; k < seen.size(); ++k)
              for (const Vector2d& dp : decision_points) {
                const double d = (g.p[seen[k].at.b] - dp).norm();
                if (d < best) {
                  best = d;
                  pick = static_cast<int>(k);
                }
              }
          } else {
            pick = static_cast<int>(
                rng.UniformInt(0, static_cast<int64_t>(seen.size()) - 1));
          }
        }
        const Opening& o = seen[static_cast<size_t>(pick)];
        // On the way to the opening: the junctions before it are silent
        // unless the text counts them or names the walk's direction.
        const double p_way =
            ordinal > 0 ? 1.0
                        : p_silent(pending ? pending->says_direction : false);
        if (p_way < 1.0 && o.hops > 0) {
          Walker probe = w;
          if (!AtNode(g, probe)) {
            probe.walked += Len(g, probe) - probe.s;
            probe.s = Len(g, probe);
            probe.path.push_back(g.p[probe.b]);
          }
          bool strayed = false;
          for (int h = 0; h < o.hops && !strayed; ++h) {
            const auto br = Branches(g, probe);
            const int st = Straight(g, probe);
            if (st < 0) break;
            if (br.size() > 1 && !rng.Bernoulli(p_way)) {
              std::vector<int> others;
              for (auto [n, ang] : br)
                if (n != st) others.push_back(n);
              Enter(g,
                    probe,
                    others[static_cast<size_t>(rng.UniformInt(
                        0, static_cast<int64_t>(others.size()) - 1))]);
              strayed = true;
              break;
            }
            const double len = (g.p[st] - g.p[probe.b]).norm();
            Enter(g, probe, st);
            probe.s = len;
            probe.walked += len;
            probe.path.push_back(g.p[probe.b]);
          }
          if (strayed) {
            // Off the route at a junction the text said nothing about: the
            // turn is not made; the next steps start from here.
            w = probe;
            pending.reset();
            pending_marks.clear();
            continue;
          }
        }
        w.path.insert(
            w.path.end(), o.at.path.begin() + w.path.size(), o.at.path.end());
        w.walked = o.at.walked;
        w.a = o.at.a;
        w.b = o.at.b;
        w.s = o.at.s;
        w.u = o.at.u;
        pending.reset();
        pending_marks.clear();
        // The second of two close turns is missed: the person walks on.
        if (last_turn_walked &&
            w.walked - *last_turn_walked < prm.close_turn_distance_m &&
            rng.Bernoulli(prm.close_turn_miss)) {
          if (s.distance_m) pending = walk_of(s);
          continue;
        }
        // Turn magnitude: the prototype angle plus the over-rotation; the
        // branch on the side nearest it.
        int branch = o.branch;
        if (o.side_branches.size() > 1) {
          const double turned = (s.magnitude_deg > 0 ? s.magnitude_deg : 90.0) +
                                rng.Normal(prm.turn_overshoot_mean_deg,
                                           prm.turn_overshoot_sigma_deg);
          double best = 1e9;
          for (auto [n, ang] : o.side_branches)
            if (std::abs(std::abs(ang) - turned) < best) {
              best = std::abs(std::abs(ang) - turned);
              branch = n;
            }
        }
        Enter(g, w, branch);
        last_turn_walked = w.walked;
        if (s.distance_m) pending = walk_of(s);
        continue;
      }
      // Stop.
      const bool stop_straight =
          s.frame == DirFrame::kEgo && s.dir == "straight";
      if (pending && stop_names_target[i]) {
        // "Walk about 12 m … the X is on your left": the walk ends where
        // the X is seen, or where the perceived distance runs out.
        const Walk k = *pending;
        SearchAlongRun(g,
                       w,
                       task.route.target_m,
                       truth,
                       prm,
                       p_silent(k.says_direction),
                       rng,
                       perceive(k));
        pending.reset();
        pending_marks.clear();
      } else if (pending) {
        flush_pending();
      } else if (stop_names_target[i]) {
        SearchAlongRun(g,
                       w,
                       task.route.target_m,
                       truth,
                       prm,
                       p_silent(stop_straight),
                       rng);
      }
      stopped = true;
    }
    if (!stopped) flush_pending();
    const Vector2d end = Pos(g, w);
    if (w.path.empty() || (w.path.back() - end).norm() > 1e-9)
      w.path.push_back(end);
    const double ne = (end - goal).norm();
    const bool on_edge =
        goal_edge < 0 || EdgeDistance(g, goal_edge, end) <= 0.5;
    const bool success = stopped && ne <= prm.success_radius_m && on_edge;
    const bool success_3m = stopped && ne <= prm.r2r_radius_m;
    const std::vector<Vector2d> walked = Resample(w.path, prm.resample_m);
    double closest = std::numeric_limits<double>::infinity();
    for (const Vector2d& q : walked)
      closest = std::min(closest, (q - goal).norm());
    const double ndtw = Ndtw(walked, ref, prm.ndtw_threshold_m);
    out.successes += success;
    sum_s3 += success_3m;
    sum_osr += closest <= prm.r2r_radius_m;
    sum_spl += Spl(success, task.route.length_m, w.walked);
    sum_ndtw += ndtw;
    sum_sdtw += success_3m ? ndtw : 0.0;
    sum_cls += Cls(walked, ref, prm.ndtw_threshold_m);
    sum_ne += ne;
    sum_nostop += !stopped;
    if (trial == 0) out.example_path_m = w.path;
  }
  const double n = prm.trials;
  out.trials = prm.trials;
  out.success = out.successes / n;
  out.success_3m = sum_s3 / n;
  out.oracle_success = sum_osr / n;
  out.spl = sum_spl / n;
  out.ndtw = sum_ndtw / n;
  out.sdtw = sum_sdtw / n;
  out.cls = sum_cls / n;
  out.navigation_error_m = sum_ne / n;
  out.no_stop = sum_nostop / n;
  return out;
}

nlohmann::json ToJson(const FollowOutcome& o) {
  return {{"trials", o.trials},
          {"success", o.success},
          {"success_3m", o.success_3m},
          {"oracle_success", o.oracle_success},
          {"spl", o.spl},
          {"ndtw", o.ndtw},
          {"sdtw", o.sdtw},
          {"cls", o.cls},
          {"navigation_error_m", o.navigation_error_m},
          {"no_stop", o.no_stop}};
}

}  // namespace gist::metrics
