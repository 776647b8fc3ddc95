#include "gist/metrics/topology_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "gist/map/line_cells.h"

namespace gist::metrics {
namespace {

double SegmentDistance(const Eigen::Vector2d& p,
                       const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0;
  return (a + t * d - p).norm();
}

struct Segment {
  Eigen::Vector2d a, b;
};

double NearestDistance(const Eigen::Vector2d& p,
                       const std::vector<Segment>& segments) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment& s : segments) {
    best = std::min(best, SegmentDistance(p, s.a, s.b));
  }
  return best;
}

// Calls f(point, weight) at samples along a→b; weights sum to |b − a|.
template <typename F>
void Sample(const Eigen::Vector2d& a,
            const Eigen::Vector2d& b,
            double step,
            F&& f) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int i = 0; i < n; ++i) {
    f(a + (b - a) * ((i + 0.5) / n), len / n);
  }
}

// Occupied cells of `grid` on the Bresenham line between two map points.
int OccupiedCellsOnLine(const map::OccupancyGrid& grid,
                        const Eigen::Vector2d& p,
                        const Eigen::Vector2d& q) {
  int count = 0;
  map::VisitLineCells(grid.CellOf(p), grid.CellOf(q), [&](int col, int row) {
    count +=
        grid.Contains(col, row) && grid.at(col, row) == map::Cell::kOccupied;
    return true;
  });
  return count;
}

// The paper's side rule, the same one routing::GoalSide documents: within
// ±45° of the heading is ahead, beyond ±135° behind.
routing::GoalSide SideOf(const Eigen::Vector2d& heading,
                         const Eigen::Vector2d& direction) {
  const double angle =
      std::atan2(heading.x() * direction.y() - heading.y() * direction.x(),
                 heading.dot(direction)) *
      180.0 / std::numbers::pi;
  if (std::abs(angle) <= 45.0) return routing::GoalSide::kAhead;
  if (std::abs(angle) >= 135.0) return routing::GoalSide::kBehind;
  return angle > 0 ? routing::GoalSide::kLeft : routing::GoalSide::kRight;
}

const scenes::Placement* FindPlacement(const scenes::Scene& scene,
                                       const std::string& sku) {
  for (const auto& p : scene.placements) {
    if (p.sku_id == sku) return &p;
  }
  return nullptr;
}

}  // namespace

TopologyScore ScoreTopology(const topology::Graph& graph,
                            const scenes::AisleGraph& truth,
                            const map::OccupancyGrid& truth_occupancy,
                            const TopologyScoreOptions& options) {
  TopologyScore s;
  s.options = options;
  s.graph_nodes = graph.num_nodes();
  s.graph_edges = graph.num_edges();
  s.graph_length_m = graph.TotalLength_m();

  std::vector<Segment> built, gt;
  for (const auto& e : graph.edges()) {
    built.push_back({graph.node(e.a).position_m, graph.node(e.b).position_m});
  }
  for (const auto& e : truth.edges) {
    gt.push_back({truth.nodes[e.a].p_m, truth.nodes[e.b].p_m});
  }
  for (const Segment& g : gt) {
    Sample(g.a,
           g.b,
           options.sample_step_m,
           [&](const Eigen::Vector2d& p, double w) {
             s.truth_length_m += w;
             if (NearestDistance(p, built) <= options.coverage_tolerance_m)
               s.covered_length_m += w;
           });
  }
  s.coverage =
      s.truth_length_m > 0 ? s.covered_length_m / s.truth_length_m : 0.0;
  for (const Segment& b : built) {
    double near = 0.0, total = 0.0;
    Sample(b.a,
           b.b,
           options.sample_step_m,
           [&](const Eigen::Vector2d& p, double w) {
             total += w;
             if (NearestDistance(p, gt) <= options.spurious_distance_m)
               near += w;
           });
    if (total > 0 && near < 0.5 * total) {
      ++s.spurious_edges;
      s.spurious_length_m += total;
    }
    const int crossed = OccupiedCellsOnLine(truth_occupancy, b.a, b.b);
    if (crossed > 0) {
      ++s.edges_through_obstacles;
      s.obstacle_cells_crossed += crossed;
    }
  }
  return s;
}

topology::Graph MovedGraph(const topology::Graph& graph,
                           const Eigen::Isometry3d& world_gauge) {
  topology::Graph moved;
  for (const topology::Node& n : graph.nodes()) {
    const Eigen::Vector3d w =
        world_gauge * Eigen::Vector3d(n.position_m.x(), 0, -n.position_m.y());
    moved.AddNode({w.x(), -w.z()}, n.kind);
  }
  for (const topology::Edge& e : graph.edges()) moved.AddEdge(e.a, e.b);
  return moved;
}

nlohmann::json ToJson(const TopologyScore& s) {
  return {
      {"coverage_tolerance_m", s.options.coverage_tolerance_m},
      {"spurious_distance_m", s.options.spurious_distance_m},
      {"truth_length_m", s.truth_length_m},
      {"covered_length_m", s.covered_length_m},
      {"coverage", s.coverage},
      {"graph_nodes", s.graph_nodes},
      {"graph_edges", s.graph_edges},
      {"graph_length_m", s.graph_length_m},
      {"spurious_edges", s.spurious_edges},
      {"spurious_length_m", s.spurious_length_m},
      {"edges_through_obstacles", s.edges_through_obstacles},
      {"obstacle_cells_crossed", s.obstacle_cells_crossed},
  };
}

std::vector<ScenarioScore> ScoreScenarios(
    const topology::Graph& graph,
    const map::OccupancyGrid& grid,
    const scenes::Scene& scene,
    const routing::RouteOptions& options) {
  std::vector<ScenarioScore> rows;
  routing::Router router;
  routing::RouteOptions no_virtual = options;
  no_virtual.use_virtual_nodes = false;
  const Eigen::Vector2d entrance_heading(std::cos(scene.entrance.yaw_rad),
                                         std::sin(scene.entrance.yaw_rad));
  const double cos_turn =
      std::cos(options.turn_threshold_deg * std::numbers::pi / 180.0);
  for (const scenes::Scenario& sc : scene.scenarios) {
    ScenarioScore row;
    row.id = sc.id;
    row.target = sc.target;
    row.paper_distance_m = sc.paper_distance_m;
    row.paper_turns = sc.paper_turns;
    row.drawn = sc.drawn;
    row.truth_distance_m = sc.distance_m;
    row.truth_turns = sc.turns;
    row.goal_m = sc.goal_m;
    const scenes::Placement* placement = FindPlacement(scene, sc.sku_id);
    row.product_m =
        placement != nullptr ? placement->position_m.head<2>() : sc.goal_m;

    auto route =
        router.Route(graph, grid, scene.entrance.p_m, row.product_m, options);
    if (route && route->ok()) {
      row.status = route->status;
      row.distance_m = route->length_m;
      row.reach_m = route->reach_distance_m;
      row.turns = route->turn_count;
      if (!route->segments.empty()) {
        const auto& first = route->segments.front();
        const Eigen::Vector2d d = (first.end_m - first.start_m).normalized();
        if (d.dot(entrance_heading) < cos_turn) ++row.turns;
      }
      row.end_to_goal_m = (route->path_m.back() - sc.goal_m).norm();
      row.side = route->goal_side;
      if (placement != nullptr && !route->segments.empty()) {
        const scenes::Fixture* fixture =
            scene.FindFixture(placement->fixture_id);
        if (fixture != nullptr && placement->face >= 0 &&
            placement->face < static_cast<int>(fixture->faces.size())) {
          // The direction of the last leg walked: along the product's edge.
          const auto& path = route->path_m;
          Eigen::Vector2d heading = Eigen::Vector2d::Zero();
          for (size_t k = path.size() - 1; k > 0 && heading.norm() < 1e-6;
               --k) {
            heading = path.back() - path[k - 1];
          }
          row.truth_side =
              SideOf(heading, -fixture->faces[placement->face].normal);
        }
      }
      row.side_correct = row.truth_side != routing::GoalSide::kUndefined &&
                         row.truth_side == row.side;
    } else if (route) {
      row.status = route->status;
    }
    auto snapped = router.Route(
        graph, grid, scene.entrance.p_m, row.product_m, no_virtual);
    if (snapped) {
      row.status_no_virtual = snapped->status;
      if (snapped->ok()) {
        row.distance_no_virtual_m = snapped->length_m;
        row.reach_no_virtual_m = snapped->reach_distance_m;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

ScenarioSummary Summarise(const std::vector<ScenarioScore>& rows) {
  ScenarioSummary s;
  s.scenarios = static_cast<int>(rows.size());
  int snapped = 0;
  for (const ScenarioScore& r : rows) {
    if (r.status_no_virtual == routing::RouteStatus::kOk) {
      ++snapped;
      s.mean_reach_no_virtual_m += r.reach_no_virtual_m;
      s.max_reach_no_virtual_m =
          std::max(s.max_reach_no_virtual_m, r.reach_no_virtual_m);
    }
    if (r.status != routing::RouteStatus::kOk) continue;
    ++s.routed;
    s.mean_reach_m += r.reach_m;
    s.max_reach_m = std::max(s.max_reach_m, r.reach_m);
    s.reach_within_0_5_m += r.reach_m <= 0.5;
    s.side_correct += r.side_correct;
    const double reference_m =
        r.drawn ? r.truth_distance_m : r.paper_distance_m;
    s.turns_match_paper += r.turns == (r.drawn ? r.truth_turns : r.paper_turns);
    if (reference_m > 0 &&
        std::abs(r.distance_m - reference_m) <= 0.15 * reference_m) {
      ++s.distance_within_15pct;
    }
    s.mean_abs_distance_error_m += std::abs(r.distance_m - reference_m);
  }
  if (s.routed > 0) {
    s.mean_reach_m /= s.routed;
    s.mean_abs_distance_error_m /= s.routed;
  }
  if (snapped > 0) s.mean_reach_no_virtual_m /= snapped;
  return s;
}

nlohmann::json ToJson(const ScenarioScore& r) {
  return {
      {"id", r.id},
      {"target", r.target},
      {"paper_distance_m", r.paper_distance_m},
      {"paper_turns", r.paper_turns},
      {"drawn", r.drawn},
      {"truth_distance_m", r.truth_distance_m},
      {"truth_turns", r.truth_turns},
      {"product_m", {r.product_m.x(), r.product_m.y()}},
      {"status", routing::RouteStatusName(r.status)},
      {"distance_m", r.distance_m},
      {"turns", r.turns},
      {"reach_m", r.reach_m},
      {"status_no_virtual", routing::RouteStatusName(r.status_no_virtual)},
      {"distance_no_virtual_m", r.distance_no_virtual_m},
      {"reach_no_virtual_m", r.reach_no_virtual_m},
      {"end_to_goal_m", r.end_to_goal_m},
      {"truth_side", routing::GoalSideName(r.truth_side)},
      {"side", routing::GoalSideName(r.side)},
      {"side_correct", r.side_correct},
  };
}

nlohmann::json ToJson(const ScenarioSummary& s) {
  return {
      {"scenarios", s.scenarios},
      {"routed", s.routed},
      {"mean_reach_m", s.mean_reach_m},
      {"max_reach_m", s.max_reach_m},
      {"mean_reach_no_virtual_m", s.mean_reach_no_virtual_m},
      {"max_reach_no_virtual_m", s.max_reach_no_virtual_m},
      {"reach_within_0_5_m", s.reach_within_0_5_m},
      {"side_correct", s.side_correct},
      {"turns_match_paper", s.turns_match_paper},
      {"distance_within_15pct", s.distance_within_15pct},
      {"mean_abs_distance_error_m", s.mean_abs_distance_error_m},
  };
}

}  // namespace gist::metrics
