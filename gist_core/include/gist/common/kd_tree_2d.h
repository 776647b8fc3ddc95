// A static 2-D KD-tree for k-nearest-neighbour queries over a few thousand
// points (zone voting, paper §4.1: every free cell asks for its 5 nearest
// products).
//
//   KdTree2d tree(points);                         // O(n log n)
//   KdTree2d::Neighbor nn[5];
//   int n = tree.Knn(query, 5, max_distance_m * max_distance_m, nn);
//   // nn[0..n) sorted by (distance, index)
//
// The tree splits the larger extent of each node's bounding box at the median
// down to leaves of `leaf_size` points and prunes by the distance to a
// child's bounding box. Results are exact and deterministic: ties in distance
// go to the lower point index, so Knn equals a brute-force scan sorted by
// (squared distance, index). Queries are const and may run concurrently.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace gist {

class KdTree2d {
 public:
  struct Neighbor {
    int index = -1;            // into the points given to the constructor
    double distance_sq = 0.0;  // squared Euclidean distance to the query
  };

  // Largest k Knn accepts.
  static constexpr int kMaxK = 64;

  KdTree2d() = default;
  // `points` may be empty (every query then finds nothing). Non-finite
  // coordinates are a precondition violation (GIST_CHECK). leaf_size >= 1.
  explicit KdTree2d(const std::vector<Eigen::Vector2d>& points,
                    int leaf_size = 8);

  int size() const { return static_cast<int>(xs_.size()); }

  // The up to k (1 <= k <= kMaxK) nearest points with squared distance <=
  // max_distance_sq, written to out[0..n) sorted by (distance_sq, index);
  // returns n. O(log n + k) on well-spread points.
  int Knn(const Eigen::Vector2d& query,
          int k,
          double max_distance_sq,
          Neighbor* out) const;
  int Knn(const Eigen::Vector2d& query, int k, Neighbor* out) const {
    return Knn(query, k, std::numeric_limits<double>::infinity(), out);
  }
  std::vector<Neighbor> Knn(
      const Eigen::Vector2d& query,
      int k,
      double max_distance_sq = std::numeric_limits<double>::infinity()) const;

  // Appends to `out` the indices of all points with squared distance <=
  // radius_sq, in ascending index order; returns how many were appended.
  int Radius(const Eigen::Vector2d& query,
             double radius_sq,
             std::vector<int>* out) const;

 private:
  struct Node {
    double lo_x, lo_y, hi_x, hi_y;  // bounding box of the node's points
    int begin, end;                 // point range in tree order
    int left = -1, right = -1;      // children; -1 for a leaf
  };
  struct Heap;

  int Build(int begin, int end, int leaf_size);
  void Search(int node, double qx, double qy, Heap& heap) const;
  void Collect(
      int node, double qx, double qy, double r_sq, std::vector<int>* out) const;

  std::vector<Node> nodes_;
  // Points in tree order (structure of arrays) and their original indices.
  std::vector<double> xs_, ys_;
  std::vector<int> index_;
};

}  // namespace gist
