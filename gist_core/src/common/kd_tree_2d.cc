#include "gist/common/kd_tree_2d.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "gist/common/status.h"

namespace gist {

// The k best so far, kept sorted by (distance_sq, index): k is small (5), so
// insertion into a sorted array beats a binary heap.
struct KdTree2d::Heap {
  int k = 0;
  int n = 0;
  double bound_sq = 0;  // max distance, tightened to the k-th once full
  Neighbor* items = nullptr;

  bool Better(double d, int index, const Neighbor& than) const {
    return d < than.distance_sq ||
           (d == than.distance_sq && index < than.index);
  }
  // Candidates farther than this cannot enter (equal ones may, on index).
  double worst() const { return bound_sq; }

  void Offer(double d, int index) {
    if (d > bound_sq) return;
    if (n == k && !Better(d, index, items[n - 1])) return;
    int i = n == k ? n - 1 : n++;
    while (i > 0 && Better(d, index, items[i - 1])) {
      items[i] = items[i - 1];
      --i;
    }
    items[i] = {index, d};
    if (n == k) bound_sq = items[n - 1].distance_sq;
  }
};

KdTree2d::KdTree2d(const std::vector<Eigen::Vector2d>& points, int leaf_size) {
  GIST_CHECK(leaf_size >= 1, "KdTree2d leaf_size must be >= 1");
  const int n = static_cast<int>(points.size());
  index_.resize(n);
  std::iota(index_.begin(), index_.end(), 0);
  xs_.resize(n);
  ys_.resize(n);
  for (int i = 0; i < n; ++i) {
    GIST_CHECK(points[i].allFinite(), "KdTree2d point is not finite");
    xs_[i] = points[i].x();
    ys_[i] = points[i].y();
  }
  if (n == 0) return;
  nodes_.reserve(static_cast<size_t>(4 * n / leaf_size + 2));
  Build(0, n, leaf_size);
  // Reorder the coordinates into tree order so that leaves scan contiguously.
  std::vector<double> x(n), y(n);
  for (int i = 0; i < n; ++i) {
    x[i] = points[index_[i]].x();
    y[i] = points[index_[i]].y();
  }
  xs_ = std::move(x);
  ys_ = std::move(y);
}

int KdTree2d::Build(int begin, int end, int leaf_size) {
  Node node;
  node.begin = begin;
  node.end = end;
  node.lo_x = node.lo_y = std::numeric_limits<double>::infinity();
  node.hi_x = node.hi_y = -std::numeric_limits<double>::infinity();
  for (int i = begin; i < end; ++i) {
    const int p = index_[i];
    node.lo_x = std::min(node.lo_x, xs_[p]);
    node.hi_x = std::max(node.hi_x, xs_[p]);
    node.lo_y = std::min(node.lo_y, ys_[p]);
    node.hi_y = std::max(node.hi_y, ys_[p]);
  }
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (end - begin <= leaf_size) return id;
  const bool split_x = node.hi_x - node.lo_x >= node.hi_y - node.lo_y;
  const std::vector<double>& c = split_x ? xs_ : ys_;
  const int mid = begin + (end - begin) / 2;
  // Ties broken by index keep the build deterministic across libraries.
  std::nth_element(
      index_.begin() + begin,
      index_.begin() + mid,
      index_.begin() + end,
      [&](int a, int b) { return c[a] < c[b] || (c[a] == c[b] && a < b); });
  const int left = Build(begin, mid, leaf_size);
  const int right = Build(mid, end, leaf_size);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

namespace {
inline double BoxDistanceSq(
    double lo_x, double lo_y, double hi_x, double hi_y, double qx, double qy) {
  const double dx = qx < lo_x ? lo_x - qx : (qx > hi_x ? qx - hi_x : 0.0);
  const double dy = qy < lo_y ? lo_y - qy : (qy > hi_y ? qy - hi_y : 0.0);
  return dx * dx + dy * dy;
}
}  // namespace

void KdTree2d::Search(int id, double qx, double qy, Heap& heap) const {
  const Node& node = nodes_[id];
  if (node.left < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const double dx = xs_[i] - qx, dy = ys_[i] - qy;
      heap.Offer(dx * dx + dy * dy, index_[i]);
    }
    return;
  }
  const Node& a = nodes_[node.left];
  const Node& b = nodes_[node.right];
  const double da = BoxDistanceSq(a.lo_x, a.lo_y, a.hi_x, a.hi_y, qx, qy);
  const double db = BoxDistanceSq(b.lo_x, b.lo_y, b.hi_x, b.hi_y, qx, qy);
  // Nearer child first; a box exactly at the bound may still hold a tie with
  // a lower index, so only strictly farther boxes are pruned.
  if (da <= db) {
    if (da <= heap.worst()) Search(node.left, qx, qy, heap);
    if (db <= heap.worst()) Search(node.right, qx, qy, heap);
  } else {
    if (db <= heap.worst()) Search(node.right, qx, qy, heap);
    if (da <= heap.worst()) Search(node.left, qx, qy, heap);
  }
}

int KdTree2d::Knn(const Eigen::Vector2d& query,
                  int k,
                  double max_distance_sq,
                  Neighbor* out) const {
  GIST_CHECK(k >= 1 && k <= kMaxK, "KdTree2d::Knn k must be in [1, 64]");
  if (nodes_.empty() || !(max_distance_sq >= 0)) return 0;
  Heap heap;
  heap.k = k;
  heap.bound_sq = max_distance_sq;
  heap.items = out;
  const Node& root = nodes_[0];
  if (BoxDistanceSq(
          root.lo_x, root.lo_y, root.hi_x, root.hi_y, query.x(), query.y()) >
      max_distance_sq)
    return 0;
  Search(0, query.x(), query.y(), heap);
  return heap.n;
}

void KdTree2d::Collect(
    int id, double qx, double qy, double r_sq, std::vector<int>* out) const {
  const Node& node = nodes_[id];
  if (BoxDistanceSq(node.lo_x, node.lo_y, node.hi_x, node.hi_y, qx, qy) > r_sq)
    return;
  if (node.left < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const double dx = xs_[i] - qx, dy = ys_[i] - qy;
      if (dx * dx + dy * dy <= r_sq) out->push_back(index_[i]);
    }
    return;
  }
  Collect(node.left, qx, qy, r_sq, out);
  Collect(node.right, qx, qy, r_sq, out);
}

int KdTree2d::Radius(const Eigen::Vector2d& query,
                     double radius_sq,
                     std::vector<int>* out) const {
  const size_t before = out->size();
  if (!nodes_.empty() && radius_sq >= 0)
    Collect(0, query.x(), query.y(), radius_sq, out);
  std::sort(out->begin() + static_cast<std::ptrdiff_t>(before), out->end());
  return static_cast<int>(out->size() - before);
}

std::vector<KdTree2d::Neighbor> KdTree2d::Knn(const Eigen::Vector2d& query,
                                              int k,
                                              double max_distance_sq) const {
  std::vector<Neighbor> out(static_cast<size_t>(std::clamp(k, 1, kMaxK)));
  out.resize(static_cast<size_t>(Knn(query, k, max_distance_sq, out.data())));
  return out;
}

}  // namespace gist
