// Scores of the navigation graph and of routes on it against the generator's
// ground truth (issue "Occupancy, topology graph and routing").
//
//   TopologyScore topo = ScoreTopology(graph, scene.aisle_graph, truth_grid);
//   std::vector<ScenarioScore> rows = ScoreScenarios(graph, built_grid, scene);
//   ScenarioSummary summary = Summarise(rows);
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/map/occupancy_grid.h"
#include "gist/routing/route.h"
#include "gist/scenes/scene.h"
#include "gist/topology/graph.h"

namespace gist::metrics {

struct TopologyScoreOptions {
  // A ground-truth aisle point is covered when a graph edge passes within
  // this distance. Issue: 0.3 m.
  double coverage_tolerance_m = 0.3;
  // A graph edge is spurious when less than half of its length lies within
  // this distance of a ground-truth aisle centreline: about half the
  // narrowest aisle, so an edge along any aisle counts as real.
  double spurious_distance_m = 0.6;
  // Spacing of the samples along edges. Metres.
  double sample_step_m = 0.05;
};

struct TopologyScore {
  TopologyScoreOptions options;
  double truth_length_m = 0.0;    // total ground-truth aisle length
  double covered_length_m = 0.0;  // of it, within the coverage tolerance
  double coverage = 0.0;          // covered / truth
  int graph_nodes = 0;
  int graph_edges = 0;
  double graph_length_m = 0.0;
  int spurious_edges = 0;
  double spurious_length_m = 0.0;
  // Edges whose Bresenham line crosses a ground-truth occupied cell, and
  // their number of such cells: must be zero for a walkable graph.
  int edges_through_obstacles = 0;
  int obstacle_cells_crossed = 0;
};

TopologyScore ScoreTopology(const topology::Graph& graph,
                            const scenes::AisleGraph& truth,
                            const map::OccupancyGrid& truth_occupancy,
                            const TopologyScoreOptions& options = {});
nlohmann::json ToJson(const TopologyScore& score);

// The graph moved by a floor gauge — a rotation about world +y and a floor
// translation, as the trajectory's alignment to the truth gives it — into
// the truth's frame (map (x, y) is world (x, −z)): the graph scored with the
// gauge of the walk's first pose removed.
topology::Graph MovedGraph(const topology::Graph& graph,
                           const Eigen::Isometry3d& world_gauge);

// One of the scene's scenarios routed on the built graph from the entrance
// to the ground-truth position of its product.
struct ScenarioScore {
  std::string id;      // "s01"
  std::string target;  // "Laxmi Chana Dal"
  double paper_distance_m = 0.0;
  int paper_turns = 0;
  // Drawn at random after stocking (scenes::Scenario::drawn): no paper
  // reference, so the summary holds the route to the truth's instead.
  bool drawn = false;
  double truth_distance_m = 0.0;  // the generator's aisle-graph route
  int truth_turns = 0;
  Eigen::Vector2d product_m = Eigen::Vector2d::Zero();  // front of its run
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();     // where one stands

  routing::RouteStatus status = routing::RouteStatus::kNotRun;
  double distance_m = 0.0;  // with virtual nodes
  // Turns counted as the paper and the generator count them: from the
  // entrance heading, so a first segment off it is a turn.
  int turns = 0;
  double reach_m = 0.0;  // route end → product, virtual nodes
  routing::RouteStatus status_no_virtual = routing::RouteStatus::kNotRun;
  double distance_no_virtual_m = 0.0;
  double reach_no_virtual_m = 0.0;  // route end (a graph node) → product
  // End of the route → where a shopper stands for the product: > ~1 m means
  // the route ends in another aisle.
  double end_to_goal_m = 0.0;
  // The shelf face's side relative to the last segment's heading, and the
  // side the route reports; correct when equal.
  routing::GoalSide truth_side = routing::GoalSide::kUndefined;
  routing::GoalSide side = routing::GoalSide::kUndefined;
  bool side_correct = false;
};

// Routes every scenario of `scene` on `graph` (binding with `grid`, the
// built map), with and without virtual nodes.
std::vector<ScenarioScore> ScoreScenarios(
    const topology::Graph& graph,
    const map::OccupancyGrid& grid,
    const scenes::Scene& scene,
    const routing::RouteOptions& options = {});

struct ScenarioSummary {
  int scenarios = 0;
  int routed = 0;  // status ok
  double mean_reach_m = 0.0;
  double max_reach_m = 0.0;
  double mean_reach_no_virtual_m = 0.0;
  double max_reach_no_virtual_m = 0.0;
  int reach_within_0_5_m = 0;  // the paper's 0.1–0.5 m claim
  int side_correct = 0;
  // Against the reference: the paper's table, or for a drawn scenario the
  // ground-truth route (the keys keep the paper's name).
  int turns_match_paper = 0;
  // |distance − reference| / reference ≤ 15 %, the generator's own
  // tolerance.
  int distance_within_15pct = 0;
  double mean_abs_distance_error_m = 0.0;  // vs the reference
};
ScenarioSummary Summarise(const std::vector<ScenarioScore>& rows);

nlohmann::json ToJson(const ScenarioScore& row);
nlohmann::json ToJson(const ScenarioSummary& summary);

}  // namespace gist::metrics
