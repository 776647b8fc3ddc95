// The navigation graph from an occupancy grid (paper §3.4).
//
// 1. Traversable space: the grid's free cells, with specks of non-free space
//    smaller than `max_hole_area_m2` filled (depth noise would otherwise put a
//    loop of skeleton around each), eroded by `clearance_m`, and free islands
//    smaller than `min_free_area_m2` dropped.
// 2. Zhang–Suen skeleton of it (topology::ThinZhangSuen, = OpenCV's).
// 3. Pixel graph: skeleton pixels of degree >= 3 are junctions (adjacent ones
//    form one junction), degree 1 are dead ends; the pixel chains between them
//    are traced.
// 4. Turn points along each chain: the heading change between the window
//    before and the window after a pixel exceeds `turn_threshold_deg` (paper:
//    60°); the sharpest pixel of each run of such pixels becomes a node.
// 5. Hierarchical merge: the shortest chain whose ends are closer than
//    `merge_radius_m` is contracted, then the next, until none is left
//    (agglomerative clustering along the skeleton, so nodes on two sides of a
//    thin shelf never merge).
// 6. Dead-end spurs shorter than `min_spur_length_m` are pruned; a node left
//    with two straight-on chains is dissolved.
// 7. Edges are straight lines between nodes. Each is checked for line of
//    sight on the full-resolution traversable grid (Bresenham) and against
//    its chain (no pixel farther than `max_chord_deviation_m`); an edge that
//    fails is split at the chain pixel farthest from the chord (a new turn
//    node) until its pieces pass, and removed if it cannot pass.
//
//   GIST_ASSIGN_OR_RETURN(topology::Topology topo,
//                         topology::BuildTopology(grid, {}));
//   topo.graph.num_nodes();  topo.stats.removed_edges;
//
// Cost: linear in grid cells for steps 1–3, plus the chains' pixels for the
// rest; a few milliseconds for a 20 × 20 m store at 0.05 m/px.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string_view>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/graph.h"

namespace gist::topology {

struct TopologyOptions {
  // Non-free components (occupied or unknown) enclosed by free space and
  // smaller than this become traversable: specks of depth noise on the floor.
  // A real obstacle this small (a 0.3 m post) is also filled, which only
  // matters to line of sight. m², >= 0; 0 fills nothing.
  double max_hole_area_m2 = 0.1;

  // Free space closer than this to a non-free cell is not traversable (the
  // free mask is eroded by a disk of this radius): a walker's half-width, so
  // gaps narrower than twice it are closed and edges keep this distance from
  // shelves. Metres, in [0, 5). 0.2 m keeps a 1.2 m aisle 0.8 m wide.
  double clearance_m = 0.2;

  // Free components smaller than this are not part of the map: islands seen
  // through gaps in shelving, behind counters. m², >= 0.
  double min_free_area_m2 = 1.0;

  // Heading change between the windows before and after a skeleton pixel
  // that makes it a turn point. Paper: 60°. Range (0, 180).
  double turn_threshold_deg = 60.0;

  // Length of each of the two windows of the turn detector, along the
  // skeleton. Metres, > 0. About half a narrow aisle's width: long enough to
  // ignore pixel staircases, short enough to place a corner to ~0.1 m.
  double turn_window_m = 0.5;

  // Nodes joined by a skeleton chain shorter than this merge into one.
  // Metres, >= 0. Paper: "a small threshold radius"; 0.6 m joins the
  // junction clusters Zhang–Suen leaves at aisle crossings (aisles ~1.2–2 m).
  double merge_radius_m = 0.6;

  // An edge stands for its skeleton chain only if no chain pixel is farther
  // than this from the straight edge; otherwise the chain is split at its
  // farthest pixel (Douglas–Peucker), so a U around a gondola end stays a U
  // even where its chord happens to be walkable. Metres, > 0; about the
  // coverage tolerance the metrics use.
  double max_chord_deviation_m = 0.3;

  // Dead-end chains shorter than this are pruned (the skeleton's whiskers
  // into corners). Metres, >= 0. Real dead ends (an aisle ending at a wall)
  // are longer than half an aisle width and survive.
  double min_spur_length_m = 1.0;

  // Graph components shorter than this in total are dropped. Metres, >= 0.
  double min_component_length_m = 2.0;

  // InvalidArgument naming the field, e.g.
  // "topology.merge_radius_m = -1: must be >= 0".
  Status Validate() const;
};

nlohmann::json ToJson(const TopologyOptions& options);
// Strict: unknown keys are errors naming them; absent keys keep defaults.
Result<TopologyOptions> TopologyOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source);

// What each step did, for logs and metrics.
struct TopologyStats {
  int64_t traversable_cells = 0;
  int holes_filled = 0;
  int islands_dropped = 0;
  int64_t skeleton_pixels = 0;
  int junction_pixels = 0;
  int endpoint_pixels = 0;
  int chains = 0;
  int turn_points = 0;
  int merged_nodes = 0;  // nodes absorbed by the hierarchical merge
  int pruned_spurs = 0;
  int dissolved_nodes = 0;  // degree-2 nodes on a straight run
  int split_edges = 0;      // splits made so that edges keep line of sight
  int removed_edges = 0;    // edges that could not be made traversable
  int dropped_components = 0;
};
nlohmann::json ToJson(const TopologyStats& stats);

struct Topology {
  Graph graph;
  // CV_8UC1, 255 where traversable; row r is grid row r (row 0 = smallest y,
  // i.e. *not* the PGM's top-first order).
  cv::Mat traversable;
  // CV_8UC1 Zhang–Suen skeleton of `traversable`, same layout.
  cv::Mat skeleton;
  TopologyStats stats;
};

// Builds the graph. Errors: invalid options; a grid with no traversable
// space is a FailedPrecondition ("the map has no free space").
Result<Topology> BuildTopology(const map::OccupancyGrid& grid,
                               const TopologyOptions& options);

// True when every cell of the Bresenham line from cell a to cell b is
// nonzero in `mask` (CV_8UC1, row = grid row). Cells outside the mask fail.
bool LineOfSight(const cv::Mat& mask, Eigen::Vector2i a, Eigen::Vector2i b);

}  // namespace gist::topology
