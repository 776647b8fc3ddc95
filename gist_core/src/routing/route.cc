#include "gist/routing/route.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <utility>

#include "gist/common/json_eigen.h"
#include "gist/common/json_reader.h"

namespace gist::routing {
namespace {

using Eigen::Vector2d;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Points closer than this are one point; lateral offsets below it are "on".
constexpr double kSameM = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Degrees wrapped to (−180, 180].
double WrapDeg(double a) {
  a = std::remainder(a, 360.0);
  return a <= -180.0 ? a + 360.0 : a;
}

double HeadingDeg(const Vector2d& d) {
  return WrapDeg(std::atan2(d.y(), d.x()) * kRadToDeg);
}

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// snprintf rather than operator+ on literals: GCC 12 reports a false
// -Wrestrict on `"(" + std::string` (GCC bug 105329).
std::string Point(const Vector2d& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.2f, %.2f)", p.x(), p.y());
  return buf;
}

std::string Field(std::string_view prefix, std::string_view name) {
  return prefix.empty() ? std::string(name)
                        : std::string(prefix) + "." + std::string(name);
}

Status ValidateFields(std::string_view prefix, const RouteOptions& o) {
  const double turn = o.turn_threshold_deg;
  if (!(turn > 0.0 && turn < 180.0)) {
    return InvalidArgument(Field(prefix, "turn_threshold_deg") + " = " +
                           Num(turn) + ": must be in (0, 180)");
  }
  const double around = o.around_threshold_deg;
  if (!(around > turn && around <= 180.0)) {
    return InvalidArgument(Field(prefix, "around_threshold_deg") + " = " +
                           Num(around) + ": must be in (" + Num(turn) +
                           ", 180] (above turn_threshold_deg)");
  }
  if (!(o.min_segment_length_m >= 0.0 && o.min_segment_length_m <= 10.0)) {
    return InvalidArgument(Field(prefix, "min_segment_length_m") + " = " +
                           Num(o.min_segment_length_m) +
                           ": must be in [0, 10]");
  }
  if (!(o.ahead_distance_m >= 0.0 && o.ahead_distance_m <= 5.0)) {
    return InvalidArgument(Field(prefix, "ahead_distance_m") + " = " +
                           Num(o.ahead_distance_m) + ": must be in [0, 5]");
  }
  if (!(o.start_snap_radius_m >= 0.0 && o.start_snap_radius_m <= 5.0)) {
    return InvalidArgument(Field(prefix, "start_snap_radius_m") + " = " +
                           Num(o.start_snap_radius_m) + ": must be in [0, 5]");
  }
  return Ok();
}

Side SideOf(const Vector2d& direction, const Vector2d& offset) {
  const double norm = direction.norm();
  if (norm <= 0.0) return Side::kOn;
  const double lateral_m = Cross(direction, offset) / norm;
  if (lateral_m > kSameM) return Side::kLeft;
  if (lateral_m < -kSameM) return Side::kRight;
  return Side::kOn;
}

// The centre of the walkable cell nearest to p_m within radius_m: the
// nearest free cell, or when there is none the nearest unknown one (unscanned
// floor); equal distances go to the lowest row, then column. nullopt when
// every cell within the radius is occupied or off the grid.
std::optional<Vector2d> NearestWalkableCell(const map::OccupancyGrid& grid,
                                            const Vector2d& p_m,
                                            double radius_m) {
  const Eigen::Vector2i c = grid.CellOf(p_m);
  const int reach = static_cast<int>(std::ceil(radius_m / grid.resolution_m()));
  std::optional<Vector2d> best[2];  // [0] free, [1] unknown
  double best_d2[2] = {kInf, kInf};
  for (int row = c.y() - reach; row <= c.y() + reach; ++row) {
    for (int col = c.x() - reach; col <= c.x() + reach; ++col) {
      if (!grid.Contains(col, row)) continue;
      const map::Cell cell = grid.at(col, row);
      if (cell == map::Cell::kOccupied) continue;
      const Vector2d centre = grid.CenterOf(col, row);
      const double d2 = (centre - p_m).squaredNorm();
      if (d2 > radius_m * radius_m) continue;
      const int k = cell == map::Cell::kFree ? 0 : 1;
      if (d2 < best_d2[k]) {
        best_d2[k] = d2;
        best[k] = centre;
      }
    }
  }
  return best[0] ? best[0] : best[1];
}

// Nearest node that has at least one edge (the snapping ablation).
int NearestConnectedNode(const topology::Graph& graph, const Vector2d& p_m) {
  int best = -1;
  double best_d2 = kInf;
  for (const topology::Node& n : graph.nodes()) {
    if (graph.neighbours(n.id).empty()) continue;
    const double d2 = (n.position_m - p_m).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = n.id;
    }
  }
  return best;
}

// In cell units first: CellOf's int conversion is undefined for points far
// outside (1e12 m).
bool OutsideMap(const map::OccupancyGrid& grid, const Vector2d& p_m) {
  const Vector2d q = (p_m - grid.origin_m()) / grid.resolution_m();
  if (!(q.x() >= 0.0 && q.y() >= 0.0 && q.x() < grid.width() &&
        q.y() < grid.height())) {
    return true;
  }
  const Eigen::Vector2i c = grid.CellOf(p_m);
  return !grid.Contains(c.x(), c.y());
}

std::string MapBounds(const map::OccupancyGrid& grid) {
  const Vector2d lo = grid.origin_m();
  const Vector2d hi =
      lo + grid.resolution_m() * Vector2d(grid.width(), grid.height());
  char buf[192];
  std::snprintf(buf,
                sizeof(buf),
                "[%.2f, %.2f] x [%.2f, %.2f]",
                lo.x(),
                hi.x(),
                lo.y(),
                hi.y());
  return buf;
}

// A run of the path: points [first, last], walked length.
struct Chunk {
  int first = 0;
  int last = 0;
  double length_m = 0.0;
  double heading_deg = 0.0;
};

// Relative to the last leg, the direction of travel on arrival: it lies on
// the goal's edge, so the product's offset is across it. The last segment's
// chord may have absorbed a short final leg round a corner and point
// elsewhere.
GoalSide ClassifyGoal(const RouteResult& r, const RouteOptions& options) {
  if (r.path_m.size() < 2) return GoalSide::kUndefined;
  const Vector2d heading = r.path_m.back() - r.path_m[r.path_m.size() - 2];
  const Vector2d d = r.goal_m - r.path_m.back();
  if (d.norm() < options.ahead_distance_m || d.norm() <= kSameM) {
    return GoalSide::kAhead;
  }
  const double bearing = WrapDeg(HeadingDeg(d) - HeadingDeg(heading));
  if (std::abs(bearing) <= 45.0) return GoalSide::kAhead;
  if (std::abs(bearing) >= 135.0) return GoalSide::kBehind;
  return bearing > 0.0 ? GoalSide::kLeft : GoalSide::kRight;
}

nlohmann::json BindingJson(const std::optional<EdgeBinding>& b) {
  if (!b) return nullptr;
  return nlohmann::json{
      {"edge_id", b->edge_id},
      {"t", b->t},
      {"point_m", b->point_m},
      {"projection_m", b->projection_m},
      {"distance_m", b->distance_m},
      {"side", SideName(b->side)},
  };
}

}  // namespace

// ---------------------------------------------------------------------------

std::string_view SideName(Side side) {
  switch (side) {
    case Side::kOn:
      return "on";
    case Side::kLeft:
      return "left";
    case Side::kRight:
      return "right";
  }
  return "on";
}

std::string_view RouteStatusName(RouteStatus status) {
  switch (status) {
    case RouteStatus::kNotRun:
      return "not_run";
    case RouteStatus::kOk:
      return "ok";
    case RouteStatus::kEmptyGraph:
      return "empty_graph";
    case RouteStatus::kStartOutsideMap:
      return "start_outside_map";
    case RouteStatus::kGoalOutsideMap:
      return "goal_outside_map";
    case RouteStatus::kStartInObstacle:
      return "start_in_obstacle";
    case RouteStatus::kNoPath:
      return "no_path";
  }
  return "not_run";
}

std::string_view TurnName(Turn turn) {
  switch (turn) {
    case Turn::kStart:
      return "start";
    case Turn::kLeft:
      return "left";
    case Turn::kRight:
      return "right";
    case Turn::kAround:
      return "around";
  }
  return "start";
}

std::string_view GoalSideName(GoalSide side) {
  switch (side) {
    case GoalSide::kUndefined:
      return "undefined";
    case GoalSide::kAhead:
      return "ahead";
    case GoalSide::kLeft:
      return "left";
    case GoalSide::kRight:
      return "right";
    case GoalSide::kBehind:
      return "behind";
  }
  return "undefined";
}

EdgeBinding ProjectOntoEdge(const topology::Graph& graph,
                            int edge_id,
                            const Vector2d& p_m) {
  GIST_CHECK(edge_id >= 0 && edge_id < graph.num_edges(), "no such edge");
  const topology::Edge& e = graph.edge(edge_id);
  const Vector2d& a = graph.node(e.a).position_m;
  const Vector2d ab = graph.node(e.b).position_m - a;
  const double len2 = ab.squaredNorm();
  EdgeBinding b;
  b.edge_id = edge_id;
  b.t = len2 > 0.0 ? std::clamp((p_m - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  b.point_m = p_m;
  b.projection_m = a + b.t * ab;
  b.distance_m = (p_m - b.projection_m).norm();
  b.side = SideOf(ab, p_m - b.projection_m);
  return b;
}

std::optional<EdgeBinding> BindToGraph(const topology::Graph& graph,
                                       const Vector2d& p_m) {
  int best = -1;
  double best_d2 = kInf;
  const auto& nodes = graph.nodes();
  for (const topology::Edge& e : graph.edges()) {
    const Vector2d& a = nodes[e.a].position_m;
    const Vector2d ab = nodes[e.b].position_m - a;
    const Vector2d ap = p_m - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (ap - t * ab).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = e.id;
    }
  }
  if (best < 0) return std::nullopt;
  return ProjectOntoEdge(graph, best, p_m);
}

Status RouteOptions::Validate() const { return ValidateFields("route", *this); }

nlohmann::json ToJson(const RouteOptions& o) {
  return nlohmann::json{
      {"use_virtual_nodes", o.use_virtual_nodes},
      {"turn_threshold_deg", o.turn_threshold_deg},
      {"around_threshold_deg", o.around_threshold_deg},
      {"min_segment_length_m", o.min_segment_length_m},
      {"ahead_distance_m", o.ahead_distance_m},
      {"start_snap_radius_m", o.start_snap_radius_m},
  };
}

Result<RouteOptions> RouteOptionsFromJson(const nlohmann::json& j,
                                          std::string_view source) {
  RouteOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("use_virtual_nodes", o.use_virtual_nodes);
  r.Optional("turn_threshold_deg", o.turn_threshold_deg);
  r.Optional("around_threshold_deg", o.around_threshold_deg);
  r.Optional("min_segment_length_m", o.min_segment_length_m);
  r.Optional("ahead_distance_m", o.ahead_distance_m);
  r.Optional("start_snap_radius_m", o.start_snap_radius_m);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

// ---------------------------------------------------------------------------

std::vector<RouteSegment> ChunkSegments(const std::vector<Vector2d>& path_m,
                                        const RouteOptions& options) {
  const double threshold = options.turn_threshold_deg;
  const auto chord_heading = [&](const Chunk& c) {
    const Vector2d d = path_m[c.last] - path_m[c.first];
    if (d.norm() > kSameM) return HeadingDeg(d);
    // A chunk that returns to its start (a short out-and-back absorbed): the
    // heading of its first real leg.
    for (int i = c.first; i < c.last; ++i) {
      const Vector2d leg = path_m[i + 1] - path_m[i];
      if (leg.norm() > kSameM) return HeadingDeg(leg);
    }
    return 0.0;
  };

  // Greedy pass: a leg joins the current chunk while it stays within the
  // threshold of the chunk's chord (so slow drift still ends a chunk).
  std::vector<Chunk> chunks;
  for (int i = 0; i + 1 < static_cast<int>(path_m.size()); ++i) {
    const Vector2d leg = path_m[i + 1] - path_m[i];
    const double leg_m = leg.norm();
    if (leg_m <= kSameM) {
      if (!chunks.empty()) chunks.back().last = i + 1;
      continue;
    }
    const double leg_heading = HeadingDeg(leg);
    if (!chunks.empty() &&
        std::abs(WrapDeg(leg_heading - chunks.back().heading_deg)) <=
            threshold) {
      Chunk& c = chunks.back();
      c.last = i + 1;
      c.length_m += leg_m;
      c.heading_deg = chord_heading(c);
      continue;
    }
    const int first = chunks.empty() ? 0 : chunks.back().last;
    chunks.push_back(Chunk{first, i + 1, leg_m, leg_heading});
  }

  const auto turn_at = [&](size_t k) {  // between chunks k−1 and k
    return std::abs(WrapDeg(chunks[k].heading_deg - chunks[k - 1].heading_deg));
  };
  const auto merge = [&](size_t k) {  // chunks k and k+1 into k
    chunks[k].last = chunks[k + 1].last;
    chunks[k].length_m += chunks[k + 1].length_m;
    chunks[k].heading_deg = chord_heading(chunks[k]);
    chunks.erase(chunks.begin() + static_cast<std::ptrdiff_t>(k) + 1);
  };

  while (true) {
    // Neighbours whose chords are within the threshold are one run; the most
    // collinear pair first, so the result does not depend on scan order.
    while (chunks.size() >= 2) {
      size_t best = 1;
      for (size_t k = 2; k < chunks.size(); ++k) {
        if (turn_at(k) < turn_at(best)) best = k;
      }
      if (turn_at(best) > threshold) break;
      merge(best - 1);
    }
    if (chunks.size() < 2) break;
    // The shortest chunk under the minimum goes into the neighbour closer in
    // heading (ties: the previous one).
    size_t k = 0;
    for (size_t i = 1; i < chunks.size(); ++i) {
      if (chunks[i].length_m < chunks[k].length_m) k = i;
    }
    if (chunks[k].length_m >= options.min_segment_length_m) break;
    if (k == 0) {
      merge(0);
    } else if (k + 1 == chunks.size() || turn_at(k) <= turn_at(k + 1)) {
      merge(k - 1);
    } else {
      merge(k);
    }
  }

  std::vector<RouteSegment> segments;
  segments.reserve(chunks.size());
  for (size_t k = 0; k < chunks.size(); ++k) {
    const Chunk& c = chunks[k];
    RouteSegment s;
    s.start_m = path_m[c.first];
    s.end_m = path_m[c.last];
    s.length_m = c.length_m;
    s.heading_deg = c.heading_deg;
    s.first_point = c.first;
    s.last_point = c.last;
    if (k > 0) {
      s.turn_angle_deg = WrapDeg(c.heading_deg - chunks[k - 1].heading_deg);
      if (std::abs(s.turn_angle_deg) >= options.around_threshold_deg) {
        s.turn = Turn::kAround;
      } else {
        s.turn = s.turn_angle_deg > 0.0 ? Turn::kLeft : Turn::kRight;
      }
    }
    segments.push_back(s);
  }
  return segments;
}

// ---------------------------------------------------------------------------

Result<RouteResult> Router::Route(const topology::Graph& graph,
                                  const map::OccupancyGrid& grid,
                                  const Vector2d& from_m,
                                  const Vector2d& to_m,
                                  const RouteOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (!from_m.allFinite()) {
    return InvalidArgument("route: from_m = " + Point(from_m) +
                           ": must be finite");
  }
  if (!to_m.allFinite()) {
    return InvalidArgument("route: to_m = " + Point(to_m) + ": must be finite");
  }
  if (grid.width() <= 0 || grid.height() <= 0) {
    return InvalidArgument("route: the occupancy grid is empty");
  }

  RouteResult r;
  r.start_m = from_m;
  r.goal_m = to_m;
  const auto outcome = [&](RouteStatus status, std::string message) {
    r.status = status;
    r.message = std::move(message);
    return r;
  };
  if (graph.num_edges() == 0) {
    return outcome(RouteStatus::kEmptyGraph,
                   "the navigation graph has no edges");
  }
  if (OutsideMap(grid, from_m)) {
    return outcome(
        RouteStatus::kStartOutsideMap,
        "start " + Point(from_m) + " is outside the map " + MapBounds(grid));
  }
  if (OutsideMap(grid, to_m)) {
    return outcome(
        RouteStatus::kGoalOutsideMap,
        "goal " + Point(to_m) + " is outside the map " + MapBounds(grid));
  }
  const Eigen::Vector2i start_cell = grid.CellOf(from_m);
  Vector2d start_m = from_m;
  if (grid.at(start_cell.x(), start_cell.y()) == map::Cell::kOccupied) {
    const std::optional<Vector2d> walkable =
        NearestWalkableCell(grid, from_m, options.start_snap_radius_m);
    if (!walkable) {
      return outcome(RouteStatus::kStartInObstacle,
                     "start " + Point(from_m) + " is in occupied cell (" +
                         std::to_string(start_cell.x()) + ", " +
                         std::to_string(start_cell.y()) +
                         ") with no walkable cell within " +
                         Fixed(options.start_snap_radius_m, 2) + " m");
    }
    start_m = *walkable;
    r.start_moved_m = (start_m - from_m).norm();
  }
  r.start_binding = BindToGraph(graph, start_m);
  r.goal_binding = BindToGraph(graph, to_m);
  GIST_CHECK(r.start_binding && r.goal_binding, "a graph with edges binds");
  const EdgeBinding& sb = *r.start_binding;
  const EdgeBinding& gb = *r.goal_binding;

  // Search nodes: the graph's, then the two virtual ones.
  const int n = graph.num_nodes();
  const int kS = n;
  const int kG = n + 1;
  const bool virtual_nodes = options.use_virtual_nodes;
  const int source = virtual_nodes ? kS : NearestConnectedNode(graph, start_m);
  const int target = virtual_nodes ? kG : NearestConnectedNode(graph, to_m);
  const topology::Edge& s_edge = graph.edge(sb.edge_id);
  const topology::Edge& g_edge = graph.edge(gb.edge_id);
  const auto position = [&](int v) -> const Vector2d& {
    if (v == kS) return sb.projection_m;
    if (v == kG) return gb.projection_m;
    return graph.node(v).position_m;
  };

  const size_t size = static_cast<size_t>(n) + 2;
  if (g_.size() != size) {
    g_.assign(size, kInf);
    parent_.assign(size, -1);
    stamp_.assign(size, 0);
    closed_.assign(size, 0);
    query_ = 0;
  }
  if (++query_ == 0) {  // wrapped: every stamp is stale again
    std::fill(stamp_.begin(), stamp_.end(), 0);
    std::fill(closed_.begin(), closed_.end(), 0);
    query_ = 1;
  }
  const uint32_t q = query_;
  heap_.clear();
  const auto later = [](const HeapEntry& x, const HeapEntry& y) {
    return x.f > y.f || (x.f == y.f && x.node > y.node);
  };
  const Vector2d& target_m = position(target);
  const auto relax = [&](int u, int v, double w) {
    if (closed_[v] == q) return;
    const double g = g_[u] + w;
    if (stamp_[v] == q && g >= g_[v]) return;
    stamp_[v] = q;
    g_[v] = g;
    parent_[v] = u;
    heap_.push_back({g + (position(v) - target_m).norm(), v});
    std::push_heap(heap_.begin(), heap_.end(), later);
  };
  stamp_[source] = q;
  g_[source] = 0.0;
  parent_[source] = -1;
  heap_.push_back({(position(source) - target_m).norm(), source});
  bool found = false;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const int u = heap_.back().node;
    heap_.pop_back();
    if (closed_[u] == q) continue;
    closed_[u] = q;
    if (u == target) {
      found = true;
      break;
    }
    if (u == kS) {
      relax(
          u, s_edge.a, (graph.node(s_edge.a).position_m - position(kS)).norm());
      relax(
          u, s_edge.b, (graph.node(s_edge.b).position_m - position(kS)).norm());
      if (sb.edge_id == gb.edge_id) {
        relax(u, kG, (position(kG) - position(kS)).norm());
      }
      continue;
    }
    for (const auto& [edge, next] : graph.neighbours(u)) {
      relax(u, next, graph.edge(edge).length_m);
    }
    if (virtual_nodes && (u == g_edge.a || u == g_edge.b)) {
      relax(u, kG, (position(kG) - position(u)).norm());
    }
  }
  if (!found) {
    const std::string what =
        virtual_nodes ? "the start's edge " + std::to_string(sb.edge_id) +
                            " to the goal's edge " + std::to_string(gb.edge_id)
                      : "node " + std::to_string(source) + " to node " +
                            std::to_string(target);
    return outcome(RouteStatus::kNoPath,
                   "no path on the graph from " + what +
                       " (they are in different components)");
  }

  // Path: the start, then the search nodes from the source to the target.
  std::vector<int> search_path;
  for (int v = target; v != -1; v = parent_[v]) search_path.push_back(v);
  std::reverse(search_path.begin(), search_path.end());
  r.path_m.reserve(search_path.size() + 1);
  const auto append = [&](const Vector2d& p) {
    if (r.path_m.empty() || (p - r.path_m.back()).norm() > kSameM) {
      r.path_m.push_back(p);
    }
  };
  append(start_m);
  for (int v : search_path) {
    append(position(v));
    if (v < n) r.node_ids.push_back(v);
  }
  for (size_t i = 1; i < r.path_m.size(); ++i) {
    r.length_m += (r.path_m[i] - r.path_m[i - 1]).norm();
  }
  r.graph_length_m = g_[target];
  r.reach_distance_m = (to_m - r.path_m.back()).norm();
  r.segments = ChunkSegments(r.path_m, options);
  r.turn_count =
      r.segments.empty() ? 0 : static_cast<int>(r.segments.size()) - 1;
  r.goal_side = ClassifyGoal(r, options);
  r.status = RouteStatus::kOk;
  r.message = "route of " + Fixed(r.length_m, 2) + " m with " +
              std::to_string(r.turn_count) +
              (r.turn_count == 1 ? " turn" : " turns") + ", ending " +
              Fixed(r.reach_distance_m, 2) + " m from the goal";
  if (r.start_moved_m > 0.0) {
    r.message += "; the start " + Point(from_m) +
                 " was in an occupied cell, moved " +
                 Fixed(r.start_moved_m, 2) + " m to " + Point(start_m);
  }
  return r;
}

Result<RouteResult> Route(const topology::Graph& graph,
                          const map::OccupancyGrid& grid,
                          const Vector2d& from_m,
                          const Vector2d& to_m,
                          const RouteOptions& options) {
  Router router;
  return router.Route(graph, grid, from_m, to_m, options);
}

// ---------------------------------------------------------------------------

nlohmann::json ToJson(const RouteResult& r) {
  nlohmann::json path = nlohmann::json::array();
  for (const Vector2d& p : r.path_m) path.push_back(p);
  nlohmann::json segments = nlohmann::json::array();
  for (const RouteSegment& s : r.segments) {
    segments.push_back(nlohmann::json{
        {"turn", TurnName(s.turn)},
        {"turn_angle_deg", s.turn_angle_deg},
        {"start_m", s.start_m},
        {"end_m", s.end_m},
        {"length_m", s.length_m},
        {"heading_deg", s.heading_deg},
        {"first_point", s.first_point},
        {"last_point", s.last_point},
    });
  }
  return nlohmann::json{
      {"status", RouteStatusName(r.status)},
      {"message", r.message},
      {"start_m", r.start_m},
      {"goal_m", r.goal_m},
      {"start_moved_m", r.start_moved_m},
      {"start_binding", BindingJson(r.start_binding)},
      {"goal_binding", BindingJson(r.goal_binding)},
      {"length_m", r.length_m},
      {"graph_length_m", r.graph_length_m},
      {"reach_distance_m", r.reach_distance_m},
      {"turn_count", r.turn_count},
      {"goal_side", GoalSideName(r.goal_side)},
      {"node_ids", r.node_ids},
      {"path_m", std::move(path)},
      {"segments", std::move(segments)},
  };
}

std::string FormatRoute(const RouteResult& r) {
  if (!r.ok()) {
    return "no route (" + std::string(RouteStatusName(r.status)) +
           "): " + r.message + "\n";
  }
  std::string out;
  int step = 1;
  for (const RouteSegment& s : r.segments) {
    out += std::to_string(step++) + ". ";
    switch (s.turn) {
      case Turn::kStart:
        break;
      case Turn::kLeft:
        out += "turn left, ";
        break;
      case Turn::kRight:
        out += "turn right, ";
        break;
      case Turn::kAround:
        out += "turn around, ";
        break;
    }
    out += "walk " + Fixed(s.length_m, 1) + " m\n";
  }
  const std::string away = Fixed(r.reach_distance_m, 1) + " m away.\n";
  switch (r.goal_side) {
    case GoalSide::kUndefined:
      out += "You are there: the goal is " + away;
      break;
    case GoalSide::kAhead:
      out += "The goal is ahead, " + away;
      break;
    case GoalSide::kLeft:
      out += "The goal is on your left, " + away;
      break;
    case GoalSide::kRight:
      out += "The goal is on your right, " + away;
      break;
    case GoalSide::kBehind:
      out += "The goal is behind you, " + away;
      break;
  }
  return out;
}

}  // namespace gist::routing
