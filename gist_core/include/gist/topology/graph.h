// The navigation graph of a store (paper §3.4): nodes at skeleton junctions,
// turns and dead ends, joined by straight edges that a line-of-sight check on
// the occupancy grid has found traversable. Positions are in the map frame
// (metres on the floor, the frame of map::OccupancyGrid).
//
//   topology::Graph graph;
//   int a = graph.AddNode({0, 0}, topology::NodeKind::kEndpoint);
//   int b = graph.AddNode({4, 0}, topology::NodeKind::kJunction);
//   graph.AddEdge(a, b);                 // length 4 m
//   for (const auto& [edge, next] : graph.neighbours(a)) { ... }
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <utility>
#include <vector>

namespace gist::topology {

enum class NodeKind {
  kJunction,  // skeleton pixel of degree >= 3 (after merging)
  kTurn,      // heading change over the sliding window above the threshold
  kEndpoint,  // end of a dead-end branch
};
std::string_view NodeKindName(NodeKind kind);  // "junction", "turn", "endpoint"

struct Node {
  int id = 0;  // index into Graph::nodes()
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  NodeKind kind = NodeKind::kJunction;
};

// A straight, undirected edge between two distinct nodes.
struct Edge {
  int id = 0;  // index into Graph::edges()
  int a = 0;   // node ids
  int b = 0;
  double length_m = 0.0;  // Euclidean distance between the two nodes
};

class Graph {
 public:
  // Returns the new node's id (= its index).
  int AddNode(const Eigen::Vector2d& position_m, NodeKind kind);
  // Returns the new edge's id. GIST_CHECKs distinct, existing nodes; a
  // second edge between the same pair is allowed but pointless.
  int AddEdge(int a, int b);

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Edge>& edges() const { return edges_; }
  const Node& node(int id) const { return nodes_[id]; }
  const Edge& edge(int id) const { return edges_[id]; }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  int num_edges() const { return static_cast<int>(edges_.size()); }
  bool empty() const { return nodes_.empty(); }

  // (edge id, neighbour node id) for every edge at `node`, in insertion order.
  const std::vector<std::pair<int, int>>& neighbours(int node) const {
    return adjacency_[node];
  }
  // The end of `edge` that is not `node`.
  int Other(int edge, int node) const {
    const Edge& e = edges_[edge];
    return e.a == node ? e.b : e.a;
  }
  double TotalLength_m() const;

 private:
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::vector<std::vector<std::pair<int, int>>> adjacency_;
};

}  // namespace gist::topology
