#include "gist/topology/topology_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/map/line_cells.h"
#include "gist/topology/thinning.h"

namespace gist::topology {
namespace {

// 8-neighbourhood, counter-clockwise from +x.
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

// Checks of every field, shared by Validate() and FromJson (with its prefix).
Status CheckOptions(const TopologyOptions& o, const std::string& prefix) {
  auto fail = [&](std::string_view field, double value, std::string_view what) {
    return InvalidArgument(StrFormat("%s.%s = %g: must be %s",
                                     prefix.c_str(),
                                     std::string(field).c_str(),
                                     value,
                                     std::string(what).c_str()));
  };
  if (!(o.max_hole_area_m2 >= 0) || !std::isfinite(o.max_hole_area_m2))
    return fail("max_hole_area_m2", o.max_hole_area_m2, ">= 0");
  if (!(o.clearance_m >= 0) || !(o.clearance_m < 5))
    return fail("clearance_m", o.clearance_m, "in [0, 5)");
  if (!(o.min_free_area_m2 >= 0) || !std::isfinite(o.min_free_area_m2))
    return fail("min_free_area_m2", o.min_free_area_m2, ">= 0");
  if (!(o.turn_threshold_deg > 0 && o.turn_threshold_deg < 180))
    return fail("turn_threshold_deg", o.turn_threshold_deg, "in (0, 180)");
  if (!(o.turn_window_m > 0) || !std::isfinite(o.turn_window_m))
    return fail("turn_window_m", o.turn_window_m, "> 0");
  if (!(o.merge_radius_m >= 0) || !std::isfinite(o.merge_radius_m))
    return fail("merge_radius_m", o.merge_radius_m, ">= 0");
  if (!(o.max_chord_deviation_m > 0) || !std::isfinite(o.max_chord_deviation_m))
    return fail("max_chord_deviation_m", o.max_chord_deviation_m, "> 0");
  if (!(o.min_spur_length_m >= 0) || !std::isfinite(o.min_spur_length_m))
    return fail("min_spur_length_m", o.min_spur_length_m, ">= 0");
  if (!(o.min_component_length_m >= 0) ||
      !std::isfinite(o.min_component_length_m))
    return fail("min_component_length_m", o.min_component_length_m, ">= 0");
  return Ok();
}

// ---------------------------------------------------------------------------
// The working graph: nodes in pixel coordinates (x = column, y = grid row),
// edges carrying the skeleton chain they came from.

struct WorkNode {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  bool junction = false;  // came from a degree >= 3 pixel cluster
  bool alive = true;
};

struct WorkEdge {
  int a = 0;
  int b = 0;
  std::vector<cv::Point> pixels;  // a's pixel ... b's pixel
  double length_px = 0.0;
  bool alive = true;
};

Eigen::Vector2i Cell(const Eigen::Vector2d& p) {
  return Eigen::Vector2i(static_cast<int>(std::lround(p.x())),
                         static_cast<int>(std::lround(p.y())));
}

double ChainLength(const std::vector<cv::Point>& pixels) {
  double length = 0.0;
  for (size_t i = 1; i < pixels.size(); ++i) {
    const int dx = std::abs(pixels[i].x - pixels[i - 1].x);
    const int dy = std::abs(pixels[i].y - pixels[i - 1].y);
    length += (dx + dy == 2) ? std::numbers::sqrt2 : 1.0 * (dx + dy);
  }
  return length;
}

Eigen::Vector2d ToVec(const cv::Point& p) { return Eigen::Vector2d(p.x, p.y); }

double AngleBetweenDeg(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
  const double nu = u.norm(), nv = v.norm();
  if (nu == 0 || nv == 0) return 0.0;
  const double c = std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

class WorkGraph {
 public:
  int AddNode(const Eigen::Vector2d& p, bool junction) {
    nodes.push_back({p, junction, true});
    incident.emplace_back();
    return static_cast<int>(nodes.size()) - 1;
  }
  int AddEdge(int a, int b, std::vector<cv::Point> pixels) {
    WorkEdge e;
    e.a = a;
    e.b = b;
    e.length_px = ChainLength(pixels);
    e.pixels = std::move(pixels);
    edges.push_back(std::move(e));
    const int id = static_cast<int>(edges.size()) - 1;
    incident[a].push_back(id);
    if (b != a) incident[b].push_back(id);
    return id;
  }
  void RemoveEdge(int e) { edges[e].alive = false; }
  // Alive edges at n (a self-loop listed once).
  std::vector<int> EdgesAt(int n) const {
    std::vector<int> out;
    for (int e : incident[n]) {
      if (edges[e].alive) out.push_back(e);
    }
    return out;
  }
  int Degree(int n) const {
    int d = 0;
    for (int e : incident[n]) {
      if (edges[e].alive) d += (edges[e].a == edges[e].b) ? 2 : 1;
    }
    return d;
  }
  // Moves every edge of `from` onto `to` and retires `from`.
  void Absorb(int to, int from) {
    for (int e : incident[from]) {
      if (!edges[e].alive) continue;
      if (edges[e].a == from) edges[e].a = to;
      if (edges[e].b == from) edges[e].b = to;
      incident[to].push_back(e);
    }
    incident[from].clear();
    nodes[from].alive = false;
    // A self-loop may now be listed twice at `to`.
    auto& list = incident[to];
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  // The chain of e oriented to start at node n.
  std::vector<cv::Point> ChainFrom(int e, int n) const {
    std::vector<cv::Point> pixels = edges[e].pixels;
    if (edges[e].a != n) std::reverse(pixels.begin(), pixels.end());
    return pixels;
  }

  std::vector<WorkNode> nodes;
  std::vector<WorkEdge> edges;
  std::vector<std::vector<int>> incident;
};

// Free cells with small holes filled and small islands dropped.
cv::Mat TraversableMask(const map::OccupancyGrid& grid,
                        const TopologyOptions& options,
                        TopologyStats& stats) {
  const int w = grid.width(), h = grid.height();
  cv::Mat free(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r) {
    auto* row = free.ptr<uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      row[c] = grid.at(c, r) == map::Cell::kFree ? 255 : 0;
    }
  }
  const double cell_area = grid.resolution_m() * grid.resolution_m();
  cv::Mat labels, comp, centroids;
  // Holes: 4-connected non-free components not touching the border (the
  // complement of 8-connected foreground).
  if (options.max_hole_area_m2 > 0) {
    cv::Mat non_free = 255 - free;
    const int n =
        cv::connectedComponentsWithStats(non_free, labels, comp, centroids, 4);
    std::vector<uint8_t> fill(n, 0);
    for (int l = 1; l < n; ++l) {
      const int left = comp.at<int>(l, cv::CC_STAT_LEFT);
      const int top = comp.at<int>(l, cv::CC_STAT_TOP);
      const int width = comp.at<int>(l, cv::CC_STAT_WIDTH);
      const int height = comp.at<int>(l, cv::CC_STAT_HEIGHT);
      const bool border =
          left == 0 || top == 0 || left + width == w || top + height == h;
      const double area = comp.at<int>(l, cv::CC_STAT_AREA) * cell_area;
      if (!border && area < options.max_hole_area_m2) {
        fill[l] = 1;
        ++stats.holes_filled;
      }
    }
    if (stats.holes_filled > 0) {
      for (int r = 0; r < h; ++r) {
        const int* lab = labels.ptr<int>(r);
        uint8_t* row = free.ptr<uint8_t>(r);
        for (int c = 0; c < w; ++c) {
          if (fill[lab[c]]) row[c] = 255;
        }
      }
    }
  }
  // Keep clear of obstacles: a walker is not a point, and the ragged edge of
  // a scanned map grows skeleton whiskers into every nook.
  if (options.clearance_m > 0) {
    const int r = static_cast<int>(
        std::lround(options.clearance_m / grid.resolution_m()));
    if (r > 0) {
      const cv::Mat disk = cv::getStructuringElement(
          cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
      cv::erode(free,
                free,
                disk,
                cv::Point(-1, -1),
                1,
                cv::BORDER_CONSTANT,
                cv::Scalar(0));
    }
  }
  const int n = cv::connectedComponentsWithStats(
      free, labels, comp, centroids, 8, CV_32S);
  std::vector<uint8_t> drop(n, 0);
  for (int l = 1; l < n; ++l) {
    if (comp.at<int>(l, cv::CC_STAT_AREA) * cell_area <
        options.min_free_area_m2) {
      drop[l] = 1;
      ++stats.islands_dropped;
    }
  }
  for (int r = 0; r < h; ++r) {
    const int* lab = labels.ptr<int>(r);
    uint8_t* row = free.ptr<uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      if (drop[lab[c]]) row[c] = 0;
    }
  }
  stats.traversable_cells = cv::countNonZero(free);
  return free;
}

// Steps 3–4: pixel graph, chains, turn points.
class SkeletonTracer {
 public:
  SkeletonTracer(const cv::Mat& skeleton,
                 const TopologyOptions& options,
                 double resolution_m,
                 TopologyStats& stats)
      : skel_(skeleton),
        w_(skeleton.cols),
        h_(skeleton.rows),
        options_(options),
        stats_(stats) {
    window_px_ = std::max(
        2, static_cast<int>(std::lround(options.turn_window_m / resolution_m)));
  }

  void Trace(WorkGraph& g) {
    degree_.assign(static_cast<size_t>(w_) * h_, -1);
    for (int y = 0; y < h_; ++y) {
      for (int x = 0; x < w_; ++x) {
        if (!On(x, y)) continue;
        ++stats_.skeleton_pixels;
        int d = 0;
        for (int k = 0; k < 8; ++k) d += On(x + kDx[k], y + kDy[k]);
        degree_[Idx(x, y)] = d;
        if (d >= 3) ++stats_.junction_pixels;
        if (d == 1) ++stats_.endpoint_pixels;
      }
    }
    // Key pixels (degree != 2) grouped into 8-connected clusters = nodes.
    node_of_.assign(degree_.size(), -1);
    for (int y = 0; y < h_; ++y) {
      for (int x = 0; x < w_; ++x) {
        if (!IsKey(x, y) || node_of_[Idx(x, y)] >= 0) continue;
        std::vector<cv::Point> cluster{{x, y}};
        node_of_[Idx(x, y)] = -2;
        bool junction = false;
        for (size_t i = 0; i < cluster.size(); ++i) {
          const cv::Point p = cluster[i];
          junction |= degree_[Idx(p.x, p.y)] >= 3;
          for (int k = 0; k < 8; ++k) {
            const int nx = p.x + kDx[k], ny = p.y + kDy[k];
            if (IsKey(nx, ny) && node_of_[Idx(nx, ny)] == -1) {
              node_of_[Idx(nx, ny)] = -2;
              cluster.push_back({nx, ny});
            }
          }
        }
        if (cluster.size() == 1 && degree_[Idx(x, y)] == 0) {
          node_of_[Idx(x, y)] = -3;  // an isolated pixel: no node
          continue;
        }
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        for (const cv::Point& p : cluster) mean += ToVec(p);
        mean /= static_cast<double>(cluster.size());
        const int id = g.AddNode(mean, junction);
        for (const cv::Point& p : cluster) node_of_[Idx(p.x, p.y)] = id;
        clusters_.push_back(std::move(cluster));
      }
    }
    visited_.assign(degree_.size(), 0);
    for (size_t c = 0; c < clusters_.size(); ++c) {
      for (const cv::Point& p : clusters_[c]) {
        for (int k = 0; k < 8; ++k) {
          const int nx = p.x + kDx[k], ny = p.y + kDy[k];
          if (!On(nx, ny) || IsKey(nx, ny) || visited_[Idx(nx, ny)]) continue;
          TraceChain(g, static_cast<int>(c), p, {nx, ny});
        }
      }
    }
    // Rings with no key pixel: start a node anywhere on them.
    for (int y = 0; y < h_; ++y) {
      for (int x = 0; x < w_; ++x) {
        if (!On(x, y) || IsKey(x, y) || visited_[Idx(x, y)]) continue;
        const int id = g.AddNode(Eigen::Vector2d(x, y), false);
        node_of_[Idx(x, y)] = id;
        visited_[Idx(x, y)] = 1;
        for (int k = 0; k < 8; ++k) {
          const int nx = x + kDx[k], ny = y + kDy[k];
          if (On(nx, ny) && !visited_[Idx(nx, ny)]) {
            TraceChain(g, id, {x, y}, {nx, ny});
            break;
          }
        }
      }
    }
  }

 private:
  bool On(int x, int y) const {
    return x >= 0 && y >= 0 && x < w_ && y < h_ && skel_.at<uint8_t>(y, x);
  }
  bool IsKey(int x, int y) const { return On(x, y) && degree_[Idx(x, y)] != 2; }
  size_t Idx(int x, int y) const {
    return static_cast<size_t>(y) * w_ + static_cast<size_t>(x);
  }

  // Follows degree-2 pixels from `first` (a neighbour of node `from`'s pixel
  // `start`) to the next node pixel, splitting the chain at turn points.
  void TraceChain(WorkGraph& g, int from, cv::Point start, cv::Point first) {
    std::vector<cv::Point> chain{start, first};
    visited_[Idx(first.x, first.y)] = 1;
    cv::Point prev = start, cur = first;
    int end_node = -1;
    while (true) {
      // Stepping onto a node pixel ends the chain; straight back into the
      // cluster we left is the last resort (a one-pixel bump on it).
      cv::Point onto_node{-1, -1}, onward{-1, -1}, back_home{-1, -1};
      for (int k = 0; k < 8; ++k) {
        const int nx = cur.x + kDx[k], ny = cur.y + kDy[k];
        if (!On(nx, ny) || (nx == prev.x && ny == prev.y)) continue;
        const int node = node_of_[Idx(nx, ny)];
        if (node >= 0) {
          cv::Point& slot =
              (chain.size() == 2 && node == from) ? back_home : onto_node;
          if (slot.x < 0) slot = {nx, ny};
        } else if (!IsKey(nx, ny) && !visited_[Idx(nx, ny)] && onward.x < 0) {
          onward = {nx, ny};
        }
      }
      const cv::Point next = onto_node.x >= 0 ? onto_node
                             : onward.x >= 0  ? onward
                                              : back_home;
      if (next.x < 0) break;  // only possible on a ring's last pixel
      chain.push_back(next);
      if (const int node = node_of_[Idx(next.x, next.y)]; node >= 0) {
        end_node = node;
        break;
      }
      visited_[Idx(next.x, next.y)] = 1;
      prev = cur;
      cur = next;
    }
    ++stats_.chains;
    if (end_node < 0) {
      // The chain stopped without reaching a node: end it with one.
      end_node = g.AddNode(ToVec(chain.back()), false);
    }
    AddChainWithTurns(g, from, end_node, std::move(chain));
  }

  void AddChainWithTurns(WorkGraph& g,
                         int a,
                         int b,
                         std::vector<cv::Point> chain) {
    const int n = static_cast<int>(chain.size());
    const int w = window_px_;
    std::vector<int> turns;
    int best = -1;
    double best_angle = 0.0;
    for (int i = w; i + w < n; ++i) {
      const double angle =
          AngleBetweenDeg(ToVec(chain[i]) - ToVec(chain[i - w]),
                          ToVec(chain[i + w]) - ToVec(chain[i]));
      if (angle > options_.turn_threshold_deg) {
        if (angle > best_angle) {
          best_angle = angle;
          best = i;
        }
      } else if (best >= 0) {
        turns.push_back(best);
        best = -1;
        best_angle = 0.0;
      }
    }
    if (best >= 0) turns.push_back(best);
    stats_.turn_points += static_cast<int>(turns.size());
    int prev_node = a;
    int prev_index = 0;
    for (int t : turns) {
      const int node = g.AddNode(ToVec(chain[t]), false);
      g.AddEdge(prev_node,
                node,
                std::vector<cv::Point>(chain.begin() + prev_index,
                                       chain.begin() + t + 1));
      prev_node = node;
      prev_index = t;
    }
    g.AddEdge(prev_node,
              b,
              std::vector<cv::Point>(chain.begin() + prev_index, chain.end()));
  }

  const cv::Mat& skel_;
  int w_, h_;
  const TopologyOptions& options_;
  TopologyStats& stats_;
  int window_px_ = 10;
  std::vector<int> degree_;
  std::vector<int> node_of_;
  std::vector<uint8_t> visited_;
  std::vector<std::vector<cv::Point>> clusters_;
};

// Step 5: contract chains shorter than the merge radius, shortest first.
void MergeNearbyNodes(WorkGraph& g, double radius_px, TopologyStats& stats) {
  std::vector<int> order(g.edges.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    return g.edges[x].length_px < g.edges[y].length_px;
  });
  std::vector<double> weight(g.nodes.size(), 1.0);
  for (int e : order) {
    WorkEdge& edge = g.edges[e];
    if (!edge.alive || edge.length_px >= radius_px) continue;
    if (edge.a == edge.b) {
      g.RemoveEdge(e);  // a tiny loop
      continue;
    }
    int keep = std::min(edge.a, edge.b), gone = std::max(edge.a, edge.b);
    WorkNode& k = g.nodes[keep];
    const WorkNode& o = g.nodes[gone];
    // A junction keeps its place against turns and dead ends it absorbs.
    if (k.junction == o.junction) {
      k.p = (k.p * weight[keep] + o.p * weight[gone]) /
            (weight[keep] + weight[gone]);
    } else if (o.junction) {
      k.p = o.p;
    }
    k.junction |= o.junction;
    weight[keep] += weight[gone];
    g.RemoveEdge(e);
    g.Absorb(keep, gone);
    ++stats.merged_nodes;
  }
}

// Step 6a: prune short dead ends hanging off nodes of degree >= 3.
void PruneSpurs(WorkGraph& g, double min_length_px, TopologyStats& stats) {
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t n = 0; n < g.nodes.size(); ++n) {
      if (!g.nodes[n].alive || g.Degree(static_cast<int>(n)) != 1) continue;
      const int e = g.EdgesAt(static_cast<int>(n))[0];
      const int other =
          g.edges[e].a == static_cast<int>(n) ? g.edges[e].b : g.edges[e].a;
      if (g.edges[e].length_px < min_length_px && g.Degree(other) >= 3) {
        g.RemoveEdge(e);
        g.nodes[n].alive = false;
        ++stats.pruned_spurs;
        changed = true;
      }
    }
  }
}

// The direction the chain leaves node n along edge e, over `window` pixels.
Eigen::Vector2d LeavingDirection(const WorkGraph& g, int e, int n, int window) {
  const std::vector<cv::Point> chain = g.ChainFrom(e, n);
  const int k = std::min<int>(window, static_cast<int>(chain.size()) - 1);
  return ToVec(chain[k]) - g.nodes[n].p;
}

// Step 6b: nodes left with two chains that run straight on are dissolved.
void DissolveStraightNodes(WorkGraph& g,
                           int window_px,
                           double threshold_deg,
                           TopologyStats& stats) {
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    const int node = static_cast<int>(n);
    if (!g.nodes[n].alive || g.Degree(node) != 2) continue;
    const std::vector<int> es = g.EdgesAt(node);
    if (es.size() != 2) continue;  // a self-loop
    const int u =
        g.edges[es[0]].a == node ? g.edges[es[0]].b : g.edges[es[0]].a;
    const int w =
        g.edges[es[1]].a == node ? g.edges[es[1]].b : g.edges[es[1]].a;
    if (u == w) continue;
    const Eigen::Vector2d in = -LeavingDirection(g, es[0], node, window_px);
    const Eigen::Vector2d out = LeavingDirection(g, es[1], node, window_px);
    if (AngleBetweenDeg(in, out) > threshold_deg) continue;
    std::vector<cv::Point> chain = g.ChainFrom(es[0], u);
    const std::vector<cv::Point> rest = g.ChainFrom(es[1], node);
    chain.insert(chain.end(), rest.begin() + 1, rest.end());
    g.RemoveEdge(es[0]);
    g.RemoveEdge(es[1]);
    g.nodes[n].alive = false;
    g.AddEdge(u, w, std::move(chain));
    ++stats.dissolved_nodes;
  }
}

// Drops components whose chains are shorter than `min_length_px` in total.
void DropSmallComponents(WorkGraph& g,
                         double min_length_px,
                         TopologyStats& stats) {
  std::vector<int> parent(g.nodes.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const WorkEdge& e : g.edges) {
    if (e.alive) parent[find(e.a)] = find(e.b);
  }
  std::vector<double> length(g.nodes.size(), 0.0);
  for (const WorkEdge& e : g.edges) {
    if (e.alive) length[find(e.a)] += e.length_px;
  }
  std::vector<uint8_t> counted(g.nodes.size(), 0);
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    if (!g.nodes[n].alive) continue;
    const int root = find(static_cast<int>(n));
    if (length[root] >= min_length_px) continue;
    if (!counted[root]) {
      counted[root] = 1;
      ++stats.dropped_components;
    }
    g.nodes[n].alive = false;
  }
  for (WorkEdge& e : g.edges) {
    if (e.alive && !g.nodes[e.a].alive) e.alive = false;
  }
}

// A merged node's position (a centroid) can fall off the traversable mask in
// a narrow passage; it moves to the nearest skeleton pixel of its chains.
void SnapNodesOntoMask(WorkGraph& g, const cv::Mat& traversable) {
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    if (!g.nodes[n].alive) continue;
    const Eigen::Vector2i c = Cell(g.nodes[n].p);
    if (c.x() >= 0 && c.y() >= 0 && c.x() < traversable.cols &&
        c.y() < traversable.rows && traversable.at<uint8_t>(c.y(), c.x())) {
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2d best_p = g.nodes[n].p;
    for (int e : g.EdgesAt(static_cast<int>(n))) {
      const auto& px = g.edges[e].pixels;
      for (const cv::Point& end : {px.front(), px.back()}) {
        const double d = (ToVec(end) - g.nodes[n].p).norm();
        if (d < best) {
          best = d;
          best_p = ToVec(end);
        }
      }
    }
    g.nodes[n].p = best_p;
  }
}

// Step 7: straight edges with line of sight, splitting chains that need it.
void EnforceLineOfSight(WorkGraph& g,
                        const cv::Mat& traversable,
                        double max_deviation_px,
                        TopologyStats& stats) {
  std::vector<int> work;
  for (size_t e = 0; e < g.edges.size(); ++e) {
    if (g.edges[e].alive) work.push_back(static_cast<int>(e));
  }
  // Self-loops first become two chains through their farthest pixel.
  for (size_t i = 0; i < work.size(); ++i) {
    const int e = work[i];
    if (g.edges[e].a != g.edges[e].b) continue;
    const auto pixels = g.edges[e].pixels;
    const Eigen::Vector2d p0 = g.nodes[g.edges[e].a].p;
    size_t far = 1;
    for (size_t k = 1; k + 1 < pixels.size(); ++k) {
      if ((ToVec(pixels[k]) - p0).norm() > (ToVec(pixels[far]) - p0).norm())
        far = k;
    }
    g.RemoveEdge(e);
    if (pixels.size() < 3) continue;
    const int a = g.edges[e].a;
    const int m = g.AddNode(ToVec(pixels[far]), false);
    work.push_back(g.AddEdge(
        a,
        m,
        std::vector<cv::Point>(pixels.begin(), pixels.begin() + far + 1)));
    work.push_back(g.AddEdge(
        m, a, std::vector<cv::Point>(pixels.begin() + far, pixels.end())));
    ++stats.split_edges;
  }
  for (size_t i = 0; i < work.size(); ++i) {
    const int e = work[i];
    if (!g.edges[e].alive || g.edges[e].a == g.edges[e].b) continue;
    const Eigen::Vector2d pa = g.nodes[g.edges[e].a].p;
    const Eigen::Vector2d pb = g.nodes[g.edges[e].b].p;
    // The chain pixel farthest from the chord (Douglas–Peucker).
    const auto& chain = g.edges[e].pixels;
    const Eigen::Vector2d d = pb - pa;
    const double len = d.norm();
    size_t far = 0;
    double far_dist = -1.0;
    for (size_t k = 1; k + 1 < chain.size(); ++k) {
      const Eigen::Vector2d v = ToVec(chain[k]) - pa;
      const double dist =
          len > 0 ? std::abs(d.x() * v.y() - d.y() * v.x()) / len : v.norm();
      if (dist > far_dist) {
        far_dist = dist;
        far = k;
      }
    }
    if (far_dist <= max_deviation_px &&
        LineOfSight(traversable, Cell(pa), Cell(pb))) {
      continue;
    }
    const auto pixels = chain;
    g.RemoveEdge(e);
    const int a = g.edges[e].a, b = g.edges[e].b;
    if (far == 0) {
      // No interior pixel left. A merged node may sit away from the chain's
      // end pixel: route through that pixel before giving up.
      const cv::Point ends[2] = {pixels.front(), pixels.back()};
      const bool off_a = Cell(pa) != Eigen::Vector2i(ends[0].x, ends[0].y);
      const bool off_b = Cell(pb) != Eigen::Vector2i(ends[1].x, ends[1].y);
      if (pixels.size() < 2 || (!off_a && !off_b)) {
        ++stats.removed_edges;
        continue;
      }
      const int m = g.AddNode(ToVec(off_a ? ends[0] : ends[1]), false);
      work.push_back(
          g.AddEdge(a, m, off_a ? std::vector<cv::Point>{ends[0]} : pixels));
      work.push_back(
          g.AddEdge(m, b, off_a ? pixels : std::vector<cv::Point>{ends[1]}));
      ++stats.split_edges;
      continue;
    }
    const int m = g.AddNode(ToVec(pixels[far]), false);
    work.push_back(g.AddEdge(
        a,
        m,
        std::vector<cv::Point>(pixels.begin(), pixels.begin() + far + 1)));
    work.push_back(g.AddEdge(
        m, b, std::vector<cv::Point>(pixels.begin() + far, pixels.end())));
    ++stats.split_edges;
  }
}

}  // namespace

Status TopologyOptions::Validate() const {
  return CheckOptions(*this, "topology");
}

nlohmann::json ToJson(const TopologyOptions& o) {
  return nlohmann::json{
      {"max_hole_area_m2", o.max_hole_area_m2},
      {"clearance_m", o.clearance_m},
      {"min_free_area_m2", o.min_free_area_m2},
      {"turn_threshold_deg", o.turn_threshold_deg},
      {"turn_window_m", o.turn_window_m},
      {"merge_radius_m", o.merge_radius_m},
      {"max_chord_deviation_m", o.max_chord_deviation_m},
      {"min_spur_length_m", o.min_spur_length_m},
      {"min_component_length_m", o.min_component_length_m},
  };
}

Result<TopologyOptions> TopologyOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source) {
  TopologyOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("max_hole_area_m2", o.max_hole_area_m2);
  r.Optional("clearance_m", o.clearance_m);
  r.Optional("min_free_area_m2", o.min_free_area_m2);
  r.Optional("turn_threshold_deg", o.turn_threshold_deg);
  r.Optional("turn_window_m", o.turn_window_m);
  r.Optional("merge_radius_m", o.merge_radius_m);
  r.Optional("max_chord_deviation_m", o.max_chord_deviation_m);
  r.Optional("min_spur_length_m", o.min_spur_length_m);
  r.Optional("min_component_length_m", o.min_component_length_m);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(
      CheckOptions(o, source.empty() ? "topology" : std::string(source)));
  return o;
}

nlohmann::json ToJson(const TopologyStats& s) {
  return nlohmann::json{
      {"traversable_cells", s.traversable_cells},
      {"holes_filled", s.holes_filled},
      {"islands_dropped", s.islands_dropped},
      {"skeleton_pixels", s.skeleton_pixels},
      {"junction_pixels", s.junction_pixels},
      {"endpoint_pixels", s.endpoint_pixels},
      {"chains", s.chains},
      {"turn_points", s.turn_points},
      {"merged_nodes", s.merged_nodes},
      {"pruned_spurs", s.pruned_spurs},
      {"dissolved_nodes", s.dissolved_nodes},
      {"split_edges", s.split_edges},
      {"removed_edges", s.removed_edges},
      {"dropped_components", s.dropped_components},
  };
}

bool LineOfSight(const cv::Mat& mask, Eigen::Vector2i a, Eigen::Vector2i b) {
  return map::VisitLineCells(a, b, [&](int x, int y) {
    return x >= 0 && y >= 0 && x < mask.cols && y < mask.rows &&
           mask.at<uint8_t>(y, x) != 0;
  });
}

Result<Topology> BuildTopology(const map::OccupancyGrid& grid,
                               const TopologyOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (grid.width() <= 0 || grid.height() <= 0) {
    return FailedPrecondition("the map is empty");
  }
  Topology out;
  out.traversable = TraversableMask(grid, options, out.stats);
  if (out.stats.traversable_cells == 0) {
    return FailedPrecondition("the map has no free space");
  }
  GIST_ASSIGN_OR_RETURN(out.skeleton, ThinZhangSuen(out.traversable));

  const double res = grid.resolution_m();
  WorkGraph g;
  SkeletonTracer tracer(out.skeleton, options, res, out.stats);
  tracer.Trace(g);
  MergeNearbyNodes(g, options.merge_radius_m / res, out.stats);
  PruneSpurs(g, options.min_spur_length_m / res, out.stats);
  const int window_px =
      std::max(2, static_cast<int>(std::lround(options.turn_window_m / res)));
  DissolveStraightNodes(g, window_px, options.turn_threshold_deg, out.stats);
  DropSmallComponents(g, options.min_component_length_m / res, out.stats);
  SnapNodesOntoMask(g, out.traversable);
  EnforceLineOfSight(
      g, out.traversable, options.max_chord_deviation_m / res, out.stats);

  // Parallel straight edges (two chains around nothing) collapse to one.
  std::vector<std::pair<int, int>> seen;
  for (size_t e = 0; e < g.edges.size(); ++e) {
    WorkEdge& edge = g.edges[e];
    if (!edge.alive) continue;
    const std::pair<int, int> key{std::min(edge.a, edge.b),
                                  std::max(edge.a, edge.b)};
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      edge.alive = false;
    } else {
      seen.push_back(key);
    }
  }

  // Compact into the public graph; kinds from the final degree.
  std::vector<int> id(g.nodes.size(), -1);
  auto to_map = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(grid.origin_m().x() + (p.x() + 0.5) * res,
                           grid.origin_m().y() + (p.y() + 0.5) * res);
  };
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    const int degree = g.Degree(static_cast<int>(n));
    if (!g.nodes[n].alive || degree == 0) continue;
    const NodeKind kind = degree >= 3   ? NodeKind::kJunction
                          : degree == 1 ? NodeKind::kEndpoint
                                        : NodeKind::kTurn;
    id[n] = out.graph.AddNode(to_map(g.nodes[n].p), kind);
  }
  for (const WorkEdge& e : g.edges) {
    if (!e.alive || e.a == e.b) continue;
    GIST_CHECK(id[e.a] >= 0 && id[e.b] >= 0, "edge to a retired node");
    out.graph.AddEdge(id[e.a], id[e.b]);
  }
  return out;
}

}  // namespace gist::topology
