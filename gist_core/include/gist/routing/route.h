// Binding map points to the navigation graph, and walking routes on it
// (paper §3.4 "virtual node", §4.4 "Visually-Grounded Spatial Routing").
//
// Binding: a point (a product, a user) is projected perpendicularly onto its
// nearest edge, the projection clamped to the segment. Routing: the start and
// the goal become query-local *virtual nodes* at their projections, spliced
// into their edges for this query only (the graph is never modified); A* with
// the Euclidean heuristic finds the shortest walk between them. The route
// ends at the goal's projection, so the "reach distance" from the route's end
// to the product is the product's distance from its aisle's centre line
// (paper: 0.1–0.5 m). The path is chunked into segments at heading changes
// above 30° (paper), collinear runs merged into one forward distance.
//
//   GIST_ASSIGN_OR_RETURN(routing::RouteResult route,
//                         routing::Route(graph, grid, user_m, product_m, {}));
//   if (!route.ok()) return Fail(route.message);     // e.g. kNoPath
//   std::cout << routing::FormatRoute(route);  // "1. walk 4.2 m\n2. turn..."
//   route.goal_side;                           // the product's aisle side
//
// Map frame (that of map::OccupancyGrid and topology::Graph): metres, x right,
// y up; angles counter-clockwise from +x, so a positive angle is a left turn.
//
// Error contract. Bad input is an error value (std::expected): invalid
// options, a non-finite point, an empty grid. Everything a correct caller can
// meet on real maps is a RouteStatus in the result, never an error: an empty
// graph, a start or goal outside the map, a start inside an obstacle, start
// and goal in different components. A goal inside an occupied cell is *not*
// an outcome: products sit on shelves, which the map marks occupied. Unknown
// cells are walkable for the start (unscanned floor is still floor). A start
// in an occupied cell moves to the nearest walkable cell within
// RouteOptions::start_snap_radius_m (a wall or shelf face smeared by pose
// drift); only beyond that radius is it kStartInObstacle.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/graph.h"

namespace gist::routing {

// ---------------------------------------------------------------------------
// Binding

// Which side of a directed line a point lies on. kOn: within 1e-9 m of the
// line (on the edge, or on its extension beyond a clamped end).
enum class Side { kOn, kLeft, kRight };
std::string_view SideName(Side side);  // "on", "left", "right"

// The perpendicular projection of a point onto one edge.
struct EdgeBinding {
  int edge_id = -1;  // into Graph::edges()
  // Position of the projection along the edge, 0 at node `a`, 1 at node `b`;
  // clamped to [0, 1], so a point beyond an end projects onto that end.
  double t = 0.0;
  Eigen::Vector2d point_m = Eigen::Vector2d::Zero();       // the bound point
  Eigen::Vector2d projection_m = Eigen::Vector2d::Zero();  // on the edge
  double distance_m = 0.0;  // |point_m − projection_m|
  // Side of the edge direction a→b the point lies on: the sign of
  // (b − a) × (point − projection), positive = kLeft. A zero-length edge has
  // no direction: kOn.
  Side side = Side::kOn;
};

// Projection of p_m onto edge `edge_id` (GIST_CHECKed to exist). O(1).
EdgeBinding ProjectOntoEdge(const topology::Graph& graph,
                            int edge_id,
                            const Eigen::Vector2d& p_m);

// The nearest edge of the graph to p_m by linear scan, O(edges) (about 1 µs
// for 500 edges); equal distances go to the lowest edge id. nullopt when the
// graph has no edges.
std::optional<EdgeBinding> BindToGraph(const topology::Graph& graph,
                                       const Eigen::Vector2d& p_m);

// ---------------------------------------------------------------------------
// Options

struct RouteOptions {
  // Start and goal become virtual nodes at their projections onto their
  // nearest edges (paper §3.4). false is the ablation: they snap to their
  // nearest graph node that has an edge (isolated nodes cannot be walked
  // from), and the route ends at that node.
  bool use_virtual_nodes = true;

  // A heading change above this between consecutive segments is a turn;
  // changes at or below it are merged into one forward segment. Paper §4.4:
  // 30°. Degrees, range (0, 180), and below around_threshold_deg.
  double turn_threshold_deg = 30.0;

  // A turn of at least this magnitude is reported as "turn around". 150° is
  // the walker's U-turn threshold in the trajectory generator. Degrees, range
  // (turn_threshold_deg, 180].
  double around_threshold_deg = 150.0;

  // Segments shorter than this are absorbed into a neighbour instead of
  // making two turns: the step from the user onto the aisle's centre line,
  // skeleton jogs around a junction, a corner cut by a short diagonal edge.
  // 1 m is about a step and a half, above the topology's 0.6 m node merge
  // radius (its jitter) and below the ~2 m aisle pitch (a jog along the
  // cross aisle into the next aisle stays two turns). Metres, range [0, 10];
  // 0 keeps every segment.
  double min_segment_length_m = 1.0;

  // A goal closer than this to the route's end is "ahead" whatever its
  // bearing (it is on the path, not on a shelf to one side). Products sit on
  // shelves at ~0.4–1 m from an aisle's centre line, so 0.2 m never hides a
  // real side. Metres, range [0, 5].
  double ahead_distance_m = 0.2;

  // A start whose cell is occupied moves to the nearest cell within this
  // radius that is not: the nearest free cell, or failing one the nearest
  // unknown cell; the route starts at that cell's centre
  // (RouteResult::start_moved_m says how far it moved). A map built from a
  // drifting scan smears walls and shelf faces by a few decimetres into the
  // aisle, while the user (at the entrance, or where the localizer puts them)
  // stands on floor. 0.6 m is the width of the smear seen on paper-grocery
  // maps and about one stride; a start deeper inside an obstacle is a
  // localization error, kStartInObstacle. Metres, range [0, 5]; 0 keeps the
  // strict check.
  double start_snap_radius_m = 0.6;

  // InvalidArgument naming the field, e.g.
  // "route.turn_threshold_deg = 200: must be in (0, 180)".
  Status Validate() const;
};

nlohmann::json ToJson(const RouteOptions& options);
// Strict: unknown keys are errors naming them; absent keys keep defaults;
// the result is validated. `source` prefixes messages ("route", "--set").
Result<RouteOptions> RouteOptionsFromJson(const nlohmann::json& j,
                                          std::string_view source);

// ---------------------------------------------------------------------------
// Result

enum class RouteStatus {
  kNotRun,           // a default-constructed result: Route was not called
  kOk,               // a route was found (possibly of zero length)
  kEmptyGraph,       // the graph has no edges
  kStartOutsideMap,  // the start is not inside the grid
  kGoalOutsideMap,   // the goal is not inside the grid
  kStartInObstacle,  // the start's cell is occupied (localization error)
  kNoPath,           // start and goal bind to disconnected components
};
std::string_view RouteStatusName(RouteStatus status);  // "ok", "no_path", ...

// The turn that begins a segment.
enum class Turn {
  kStart,   // the first segment (the user's heading is not known)
  kLeft,    // turn_threshold < angle < around_threshold
  kRight,   // as kLeft, clockwise
  kAround,  // |angle| >= around_threshold
};
std::string_view TurnName(Turn turn);  // "start", "left", "right", "around"

// Where the goal is on arrival, relative to the direction of travel then
// (the path's last leg, which lies on the goal's edge with virtual nodes, so
// this is the product's aisle side): within ±45° of it is ahead, beyond ±135°
// behind (possible only when snapping to nodes), otherwise left or right;
// closer than ahead_distance_m is ahead. kUndefined: the path is a single
// point, so there is no direction (the user stands at the goal's projection).
enum class GoalSide { kUndefined, kAhead, kLeft, kRight, kBehind };
std::string_view GoalSideName(GoalSide side);  // "ahead", "left", ...

// One instruction: a forward walk, begun by a turn.
struct RouteSegment {
  Turn turn = Turn::kStart;
  // Signed heading change from the previous segment, positive = left
  // (counter-clockwise). Degrees in (−180, 180]; 0 for kStart.
  double turn_angle_deg = 0.0;
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d end_m = Eigen::Vector2d::Zero();
  // Walked length: the sum of the path's legs in the segment (>= the chord).
  double length_m = 0.0;
  // Direction of the chord start_m → end_m, degrees counter-clockwise from
  // +x, in (−180, 180].
  double heading_deg = 0.0;
  // The segment runs over path_m[first_point .. last_point].
  int first_point = 0;
  int last_point = 0;
};

struct RouteResult {
  RouteStatus status = RouteStatus::kNotRun;
  // Says what happened in a sentence: "route of 12.3 m with 2 turns", "start
  // (3.1, 4.0) is in an occupied cell", "Route was not called.".
  std::string message = "Route was not called.";
  bool ok() const { return status == RouteStatus::kOk; }

  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();  // as queried
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();
  // How far a start in an occupied cell was moved to the nearest walkable
  // cell (RouteOptions::start_snap_radius_m); 0 when its cell was walkable.
  // The path begins at the moved start.
  double start_moved_m = 0.0;
  // Nearest-edge bindings of start and goal; set once the graph has edges
  // (also when snapping to nodes, where they are informational: the goal's
  // side of its aisle).
  std::optional<EdgeBinding> start_binding;
  std::optional<EdgeBinding> goal_binding;

  // The walk: the start, where it joins the graph (projection or snapped
  // node), the graph nodes, where it leaves the graph (the goal's projection
  // or snapped node). Consecutive points closer than 1e-9 m are one point.
  std::vector<Eigen::Vector2d> path_m;
  // Graph node ids along the path, in order (virtual nodes excluded).
  std::vector<int> node_ids;
  // Length of path_m, including the step from the start onto the graph.
  double length_m = 0.0;
  // The part on the graph: from where the path joins it to its end; the A*
  // cost.
  double graph_length_m = 0.0;
  // |goal_m − path_m.back()|: how close the route brings the user to the
  // goal.
  double reach_distance_m = 0.0;

  std::vector<RouteSegment> segments;
  int turn_count = 0;  // segments after the first
  GoalSide goal_side = GoalSide::kUndefined;
};

// ---------------------------------------------------------------------------
// Routing

// Routes with the search's scratch space (costs, parents, heap) kept between
// queries, resized when the graph's size changes; only the result's own
// vectors are allocated per query. Any graph may be passed to any call. Not
// thread-safe; use one Router per thread. A query costs O(E) binding plus
// O((V + E) log V) A*: 3–10 µs median on store graphs of 50–350 nodes
// (benchmarks/gist_core/route_benchmark.cc).
class Router {
 public:
  Router() = default;

  // As the free function Route below.
  Result<RouteResult> Route(const topology::Graph& graph,
                            const map::OccupancyGrid& grid,
                            const Eigen::Vector2d& from_m,
                            const Eigen::Vector2d& to_m,
                            const RouteOptions& options = {});

 private:
  struct HeapEntry {
    double f = 0.0;
    int node = 0;
  };
  std::vector<double> g_;
  std::vector<int> parent_;
  std::vector<uint32_t> stamp_;   // g_/parent_ valid where stamp_ == query_
  std::vector<uint32_t> closed_;  // expanded where closed_ == query_
  std::vector<HeapEntry> heap_;
  uint32_t query_ = 0;
};

// The shortest walk from `from_m` to the goal `to_m` (a product) on `graph`;
// `grid` decides the outside-map and obstacle outcomes. Errors: invalid
// options, non-finite points, an empty grid. Everything else is a status in
// the result (see the file comment).
Result<RouteResult> Route(const topology::Graph& graph,
                          const map::OccupancyGrid& grid,
                          const Eigen::Vector2d& from_m,
                          const Eigen::Vector2d& to_m,
                          const RouteOptions& options = {});

// Chunks a polyline into segments (used by Route, exposed for tests and for
// routes from elsewhere): collinear legs merge while their heading stays
// within turn_threshold_deg of the segment's chord; segments shorter than
// min_segment_length_m are absorbed into the neighbour closer in heading;
// finally neighbours whose chords differ by at most the threshold merge, so
// every turn reported exceeds it. Zero-length legs are ignored. `options` is
// assumed valid.
std::vector<RouteSegment> ChunkSegments(
    const std::vector<Eigen::Vector2d>& path_m, const RouteOptions& options);

// What `gist route --json` prints: status, message, bindings, path, lengths,
// segments, turn count, goal side. Angles in degrees, lengths in metres.
nlohmann::json ToJson(const RouteResult& result);

// Numbered instructions, one per segment, then the goal's side:
//   1. walk 4.2 m
//   2. turn left, walk 3.0 m
//   The goal is on your right, 0.4 m away.
// A failed route is its status and message: "no route (no_path): ...".
std::string FormatRoute(const RouteResult& result);

}  // namespace gist::routing
