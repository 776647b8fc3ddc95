#include "gist/topology/graph.h"

#include "gist/common/status.h"

namespace gist::topology {

std::string_view NodeKindName(NodeKind kind) {
  switch (kind) {
    case NodeKind::kJunction:
      return "junction";
    case NodeKind::kTurn:
      return "turn";
    case NodeKind::kEndpoint:
      return "endpoint";
  }
  return "junction";
}

int Graph::AddNode(const Eigen::Vector2d& position_m, NodeKind kind) {
  const int id = num_nodes();
  nodes_.push_back(Node{id, position_m, kind});
  adjacency_.emplace_back();
  return id;
}

int Graph::AddEdge(int a, int b) {
  GIST_CHECK(a != b, "an edge joins two distinct nodes");
  GIST_CHECK(a >= 0 && b >= 0 && a < num_nodes() && b < num_nodes(),
             "edge end is not a node");
  const int id = num_edges();
  edges_.push_back(
      Edge{id, a, b, (nodes_[a].position_m - nodes_[b].position_m).norm()});
  adjacency_[a].emplace_back(id, b);
  adjacency_[b].emplace_back(id, a);
  return id;
}

double Graph::TotalLength_m() const {
  double total = 0.0;
  for (const Edge& e : edges_) total += e.length_m;
  return total;
}

}  // namespace gist::topology
