#include "store_layout.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace gist::generators::internal {
namespace {

using Eigen::Vector2d;
using scenes::Fixture;
using scenes::FixtureType;

enum Side : unsigned { kNone = 0, kMinX = 1, kMaxX = 2, kMinY = 4, kMaxY = 8 };

std::string Num(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

std::vector<double> Levels(int count, double bottom_m, double top_m) {
  std::vector<double> h;
  for (int i = 0; i < count; ++i) {
    h.push_back(count == 1 ? bottom_m
                           : bottom_m + (top_m - bottom_m) * i / (count - 1));
  }
  return h;
}

class PlanBuilder {
 public:
  explicit PlanBuilder(FloorPlan& plan) : plan_(plan) {}

  Fixture& Add(FixtureType type,
               const std::string& name,
               Vector2d lo,
               Vector2d hi,
               double height,
               std::vector<double> shelves,
               unsigned sides) {
    Fixture f;
    char id[16];
    std::snprintf(
        id, sizeof id, "F%03d", static_cast<int>(plan_.fixtures.size()));
    f.id = id;
    f.type = type;
    f.name = name;
    f.min_m = lo;
    f.max_m = hi;
    f.height_m = height;
    f.shelf_heights_m = std::move(shelves);
    auto face = [&](Vector2d a, Vector2d b, Vector2d n) {
      f.faces.push_back({a, b, n, ""});
    };
    if (sides & kMinX) face({lo.x(), lo.y()}, {lo.x(), hi.y()}, {-1, 0});
    if (sides & kMaxX) face({hi.x(), lo.y()}, {hi.x(), hi.y()}, {1, 0});
    if (sides & kMinY) face({lo.x(), lo.y()}, {hi.x(), lo.y()}, {0, -1});
    if (sides & kMaxY) face({lo.x(), hi.y()}, {hi.x(), hi.y()}, {0, 1});
    plan_.fixtures.push_back(std::move(f));
    return plan_.fixtures.back();
  }

  void Corridor(Vector2d a, Vector2d b, double width) {
    plan_.corridors.push_back({a, b, width});
  }

 private:
  FloorPlan& plan_;
};

}  // namespace

Result<FloorPlan> BuildFloorPlan(const StoreSpec& spec, Rng& rng) {
  FloorPlan plan;
  PlanBuilder b(plan);
  const bool grocery = spec.kind == "grocery";
  const auto& A = spec.aisles;
  const auto& S = spec.shelving;

  const double aspect =
      rng.Uniform(spec.store.aspect_min, spec.store.aspect_max);
  const double W = std::sqrt(spec.store.area_m2 * aspect);
  const double D = spec.store.area_m2 / W;
  plan.width_m = W;
  plan.depth_m = D;

  const double ws = S.wall_shelf_depth_m;
  const double cold_d = spec.cold.depth_m;
  const bool coolers = grocery && spec.cold.cooler_length_m > 0;
  const bool freezers = grocery && spec.cold.freezer_length_m > 0;
  const double right_d = freezers ? std::max(ws, cold_d) : ws;
  const double back_d = coolers ? std::max(ws, cold_d) : ws;
  const double gd = A.gondola_depth_m;
  const FixtureType island =
      grocery ? FixtureType::kGondola : FixtureType::kRack;
  const std::vector<double> shelves = Levels(S.levels, S.bottom_m, S.top_m);

  // Gondolas across the width: (g + 1) aisles of width aw and g gondolas of
  // depth gd.
  const double across = W - ws - right_d;
  const double aw_target = rng.Uniform(A.width_min_m, A.width_max_m);
  int g = std::max(
      1,
      static_cast<int>(std::lround((across - aw_target) / (aw_target + gd))));
  auto width_for = [&](int n) { return (across - n * gd) / (n + 1); };
  while (g > 1 && width_for(g) < A.width_min_m) --g;
  while (width_for(g + 1) >= A.width_min_m && width_for(g) > A.width_max_m) ++g;
  const double aw = width_for(g);
  if (aw < A.width_min_m) {
    return InvalidArgument(
        "store.area_m2 = " + Num(spec.store.area_m2) +
        ": store too small for its fixtures (" + Num(across) +
        " m across leaves no room for one gondola between two aisles of "
        "aisles.width_min_m = " +
        Num(A.width_min_m) + ")");
  }
  plan.aisle_width_m = aw;
  plan.gondolas = g;

  // Depth budget: front strip, front alley, gondola runs, back alley, back
  // wall.
  const double front = grocery ? spec.front.depth_m : 0.0;
  const double y_alley = front + A.front_alley_m / 2;  // front alley centreline
  const double y_run0 = front + A.front_alley_m;       // gondola runs start
  const double y_run1 = D - back_d - A.back_alley_m;   // and end
  const double y_back =
      D - back_d - A.back_alley_m / 2;  // back alley centreline
  const double min_run =
      2 * A.end_cap_depth_m + 1.0 + (A.cross_aisle ? A.cross_aisle_m + 1.0 : 0);
  if (y_run1 - y_run0 < min_run) {
    return InvalidArgument(
        "store.area_m2 = " + Num(spec.store.area_m2) +
        ": store too small for its fixtures (gondola runs would be " +
        Num(y_run1 - y_run0) +
        " m long; front.depth_m, aisles.front_alley_m, "
        "aisles.back_alley_m and the end caps need " +
        Num(min_run) + " m more)");
  }

  // Entrance: a door in the front wall opening onto the left perimeter aisle.
  const double x_entry = ws + aw / 2;
  plan.entrance.p_m = {x_entry, 0.4};
  plan.entrance.yaw_rad = M_PI / 2;

  // Perimeter: left wall shelf (from beside the door), back wall, right wall.
  b.Add(FixtureType::kWallShelf,
        "left wall shelving",
        {0, 0.3},
        {ws, D - back_d},
        A.gondola_height_m,
        shelves,
        kMaxX);
  double back_shelf_end = W - right_d;
  if (coolers) {
    const double len =
        std::min(spec.cold.cooler_length_m, W - right_d - ws - 2.0);
    const double x0 = W - right_d - len;
    b.Add(FixtureType::kCooler,
          "dairy coolers",
          {x0, D - cold_d},
          {W - right_d, D},
          2.0,
          Levels(5, 0.25, 1.55),
          kMinY);
    back_shelf_end = x0;
  }
  b.Add(FixtureType::kWallShelf,
        "back wall shelving",
        {ws, D - ws},
        {back_shelf_end, D},
        A.gondola_height_m,
        shelves,
        kMinY);
  // Right wall: shelving with a freezer bank starting just past the front
  // alley.
  const double right_lo = grocery ? front : 0.3;
  if (freezers) {
    const double f0 = y_run0 + 0.3;
    const double f1 =
        std::min(f0 + spec.cold.freezer_length_m, D - back_d - 0.5);
    b.Add(FixtureType::kWallShelf,
          "right wall shelving (front)",
          {W - ws, right_lo},
          {W, f0},
          A.gondola_height_m,
          shelves,
          kMinX);
    b.Add(FixtureType::kFreezer,
          "freezers",
          {W - cold_d, f0},
          {W, f1},
          2.0,
          Levels(5, 0.25, 1.55),
          kMinX);
    b.Add(FixtureType::kWallShelf,
          "right wall shelving (back)",
          {W - ws, f1},
          {W, D - back_d},
          A.gondola_height_m,
          shelves,
          kMinX);
  } else {
    b.Add(FixtureType::kWallShelf,
          "right wall shelving",
          {W - ws, right_lo},
          {W, D - back_d},
          A.gondola_height_m,
          shelves,
          kMinX);
  }
  if (back_d > ws && !coolers) {
    // nothing: the back wall shelf spans the full width
  }

  // Gondola runs, split by a cross-aisle. The run nearest the entrance aisle
  // may stay whole (seeded), which is where routes with three turns come from.
  const double y_cross =
      y_run0 +
      rng.Uniform(A.cross_aisle_min, A.cross_aisle_max) * (y_run1 - y_run0);
  const bool first_whole = A.cross_aisle && rng.Bernoulli(0.5);
  const double ec = A.end_cap_depth_m;
  std::vector<double> aisle_x;  // centrelines of every aisle, left to right
  for (int i = 0; i <= g; ++i) aisle_x.push_back(ws + aw / 2 + i * (aw + gd));
  for (int i = 0; i < g; ++i) {
    const double x0 = ws + aw + i * (aw + gd);
    const double x1 = x0 + gd;
    std::vector<std::pair<double, double>> runs;
    if (A.cross_aisle && !(first_whole && i == 0)) {
      runs = {{y_run0, y_cross - A.cross_aisle_m / 2},
              {y_cross + A.cross_aisle_m / 2, y_run1}};
    } else {
      runs = {{y_run0, y_run1}};
    }
    for (size_t r = 0; r < runs.size(); ++r) {
      const auto [y0, y1] = runs[r];
      const std::string base =
          (grocery ? "gondola " : "rack ") + std::to_string(i + 1) +
          (runs.size() == 1 ? "" : (r == 0 ? " (front)" : " (back)"));
      if (ec > 0) {
        b.Add(FixtureType::kEndCap,
              base + " end cap",
              {x0, y0},
              {x1, y0 + ec},
              A.gondola_height_m,
              shelves,
              kMinY);
        b.Add(FixtureType::kEndCap,
              base + " end cap",
              {x0, y1 - ec},
              {x1, y1},
              A.gondola_height_m,
              shelves,
              kMaxY);
      }
      b.Add(island,
            base,
            {x0, y0 + ec},
            {x1, y1 - ec},
            A.gondola_height_m,
            shelves,
            kMinX | kMaxX);
    }
  }

  // Corridors: every aisle from the front alley to the back alley; the entrance
  // aisle from the door; front, back and cross alleys.
  for (int i = 0; i <= g; ++i) {
    const double y_from = i == 0 ? plan.entrance.p_m.y() : y_alley;
    b.Corridor({aisle_x[i], y_from}, {aisle_x[i], y_back}, aw);
  }
  b.Corridor(
      {aisle_x.front(), y_alley}, {aisle_x.back(), y_alley}, A.front_alley_m);
  b.Corridor(
      {aisle_x.front(), y_back}, {aisle_x.back(), y_back}, A.back_alley_m);
  if (A.cross_aisle) {
    b.Corridor({aisle_x[first_whole ? 1 : 0], y_cross},
               {aisle_x.back(), y_cross},
               A.cross_aisle_m);
  }

  // Front strip (grocery): an impulse block reached through a gap from the
  // front alley, then checkouts, then produce.
  if (grocery && front >= 2.0) {
    const double x0 = ws + aw;  // right edge of the entrance aisle
    const double lane_w = 1.1;
    const double back_depth = std::min(0.5, front - lane_w - 0.6);
    const double y_lane = back_depth + lane_w / 2;
    const double block_len = rng.Uniform(2.8, 3.6);
    const double gap0 = x0 + 0.9;
    const double gap1 = gap0 + 1.1;
    const std::vector<double> low = Levels(4, 0.1, 1.15);
    b.Add(FixtureType::kRail,
          "entry rail",
          {x0, 0},
          {x0 + 0.05, front},
          1.0,
          {},
          kNone);
    b.Add(FixtureType::kGondola,
          "impulse shelf (front wall)",
          {x0 + 0.05, 0},
          {x0 + block_len, back_depth},
          1.4,
          low,
          kMaxY);
    b.Add(FixtureType::kGondola,
          "impulse gondola (left)",
          {x0 + 0.05, back_depth + lane_w},
          {gap0, front},
          1.4,
          low,
          kMinY | kMaxY);
    b.Add(FixtureType::kGondola,
          "impulse gondola (right)",
          {gap1, back_depth + lane_w},
          {x0 + block_len, front},
          1.4,
          low,
          kMinY | kMaxY);
    b.Add(FixtureType::kRail,
          "lane end rail",
          {x0 + block_len, 0},
          {x0 + block_len + 0.05, front},
          1.0,
          {},
          kNone);
    b.Corridor(
        {(gap0 + gap1) / 2, y_alley}, {(gap0 + gap1) / 2, y_lane}, gap1 - gap0);
    b.Corridor(
        {x0 + 0.05 + 0.3, y_lane}, {x0 + block_len - 0.3, y_lane}, lane_w);

    double x = x0 + block_len + 0.9;
    for (int c = 0; c < spec.front.checkouts && x + 0.8 < W - 1.0; ++c) {
      b.Add(FixtureType::kCheckout,
            "checkout " + std::to_string(c + 1),
            {x, 0.3},
            {x + 0.8, std::min(front - 0.2, 2.3)},
            0.95,
            {},
            kNone);
      x += 0.8 + 1.1;
    }
    x += 0.4;
    const double table_y0 = std::max(0.3, front - 1.0);
    for (int t = 0; t < spec.front.produce_tables; ++t) {
      if (x + 1.3 > W - ws - 0.3) break;
      b.Add(FixtureType::kProduceTable,
            "produce table " + std::to_string(t + 1),
            {x, table_y0},
            {x + 1.3, front},
            0.9,
            {0.45, 0.65, 0.85},  // a three-tier sloped display
            kMaxY);
      x += 1.3 + 0.25;
      if (x + 0.8 > W - ws - 0.3) break;
      b.Add(FixtureType::kProduceBin,
            "produce bin " + std::to_string(t + 1),
            {x, table_y0},
            {x + 0.8, front},
            0.75,
            {0.35, 0.7},
            kMaxY);
      x += 0.8 + 0.25;
    }
  }

  // Mirror left/right per seed (entrance on the left or the right).
  if (rng.Bernoulli(0.5)) {
    auto mx = [&](Vector2d p) { return Vector2d(W - p.x(), p.y()); };
    for (auto& f : plan.fixtures) {
      const Vector2d lo = mx(f.max_m), hi = mx(f.min_m);
      f.min_m = {lo.x(), f.min_m.y()};
      f.max_m = {hi.x(), f.max_m.y()};
      for (auto& face : f.faces) {
        face.a = mx(face.a);
        face.b = mx(face.b);
        face.normal.x() = -face.normal.x();
        if (face.a.x() > face.b.x() ||
            (face.a.x() == face.b.x() && face.a.y() > face.b.y())) {
          std::swap(face.a, face.b);
        }
      }
      // Names keep their meaning in the mirrored store.
      for (auto [from, to] : {std::pair<std::string, std::string>{"left", "@"},
                              {"right", "left"},
                              {"@", "right"}}) {
        if (auto pos = f.name.find(from); pos != std::string::npos)
          f.name.replace(pos, from.size(), to);
      }
    }
    for (auto& c : plan.corridors) {
      c.a = mx(c.a);
      c.b = mx(c.b);
      if (c.a.x() > c.b.x()) std::swap(c.a, c.b);
    }
    plan.entrance.p_m = mx(plan.entrance.p_m);
  }
  return plan;
}

scenes::AisleGraph BuildAisleGraph(const std::vector<Corridor>& corridors,
                                   const Vector2d& entrance_m) {
  // Snap to millimetres so coincident points merge exactly.
  auto key = [](const Vector2d& p) {
    return std::pair<long, long>(std::lround(p.x() * 1000),
                                 std::lround(p.y() * 1000));
  };
  auto on_segment = [](const Corridor& c, const Vector2d& p) {
    const Vector2d ab = c.b - c.a;
    const double len = ab.norm();
    if (len < 1e-9) return false;
    const double t = (p - c.a).dot(ab) / (len * len);
    const Vector2d q = c.a + t * ab;
    return t >= -1e-9 && t <= 1 + 1e-9 && (q - p).norm() < 1e-6;
  };
  std::vector<Vector2d> points;
  for (const auto& c : corridors) {
    points.push_back(c.a);
    points.push_back(c.b);
  }
  for (size_t i = 0; i < corridors.size(); ++i) {
    for (size_t j = i + 1; j < corridors.size(); ++j) {
      const Corridor& p = corridors[i];
      const Corridor& q = corridors[j];
      const Vector2d r = p.b - p.a, s = q.b - q.a;
      const double denom = r.x() * s.y() - r.y() * s.x();
      if (std::abs(denom) < 1e-12) continue;
      const Vector2d qp = q.a - p.a;
      const double t = (qp.x() * s.y() - qp.y() * s.x()) / denom;
      const double u = (qp.x() * r.y() - qp.y() * r.x()) / denom;
      if (t >= -1e-9 && t <= 1 + 1e-9 && u >= -1e-9 && u <= 1 + 1e-9)
        points.push_back(p.a + t * r);
    }
  }
  std::map<std::pair<long, long>, int> id_of;
  scenes::AisleGraph graph;
  auto node = [&](const Vector2d& p) {
    auto [it, inserted] =
        id_of.emplace(key(p), static_cast<int>(graph.nodes.size()));
    if (inserted) {
      graph.nodes.push_back({it->second, p, ""});  // the first exact point
    }
    return it->second;
  };
  std::map<std::pair<int, int>, bool> seen;
  for (const auto& c : corridors) {
    std::vector<std::pair<double, Vector2d>> along;
    for (const auto& p : points) {
      if (on_segment(c, p)) along.emplace_back((p - c.a).norm(), p);
    }
    std::sort(along.begin(), along.end(), [](const auto& x, const auto& y) {
      return x.first < y.first;
    });
    for (size_t k = 1; k < along.size(); ++k) {
      const int a = node(along[k - 1].second), bn = node(along[k].second);
      if (a == bn) continue;
      const auto e = std::minmax(a, bn);
      if (seen.emplace(e, true).second) {
        graph.edges.push_back(
            {e.first,
             e.second,
             (graph.nodes[a].p_m - graph.nodes[bn].p_m).norm()});
      }
    }
  }
  std::vector<int> degree(graph.nodes.size(), 0);
  for (const auto& e : graph.edges) {
    ++degree[e.a];
    ++degree[e.b];
  }
  for (auto& n : graph.nodes) {
    if ((n.p_m - entrance_m).norm() < 1e-3)
      n.kind = "entrance";
    else if (degree[n.id] >= 3)
      n.kind = "junction";
    else if (degree[n.id] == 1)
      n.kind = "end";
    else
      n.kind = "corner";
  }
  return graph;
}

}  // namespace gist::generators::internal
