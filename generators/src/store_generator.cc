#include "gist/generators/store_generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/scenes/embedded_data.h"
#include "store_layout.h"

namespace gist::generators {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using scenes::Fixture;
using scenes::FixtureType;

constexpr double kSlotStepM = 0.3;  // spacing of candidate scenario positions
constexpr double kSegmentMaxM =
    3.0;                       // zone assignment granularity along a face
constexpr double kBayM = 1.2;  // shelving bay width

// ---------------------------------------------------------------------------
// Scenario and zone sources.

struct ScenarioSpec {
  std::string id, target;
  PinnedProduct product;
  double distance_m = 0;
  int turns = 0;
};
struct ProbeSpec {
  PinnedProduct product;
  bool bottom_shelf = false;
  bool isolated = false;
};
// Scenarios drawn at random among the stocked products once the store is
// stocked (a set's "draw"): the store is not fitted to them, unlike the
// listed scenarios, whose targets are pinned where the route matches the
// paper's distance and turns.
struct ScenarioDraw {
  int count = 0;                  // scenarios to draw; 0 = none
  double min_distance_m = 2.0;    // of the ground-truth route from the entrance
  double min_separation_m = 1.5;  // between two drawn targets' goals
};
struct ScenarioSet {
  double tolerance = 0.15;
  std::vector<ScenarioSpec> scenarios;
  std::vector<ProbeSpec> probes;
  ScenarioDraw draw;
};

Status ReadPinned(JsonReader& r, PinnedProduct& p) {
  r.Required("target", p.name);
  r.Optional("brand", p.brand);
  r.Required("product_type", p.product_type);
  r.Optional("variant", p.variant);
  r.Required("category", p.category);
  r.Optional("organic", p.organic);
  return Ok();
}

Result<ScenarioSet> LoadScenarios(const std::string& name_or_path) {
  ScenarioSet set;
  if (name_or_path.empty()) return set;
  std::string source = name_or_path;
  nlohmann::json j;
  if (name_or_path.find('/') == std::string::npos &&
      !name_or_path.ends_with(".json")) {
    source = "scenarios/" + name_or_path + ".json";
    auto text = scenes::EmbeddedFile(source);
    if (!text)
      return NotFound("scenarios = \"" + name_or_path +
                      "\": no such scenario set");
    GIST_ASSIGN_OR_RETURN(j, ParseJson(*text, source));
  } else {
    GIST_ASSIGN_OR_RETURN(j, ReadJsonFile(name_or_path));
  }
  JsonReader r(j, "");
  int version = 0;
  std::string about;
  r.Required("format_version", version);
  r.Optional("about", about);
  r.Optional("distance_tolerance", set.tolerance);
  nlohmann::json scenarios = nlohmann::json::array(),
                 probes = nlohmann::json::array(), draw = nlohmann::json();
  r.Optional("scenarios", scenarios);
  r.Optional("probes", probes);
  r.Optional("draw", draw);
  if (auto s = r.Finish(); !s)
    return std::unexpected(s.error().WithContext(source));
  if (!draw.is_null()) {
    JsonReader d(draw, "draw");
    d.Required("count", set.draw.count);
    d.Optional("min_distance_m", set.draw.min_distance_m);
    d.Optional("min_separation_m", set.draw.min_separation_m);
    if (auto st = d.Finish(); !st)
      return std::unexpected(st.error().WithContext(source));
    if (set.draw.count < 0 || set.draw.count > 100 ||
        !(set.draw.min_distance_m >= 0) || !(set.draw.min_separation_m >= 0))
      return std::unexpected(
          InvalidArgument("draw: count must be in [0, 100] and the distances "
                          "≥ 0")
              .error()
              .WithContext(source));
  }
  for (size_t i = 0; i < scenarios.size(); ++i) {
    JsonReader e(scenarios[i], "scenarios[" + std::to_string(i) + "]");
    ScenarioSpec s;
    e.Required("id", s.id);
    ReadPinned(e, s.product);
    e.Required("distance_m", s.distance_m);
    e.Required("turns", s.turns);
    if (auto st = e.Finish(); !st)
      return std::unexpected(st.error().WithContext(source));
    s.target = s.product.name;
    set.scenarios.push_back(s);
  }
  for (size_t i = 0; i < probes.size(); ++i) {
    JsonReader e(probes[i], "probes[" + std::to_string(i) + "]");
    ProbeSpec p;
    ReadPinned(e, p.product);
    e.Optional("bottom_shelf", p.bottom_shelf);
    e.Optional("isolated", p.isolated);
    if (auto st = e.Finish(); !st)
      return std::unexpected(st.error().WithContext(source));
    set.probes.push_back(p);
  }
  return set;
}

Result<std::vector<scenes::Zone>> LoadZones() {
  auto text = scenes::EmbeddedFile("zones.json");
  if (!text) return NotFound("zones.json is not embedded");
  GIST_ASSIGN_OR_RETURN(auto j, ParseJson(*text, "zones.json"));
  try {
    std::vector<scenes::Zone> zones;
    for (const auto& z : j.at("zones")) {
      zones.push_back({z.at("id").get<std::string>(),
                       z.at("name").get<std::string>(),
                       z.at("color").get<scenes::Rgb>()});
    }
    return zones;
  } catch (const nlohmann::json::exception& e) {
    return ParseError(std::string("zones.json: ") + e.what());
  }
}

// ---------------------------------------------------------------------------
// Stocking units: a stretch of one fixture face that gets one zone.

enum class UnitKind { kShelf, kCooler, kFreezer, kProduce };

struct Unit {
  int fixture = 0;
  int face = 0;
  double from_m = 0, to_m = 0;  // along the face from face.a
  UnitKind kind = UnitKind::kShelf;
  int order = 0;  // walking order along corridors
  std::string zone;
};

struct Slot {
  int unit = 0;
  double offset_m = 0;  // along the face
  double distance_m = 0;
  int turns = 0;
  Vector2d goal_m;
  std::vector<Vector2d> route;
};

UnitKind KindOf(FixtureType t) {
  switch (t) {
    case FixtureType::kCooler:
      return UnitKind::kCooler;
    case FixtureType::kFreezer:
      return UnitKind::kFreezer;
    case FixtureType::kProduceTable:
    case FixtureType::kProduceBin:
      return UnitKind::kProduce;
    default:
      return UnitKind::kShelf;
  }
}

// Where a shopper stands to see face point p: straight out along the face
// normal onto the nearest corridor centreline running parallel to the face.
std::optional<Vector2d> ApproachPoint(
    const std::vector<internal::Corridor>& corridors,
    const Vector2d& p,
    const Vector2d& n) {
  std::optional<Vector2d> best;
  double best_d = 1e18;
  for (const auto& c : corridors) {
    const Vector2d dir = (c.b - c.a).normalized();
    if (std::abs(dir.dot(n)) > 1e-6) continue;  // not parallel to the face
    const double d = (c.a - p).dot(n);          // distance out along the normal
    if (d <= 0 || d > 6.0) continue;
    const Vector2d q = p + d * n;
    const double t = (q - c.a).dot(dir);
    if (t < -1e-6 || t > (c.b - c.a).norm() + 1e-6) continue;
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

Vector2d FacePoint(const scenes::ShelfFace& f, double offset) {
  return f.a + (f.b - f.a).normalized() * offset;
}

// ---------------------------------------------------------------------------

class Generator {
 public:
  Generator(const StoreSpec& spec, uint64_t seed, Progress& progress)
      : spec_(spec), seed_(seed), rng_(seed), progress_(progress) {}

  Result<GeneratedStore> Run();

 private:
  Status Catalogue();
  Status Plan();
  void MakeUnits();
  void ScanSlots();
  void AssignZones();
  void Stock();
  void PlaceScenarios();
  void DrawScenarios();
  void PlaceProbes();
  void AddClutter();
  void Rasterise();

  void ReplaceAt(int unit, double offset, int level, const std::string& sku_id);

  const StoreSpec& spec_;
  uint64_t seed_;
  Rng rng_;
  Progress& progress_;

  GeneratedStore out_;
  scenes::Scene& scene_ = out_.scene;
  ScenarioSet scenario_set_;
  internal::FloorPlan plan_;
  std::vector<Unit> units_;
  std::vector<Slot> slots_;
  std::map<std::string, const scenes::Sku*> by_name_;
  std::set<std::string> pinned_names_;  // scenario and probe targets
  std::map<std::string, std::vector<int>> zone_units_;
  // Per scenario: its candidate slots (route matches the paper).
  std::vector<std::vector<int>> candidates_;
};

Status Generator::Catalogue() {
  GIST_ASSIGN_OR_RETURN(scenario_set_, LoadScenarios(spec_.scenarios));
  std::vector<PinnedProduct> pinned;
  for (const auto& s : scenario_set_.scenarios) pinned.push_back(s.product);
  for (const auto& p : scenario_set_.probes) pinned.push_back(p.product);
  auto catalogue =
      BuildCatalogue(spec_.catalogue, pinned, rng_.Fork("catalogue").Next());
  if (!catalogue)
    return std::unexpected(catalogue.error().WithContext("catalogue"));
  out_.catalogue = std::move(*catalogue);
  for (const auto& sku : out_.catalogue.skus) by_name_.emplace(sku.name, &sku);
  for (const auto& p : pinned) pinned_names_.insert(p.name);
  return Ok();
}

Status Generator::Plan() {
  Rng layout = rng_.Fork("layout");
  GIST_ASSIGN_OR_RETURN(plan_, internal::BuildFloorPlan(spec_, layout));
  const double W = plan_.width_m, D = plan_.depth_m;
  scene_.outline_m = {{0, 0}, {W, 0}, {W, D}, {0, D}};
  scene_.wall_height_m = spec_.store.wall_height_m;
  scene_.entrance = plan_.entrance;
  scene_.fixtures = plan_.fixtures;
  scene_.aisle_graph =
      internal::BuildAisleGraph(plan_.corridors, plan_.entrance.p_m);
  return Ok();
}

void Generator::MakeUnits() {
  for (size_t fi = 0; fi < scene_.fixtures.size(); ++fi) {
    const Fixture& f = scene_.fixtures[fi];
    for (size_t k = 0; k < f.faces.size(); ++k) {
      const double len = (f.faces[k].b - f.faces[k].a).norm();
      const int pieces =
          std::max(1, static_cast<int>(std::ceil(len / kSegmentMaxM - 1e-9)));
      for (int p = 0; p < pieces; ++p) {
        Unit u;
        u.fixture = static_cast<int>(fi);
        u.face = static_cast<int>(k);
        u.from_m = len * p / pieces;
        u.to_m = len * (p + 1) / pieces;
        u.kind = KindOf(f.type);
        units_.push_back(u);
      }
    }
  }
  // Walking order: by the corridor a unit faces, then along it, so that a
  // zone's block covers both sides of an aisle stretch.
  std::vector<std::tuple<int, double, int>> keys;
  for (size_t i = 0; i < units_.size(); ++i) {
    const Unit& u = units_[i];
    const auto& face = scene_.fixtures[u.fixture].faces[u.face];
    const Vector2d mid = FacePoint(face, (u.from_m + u.to_m) / 2);
    int corridor = 1000;
    double along = 0;
    double best = 1e18;
    for (size_t c = 0; c < plan_.corridors.size(); ++c) {
      const auto& cor = plan_.corridors[c];
      const Vector2d dir = (cor.b - cor.a).normalized();
      if (std::abs(dir.dot(face.normal)) > 1e-6) continue;
      const double d = (cor.a - mid).dot(face.normal);
      const double t = (mid - cor.a).dot(dir);
      if (d <= 0 || t < -0.5 || t > (cor.b - cor.a).norm() + 0.5) continue;
      if (d < best) {
        best = d;
        corridor = static_cast<int>(c);
        along = t;
      }
    }
    keys.emplace_back(
        corridor, corridor % 2 == 0 ? along : -along, static_cast<int>(i));
  }
  std::sort(keys.begin(), keys.end());
  for (size_t r = 0; r < keys.size(); ++r)
    units_[std::get<2>(keys[r])].order = static_cast<int>(r);
}

void Generator::ScanSlots() {
  RouteOracle oracle(scene_);
  progress_.Begin("routes", static_cast<int64_t>(units_.size()));
  for (size_t ui = 0; ui < units_.size(); ++ui) {
    progress_.Advance();
    const Unit& u = units_[ui];
    if (u.kind == UnitKind::kProduce && scenario_set_.scenarios.empty())
      continue;
    const auto& face = scene_.fixtures[u.fixture].faces[u.face];
    for (double off = u.from_m + kSlotStepM / 2; off < u.to_m;
         off += kSlotStepM) {
      const Vector2d p = FacePoint(face, off);
      auto goal = ApproachPoint(plan_.corridors, p, face.normal);
      if (!goal) continue;
      GroundTruthRoute route = oracle.RouteTo(*goal);
      if (!route.reachable) continue;
      // The goal as the oracle snapped it onto the graph, so route and goal
      // agree.
      const Vector2d snapped = route.polyline_m.back();
      slots_.push_back({static_cast<int>(ui),
                        off,
                        route.length_m,
                        route.turns,
                        snapped,
                        std::move(route.polyline_m)});
    }
  }
  progress_.End();
  const double tol = scenario_set_.tolerance;
  for (const auto& s : scenario_set_.scenarios) {
    std::vector<int> c;
    for (size_t i = 0; i < slots_.size(); ++i) {
      const Slot& slot = slots_[i];
      if (slot.turns == s.turns &&
          std::abs(slot.distance_m - s.distance_m) <= tol * s.distance_m) {
        c.push_back(static_cast<int>(i));
      }
    }
    candidates_.push_back(std::move(c));
  }
}

// Zones grow as connected regions of shelf units, as stores shelve a section:
// along a face, round a gondola's end and across the aisle. Cold and produce
// zones go to their fixtures.
//
// Each scenario target seeds its zone at one of its candidate units (where the
// route from the entrance matches the paper); every other zone is seeded far
// from the seeds so far. Regions then grow one unit at a time, always the zone
// least filled relative to its share of the catalogue's shelf demand. Seeded
// attempts pick the seeds; the attempt that leaves no zone short of room for
// one facing per SKU, keeps the most targets in their zone and matches the
// shares best wins.
void Generator::AssignZones() {
  std::map<std::string, double> demand, min_need;
  for (const auto& sku : out_.catalogue.skus) {
    demand[sku.zone] += sku.width_m * sku.facings;
    min_need[sku.zone] += sku.width_m;
  }
  auto has = [&](UnitKind k) {
    return std::any_of(units_.begin(), units_.end(), [&](const Unit& u) {
      return u.kind == k;
    });
  };
  const bool cooler = has(UnitKind::kCooler), freezer = has(UnitKind::kFreezer),
             produce = has(UnitKind::kProduce);
  std::vector<std::string> shelf_zones;
  for (const auto& z : scene_.zones) {
    if ((z.id == "dairy" && cooler) || (z.id == "frozen" && freezer) ||
        (z.id == "produce" && produce)) {
      continue;
    }
    if (demand[z.id] > 0) shelf_zones.push_back(z.id);
  }
  std::vector<int> shelf;  // shelf units, by walking order
  for (size_t i = 0; i < units_.size(); ++i) {
    if (units_[i].kind == UnitKind::kShelf)
      shelf.push_back(static_cast<int>(i));
    if (units_[i].kind == UnitKind::kCooler) units_[i].zone = "dairy";
    if (units_[i].kind == UnitKind::kFreezer) units_[i].zone = "frozen";
    if (units_[i].kind == UnitKind::kProduce) units_[i].zone = "produce";
  }
  std::sort(shelf.begin(), shelf.end(), [&](int a, int b) {
    return units_[a].order < units_[b].order;
  });
  const int n = static_cast<int>(shelf.size());
  std::map<int, int> pos_of;
  for (int p = 0; p < n; ++p) pos_of[shelf[p]] = p;

  // Geometry of each unit: its face segment, normal and capacity.
  std::vector<Vector2d> ua(n), ub(n), normal(n), centre(n);
  std::vector<double> cap(n);
  double total_cap = 0;
  for (int p = 0; p < n; ++p) {
    const Unit& u = units_[shelf[p]];
    const Fixture& f = scene_.fixtures[u.fixture];
    const auto& face = f.faces[u.face];
    ua[p] = FacePoint(face, u.from_m);
    ub[p] = FacePoint(face, u.to_m);
    normal[p] = face.normal;
    centre[p] = (ua[p] + ub[p]) / 2;
    cap[p] =
        (u.to_m - u.from_m) * static_cast<double>(f.shelf_heights_m.size());
    total_cap += cap[p];
  }
  auto segment_distance = [&](int i, int j) {
    auto point_seg =
        [](const Vector2d& x, const Vector2d& a, const Vector2d& b) {
          const Vector2d ab = b - a;
          const double t = std::clamp(
              (x - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
          return (a + t * ab - x).norm();
        };
    return std::min({point_seg(ua[i], ua[j], ub[j]),
                     point_seg(ub[i], ua[j], ub[j]),
                     point_seg(ua[j], ua[i], ub[i]),
                     point_seg(ub[j], ua[i], ub[i])});
  };
  // Neighbours: next along a face or round a corner (segments within 0.7 m), or
  // facing each other across an aisle.
  const double aisle = plan_.aisle_width_m;
  std::vector<std::vector<int>> adjacent(n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double d = segment_distance(i, j);
      bool near = d < 0.7 && normal[i].dot(normal[j]) > -0.5;
      if (!near && normal[i].dot(normal[j]) < -0.99 &&
          (centre[j] - centre[i]).dot(normal[i]) > 0 && d <= aisle + 0.3) {
        const Vector2d t(-normal[i].y(), normal[i].x());
        const double overlap = std::min(std::max(ua[i].dot(t), ub[i].dot(t)),
                                        std::max(ua[j].dot(t), ub[j].dot(t))) -
                               std::max(std::min(ua[i].dot(t), ub[i].dot(t)),
                                        std::min(ua[j].dot(t), ub[j].dot(t)));
        near = overlap > 0.3;
      }
      if (near) {
        adjacent[i].push_back(j);
        adjacent[j].push_back(i);
      }
    }
  }

  std::map<std::string, double> target;
  double total_demand = 0;
  for (const auto& z : shelf_zones) total_demand += demand[z];
  for (const auto& z : shelf_zones)
    target[z] = demand[z] / total_demand * total_cap;

  // Per scenario on shelves: its zone and candidate positions.
  std::vector<std::pair<std::string, std::vector<int>>> wants;
  for (size_t s = 0; s < scenario_set_.scenarios.size(); ++s) {
    auto it = by_name_.find(scenario_set_.scenarios[s].target);
    if (it == by_name_.end() || !target.contains(it->second->zone)) continue;
    std::vector<int> positions;
    for (int slot : candidates_[s]) {
      if (auto q = pos_of.find(slots_[slot].unit); q != pos_of.end())
        positions.push_back(q->second);
    }
    std::sort(positions.begin(), positions.end());
    positions.erase(std::unique(positions.begin(), positions.end()),
                    positions.end());
    wants.emplace_back(it->second->zone, std::move(positions));
  }

  Rng zr = rng_.Fork("zones");
  std::vector<int> best;        // zone index into shelf_zones per position
  std::vector<bool> best_seed;  // positions that seed a scenario target's zone
  std::tuple<double, double> best_key{0, 0};
  std::map<std::string, int> zone_id;
  for (size_t z = 0; z < shelf_zones.size(); ++z)
    zone_id[shelf_zones[z]] = static_cast<int>(z);
  const int nz = static_cast<int>(shelf_zones.size());
  for (int attempt = 0; attempt < spec_.zone_attempts; ++attempt) {
    std::vector<int> zone_of(n, -1);
    std::vector<double> fill(nz, 0.0);
    std::vector<bool> seeded(nz, false);
    std::vector<bool> is_seed(n, false);
    auto take = [&](int p, int z) {
      zone_of[p] = z;
      fill[z] += cap[p];
    };
    // Scenario seeds, in a random order; a target whose candidates are all
    // taken by other zones stays unseeded (it will be placed out of its zone).
    std::vector<size_t> order(wants.size());
    std::iota(order.begin(), order.end(), 0);
    zr.Shuffle(order);
    int satisfied = 0;
    for (size_t w : order) {
      const int z = zone_id[wants[w].first];
      const auto& list = wants[w].second;
      // Prefer a unit already of this zone, else a free one.
      std::vector<int> own, free;
      for (int p : list) {
        if (zone_of[p] == z) own.push_back(p);
        if (zone_of[p] < 0) free.push_back(p);
      }
      if (!own.empty()) {
        ++satisfied;
        for (int p : own) is_seed[p] = true;
      } else if (!free.empty()) {
        const int p =
            free[zr.UniformInt(0, static_cast<int64_t>(free.size()) - 1)];
        take(p, z);
        is_seed[p] = true;
        seeded[z] = true;
        ++satisfied;
      }
    }
    // Other zones: farthest-point seeds, in a random order.
    std::vector<int> rest;
    for (int z = 0; z < nz; ++z) {
      if (!seeded[z]) rest.push_back(z);
    }
    zr.Shuffle(rest);
    for (int z : rest) {
      int far = -1;
      double far_d = -1;
      for (int p = 0; p < n; ++p) {
        if (zone_of[p] >= 0) continue;
        double d = 1e18;
        for (int q = 0; q < n; ++q) {
          if (zone_of[q] >= 0) d = std::min(d, (centre[p] - centre[q]).norm());
        }
        if (d > far_d + 1e-9) {
          far_d = d;
          far = p;
        }
      }
      if (far < 0) break;
      take(far, z);
    }
    // Growth: the least-filled zone (relative to its target) takes its next
    // neighbour.
    for (int assigned = static_cast<int>(std::count_if(
             zone_of.begin(), zone_of.end(), [](int z) { return z >= 0; }));
         assigned < n;
         ++assigned) {
      int pick = -1, pick_zone = -1;
      double pick_ratio = 1e18;
      for (int p = 0; p < n; ++p) {
        if (zone_of[p] >= 0) continue;
        for (int q : adjacent[p]) {
          const int z = zone_of[q];
          if (z < 0) continue;
          const double ratio = fill[z] / std::max(target[shelf_zones[z]], 1e-9);
          if (ratio < pick_ratio - 1e-12) {
            pick_ratio = ratio;
            pick = p;
            pick_zone = z;
          }
        }
      }
      if (pick < 0) {  // an island of shelving: the least-filled zone takes it
        for (int p = 0; p < n && pick < 0; ++p) {
          if (zone_of[p] < 0) pick = p;
        }
        for (int z = 0; z < nz; ++z) {
          const double ratio = fill[z] / std::max(target[shelf_zones[z]], 1e-9);
          if (ratio < pick_ratio) {
            pick_ratio = ratio;
            pick_zone = z;
          }
        }
      }
      take(pick, pick_zone);
    }
    // Room is shelf length summed over levels; one facing of every SKU needs
    // min_need of it, plus ~10% lost to bay and level ends.
    double shortfall = 0, imbalance = 0;
    for (int z = 0; z < nz; ++z) {
      shortfall += std::max(0.0, 1.1 * min_need[shelf_zones[z]] - fill[z]);
      imbalance += std::abs(fill[z] - target[shelf_zones[z]]);
    }
    const std::tuple<double, double> key{satisfied - shortfall / 5.0,
                                         -imbalance};
    if (attempt == 0 || key > best_key) {
      best_key = key;
      best = zone_of;
      best_seed = is_seed;
    }
  }

  // Rebalance: a zone still short of room takes boundary units from a
  // neighbouring zone that can spare them (stays above its own need and
  // connected, and does not lose a scenario seed).
  std::vector<double> fill(nz, 0.0);
  for (int p = 0; p < n; ++p) {
    if (best[p] >= 0) fill[best[p]] += cap[p];
  }
  auto need = [&](int z) { return 1.1 * min_need[shelf_zones[z]]; };
  auto connected_without = [&](int zone, int removed) {
    std::vector<int> members;
    for (int p = 0; p < n; ++p) {
      if (best[p] == zone && p != removed) members.push_back(p);
    }
    if (members.empty()) return false;
    std::vector<bool> seen(n, false);
    std::vector<int> stack{members[0]};
    seen[members[0]] = true;
    size_t count = 1;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      for (int q : adjacent[p]) {
        if (!seen[q] && q != removed && best[q] == zone) {
          seen[q] = true;
          ++count;
          stack.push_back(q);
        }
      }
    }
    return count == members.size();
  };
  for (int round = 0; round < 4 * n; ++round) {
    int short_zone = -1;
    double worst = 0;
    for (int z = 0; z < nz; ++z) {
      if (need(z) - fill[z] > worst) {
        worst = need(z) - fill[z];
        short_zone = z;
      }
    }
    if (short_zone < 0) break;
    int give = -1;
    double give_spare = 0;
    for (int p = 0; p < n; ++p) {
      const int y = best[p];
      if (y < 0 || y == short_zone || best_seed[p]) continue;
      const bool borders =
          std::any_of(adjacent[p].begin(), adjacent[p].end(), [&](int q) {
            return best[q] == short_zone;
          });
      const double spare = fill[y] - cap[p] - need(y);
      if (!borders || spare <= give_spare) continue;
      if (!connected_without(y, p)) continue;
      give = p;
      give_spare = spare;
    }
    if (give < 0) break;  // nothing can be spared next to it
    fill[best[give]] -= cap[give];
    fill[short_zone] += cap[give];
    best[give] = short_zone;
  }
  for (int p = 0; p < n; ++p)
    units_[shelf[p]].zone = best[p] >= 0 ? shelf_zones[best[p]] : "";
  for (size_t i = 0; i < units_.size(); ++i) {
    zone_units_[units_[i].zone].push_back(static_cast<int>(i));
    auto& face = scene_.fixtures[units_[i].fixture].faces[units_[i].face];
    if (face.zone.empty()) {
      face.zone = units_[i].zone;
    } else if (face.zone.find(units_[i].zone) == std::string::npos) {
      face.zone += "," + units_[i].zone;
    }
  }
}

// Fills each zone's units bay by bay, level by level from the bottom, with its
// SKUs grouped by category (bulky first so they sit low), facings scaled so the
// zone's shelves are full. SKUs that do not fit are out of stock.
void Generator::Stock() {
  std::map<std::string, std::vector<const scenes::Sku*>> by_zone;
  std::set<std::string>
      reserved;  // scenario targets are placed by PlaceScenarios
  for (const auto& s : scenario_set_.scenarios) reserved.insert(s.target);
  for (const auto& p : scenario_set_.probes) {
    if (p.isolated) reserved.insert(p.product.name);
  }
  for (const auto& sku : out_.catalogue.skus) {
    if (!reserved.contains(sku.name)) by_zone[sku.zone].push_back(&sku);
  }
  for (auto& [zone, skus] : by_zone) {
    std::vector<int> units = zone_units_[zone];
    if (units.empty())
      continue;  // no shelf holds this zone: its SKUs are out of stock
    std::sort(units.begin(), units.end(), [&](int a, int b) {
      return units_[a].order < units_[b].order;
    });
    std::stable_sort(skus.begin(),
                     skus.end(),
                     [](const scenes::Sku* a, const scenes::Sku* b) {
                       return std::tie(a->category,
                                       b->bulky,
                                       a->product_type,
                                       a->brand,
                                       a->size,
                                       a->id) < std::tie(b->category,
                                                         a->bulky,
                                                         b->product_type,
                                                         b->brand,
                                                         b->size,
                                                         b->id);
                     });
    double cap = 0;
    for (int u : units) {
      cap += (units_[u].to_m - units_[u].from_m) *
             static_cast<double>(
                 scene_.fixtures[units_[u].fixture].shelf_heights_m.size());
    }
    // Facings scaled so the zone's shelves come out ~93% full (the rest is lost
    // at bay and level ends): the scale is found by bisection because every SKU
    // keeps at least one facing, and rounding carries over so totals hold.
    auto facings_for = [&](double scale) {
      std::vector<int> f(skus.size());
      double carry = 0;
      for (size_t i = 0; i < skus.size(); ++i) {
        const double want = skus[i]->facings * scale + carry;
        f[i] = std::max(1, static_cast<int>(std::lround(want)));
        carry = want - f[i];
      }
      return f;
    };
    auto width_of = [&](const std::vector<int>& f) {
      double w = 0;
      for (size_t i = 0; i < skus.size(); ++i) w += f[i] * skus[i]->width_m;
      return w;
    };
    // Too many SKUs for one facing each: the least popular unpinned ones are
    // out of stock, never a scenario or probe target.
    double one_each = 0;
    for (const auto* k : skus) one_each += k->width_m;
    if (one_each > 0.93 * cap) {
      std::vector<const scenes::Sku*> by_popularity = skus;
      std::stable_sort(by_popularity.begin(),
                       by_popularity.end(),
                       [](const scenes::Sku* a, const scenes::Sku* b) {
                         return a->facings < b->facings;
                       });
      std::set<const scenes::Sku*> dropped;
      for (const auto* k : by_popularity) {
        if (one_each <= 0.93 * cap) break;
        if (pinned_names_.contains(k->name)) continue;
        dropped.insert(k);
        one_each -= k->width_m;
      }
      std::erase_if(skus,
                    [&](const scenes::Sku* k) { return dropped.contains(k); });
    }
    double lo = 0, hi = 20;
    for (int it = 0; it < 40; ++it) {
      const double mid = (lo + hi) / 2;
      (width_of(facings_for(mid)) > 0.93 * cap ? hi : lo) = mid;
    }
    const std::vector<int> facings_of = facings_for(lo);

    size_t next = 0;
    for (int u : units) {
      const Unit& unit = units_[u];
      const Fixture& f = scene_.fixtures[unit.fixture];
      const auto& face = f.faces[unit.face];
      const int nl = static_cast<int>(f.shelf_heights_m.size());
      const double len = unit.to_m - unit.from_m;
      const int bays = std::max(1, static_cast<int>(std::lround(len / kBayM)));
      for (int bay = 0; bay < bays && next < skus.size(); ++bay) {
        const double b0 = unit.from_m + len * bay / bays,
                     b1 = unit.from_m + len * (bay + 1) / bays;
        for (int level = 0; level < nl && next < skus.size(); ++level) {
          double x = b0;
          while (next < skus.size()) {
            const scenes::Sku& sku = *skus[next];
            int facings = facings_of[next];
            const int fit =
                static_cast<int>(std::floor((b1 - x + 1e-9) / sku.width_m));
            if (fit < 1) break;
            facings = std::min(facings, fit);
            scenes::Placement p;
            p.sku_id = sku.id;
            p.fixture_id = f.id;
            p.face = unit.face;
            p.level = level;
            p.offset_m = x;
            p.facings = facings;
            p.width_m = facings * sku.width_m;
            const Vector2d c = FacePoint(face, x + p.width_m / 2);
            p.position_m = Vector3d(
                c.x(), c.y(), f.shelf_heights_m[level] + sku.height_m / 2);
            p.zone = sku.zone;
            scene_.placements.push_back(p);
            x += p.width_m;
            ++next;
          }
        }
      }
    }
  }
}

// Puts `sku_id` on (unit, level) at `offset`: it takes over the run there (or
// the nearest run of that shelf), and any run it would now overlap is taken
// off the shelf (out of stock), so runs never overlap.
void Generator::ReplaceAt(int unit,
                          double offset,
                          int level,
                          const std::string& sku_id) {
  const Unit& u = units_[unit];
  const Fixture& f = scene_.fixtures[u.fixture];
  const auto& face = f.faces[u.face];
  const scenes::Sku* sku = out_.catalogue.Find(sku_id);
  level = std::clamp(level, 0, static_cast<int>(f.shelf_heights_m.size()) - 1);
  auto is_pinned = [&](const scenes::Placement& p) {
    const scenes::Sku* k = out_.catalogue.Find(p.sku_id);
    return k != nullptr && pinned_names_.contains(k->name);
  };
  auto same_shelf = [&](const scenes::Placement& p) {
    return p.fixture_id == f.id && p.face == u.face && p.level == level;
  };
  int best = -1;
  double best_gap = 1e18;
  for (size_t i = 0; i < scene_.placements.size(); ++i) {
    const auto& p = scene_.placements[i];
    if (!same_shelf(p) || is_pinned(p)) continue;
    const double gap =
        std::max({0.0, p.offset_m - offset, offset - (p.offset_m + p.width_m)});
    if (gap < best_gap) {
      best_gap = gap;
      best = static_cast<int>(i);
    }
  }
  scenes::Placement p;
  if (best >= 0 && best_gap < 0.6) {
    p = scene_.placements[best];
  } else {
    p.fixture_id = f.id;
    p.face = u.face;
    p.level = level;
    p.width_m = sku->width_m;
    p.offset_m = std::clamp(offset - p.width_m / 2,
                            u.from_m,
                            std::max(u.from_m, u.to_m - p.width_m));
  }
  p.sku_id = sku_id;
  p.facings = std::max(
      1, static_cast<int>(std::floor(p.width_m / sku->width_m + 1e-9)));
  p.width_m = p.facings * sku->width_m;
  const double face_len = (face.b - face.a).norm();
  p.offset_m = std::clamp(p.offset_m, 0.0, std::max(0.0, face_len - p.width_m));
  const Vector2d c = FacePoint(face, p.offset_m + p.width_m / 2);
  p.position_m =
      Vector3d(c.x(), c.y(), f.shelf_heights_m[level] + sku->height_m / 2);
  p.zone = sku->zone;
  const double lo = p.offset_m, hi = p.offset_m + p.width_m;
  std::erase_if(scene_.placements, [&](const scenes::Placement& q) {
    return same_shelf(q) && !is_pinned(q) && q.offset_m < hi - 1e-9 &&
           q.offset_m + q.width_m > lo + 1e-9;
  });
  scene_.placements.push_back(p);
}

void Generator::PlaceScenarios() {
  std::vector<std::pair<int, double>> used;  // (unit, offset) taken
  for (size_t s = 0; s < scenario_set_.scenarios.size(); ++s) {
    const ScenarioSpec& spec = scenario_set_.scenarios[s];
    const scenes::Sku* sku = by_name_.at(spec.target);
    scenes::Scenario out;
    out.id = spec.id;
    out.target = spec.target;
    out.sku_id = sku->id;
    out.paper_distance_m = spec.distance_m;
    out.paper_turns = spec.turns;
    // Best candidate: in its zone, then nearest to the paper's distance.
    int best = -1;
    std::tuple<int, double, int> best_key{2, 1e18, 0};
    auto free_slot = [&](const Slot& slot) {
      return std::none_of(used.begin(), used.end(), [&](const auto& u) {
        return u.first == slot.unit && std::abs(u.second - slot.offset_m) < 0.4;
      });
    };
    const std::vector<int>* pool = &candidates_[s];
    std::vector<int> all;
    if (pool->empty()) {  // nothing matches: place at the closest route anyway,
                          // flagged
      all.resize(slots_.size());
      std::iota(all.begin(), all.end(), 0);
      pool = &all;
    }
    for (int i : *pool) {
      const Slot& slot = slots_[i];
      const UnitKind kind = units_[slot.unit].kind;
      // Frozen goods only in freezers, and nothing else in cold or produce
      // fixtures.
      const bool cold_ok =
          (sku->zone == "frozen") == (kind == UnitKind::kFreezer) &&
          (sku->zone == "dairy") == (kind == UnitKind::kCooler) &&
          kind != UnitKind::kProduce;
      if (!cold_ok || !free_slot(slot)) continue;
      const int out_zone = units_[slot.unit].zone == sku->zone ? 0 : 1;
      const double miss =
          std::abs(slot.distance_m - spec.distance_m) +
          (pool == &all ? 100.0 * std::abs(slot.turns - spec.turns) : 0.0);
      const std::tuple<int, double, int> key{out_zone, miss, i};
      if (key < best_key) {
        best_key = key;
        best = i;
      }
    }
    if (best >= 0) {
      const Slot& slot = slots_[best];
      used.emplace_back(slot.unit, slot.offset_m);
      const int nl = static_cast<int>(
          scene_.fixtures[units_[slot.unit].fixture].shelf_heights_m.size());
      ReplaceAt(slot.unit, slot.offset_m, std::min(2, nl - 1), sku->id);
      out.distance_m = slot.distance_m;
      out.turns = slot.turns;
      out.goal_m = slot.goal_m;
      out.route_m = slot.route;
      out.in_zone = std::get<0>(best_key) == 0;
      out.within_tolerance = slot.turns == spec.turns &&
                             std::abs(slot.distance_m - spec.distance_m) <=
                                 scenario_set_.tolerance * spec.distance_m;
    }
    scene_.scenarios.push_back(out);
  }
}

// Drawn scenarios: products stocked on a shelf at eye level (the level the
// listed scenarios' targets are put on) whose SKU has this one run in the
// store, so the target's name says where the route must end; the route is
// the ground-truth route to the slot nearest the run's centre. Drawn from
// their own random stream, so the rest of the store is as without them.
void Generator::DrawScenarios() {
  const ScenarioDraw& draw = scenario_set_.draw;
  if (draw.count == 0) return;
  std::map<std::string, int> runs;
  for (const auto& p : scene_.placements) ++runs[p.sku_id];
  std::map<std::string, int> fixture_index;
  for (size_t f = 0; f < scene_.fixtures.size(); ++f)
    fixture_index[scene_.fixtures[f].id] = static_cast<int>(f);
  std::set<std::string> taken;
  for (const auto& s : scene_.scenarios) taken.insert(s.sku_id);
  // (placement, slot) pairs, in placement order.
  std::vector<std::pair<int, int>> pool;
  for (size_t i = 0; i < scene_.placements.size(); ++i) {
    const scenes::Placement& p = scene_.placements[i];
    if (runs[p.sku_id] != 1 || taken.contains(p.sku_id)) continue;
    const auto f = fixture_index.find(p.fixture_id);
    if (f == fixture_index.end()) continue;
    const int levels =
        static_cast<int>(scene_.fixtures[f->second].shelf_heights_m.size());
    if (p.level != std::min(2, levels - 1)) continue;
    const double centre = p.offset_m + p.width_m / 2;
    int best = -1;
    double best_gap = 1e18;
    for (size_t k = 0; k < slots_.size(); ++k) {
      const Unit& u = units_[slots_[k].unit];
      if (u.kind != UnitKind::kShelf || u.fixture != f->second ||
          u.face != p.face)
        continue;
      const double gap = std::abs(slots_[k].offset_m - centre);
      if (gap < best_gap) {
        best_gap = gap;
        best = static_cast<int>(k);
      }
    }
    if (best < 0 || best_gap > p.width_m / 2 ||
        slots_[best].distance_m < draw.min_distance_m)
      continue;
    pool.emplace_back(static_cast<int>(i), best);
  }
  Rng r = rng_.Fork("drawn_scenarios");
  r.Shuffle(pool);
  int drawn = 0;
  for (const auto& [pi, si] : pool) {
    if (drawn == draw.count) break;
    const Slot& slot = slots_[si];
    const bool crowded = std::any_of(
        scene_.scenarios.begin(), scene_.scenarios.end(), [&](const auto& o) {
          return (o.goal_m - slot.goal_m).norm() < draw.min_separation_m;
        });
    if (crowded) continue;
    const scenes::Placement& p = scene_.placements[pi];
    const scenes::Sku* sku = out_.catalogue.Find(p.sku_id);
    if (sku == nullptr) continue;
    scenes::Scenario out;
    out.id = StrFormat("d%02d", ++drawn);
    out.target = sku->name;
    out.sku_id = sku->id;
    out.distance_m = slot.distance_m;
    out.turns = slot.turns;
    out.goal_m = slot.goal_m;
    out.route_m = slot.route;
    out.in_zone = p.zone == units_[slot.unit].zone;
    out.drawn = true;
    scene_.scenarios.push_back(std::move(out));
  }
}

// Probe targets; the isolated ones (the paper's Ragi and Gud) go on the bottom
// shelf of a unit far from any unit of their own zone.
void Generator::PlaceProbes() {
  std::set<int> used_units;  // isolated probes go to different shelves
  for (const auto& probe : scenario_set_.probes) {
    const scenes::Sku* sku = by_name_.at(probe.product.name);
    scenes::Probe out{
        probe.product.name, sku->id, probe.bottom_shelf, probe.isolated};
    if (probe.isolated) {
      auto centre = [&](int u) {
        const auto& face =
            scene_.fixtures[units_[u].fixture].faces[units_[u].face];
        return FacePoint(face, (units_[u].from_m + units_[u].to_m) / 2);
      };
      int best = -1;
      double best_d = -1;
      for (size_t u = 0; u < units_.size(); ++u) {
        if (units_[u].kind != UnitKind::kShelf || units_[u].zone == sku->zone ||
            used_units.contains(static_cast<int>(u)))
          continue;
        double d = 1e18;
        for (int o : zone_units_[sku->zone])
          d = std::min(d, (centre(o) - centre(static_cast<int>(u))).norm());
        if (zone_units_[sku->zone].empty()) d = 0;
        // Farthest is too far (it would sit in a corner); any unit 4 m away is
        // isolated.
        const double key =
            std::min(d, 4.0) + 1e-3 * units_[u].order / units_.size();
        if (key > best_d) {
          best_d = key;
          best = static_cast<int>(u);
        }
      }
      if (best >= 0) {
        used_units.insert(best);
        ReplaceAt(best,
                  (units_[best].from_m + units_[best].to_m) / 2,
                  probe.bottom_shelf ? 0 : 2,
                  sku->id);
      }
    }
    scene_.probes.push_back(out);
  }
}

void Generator::AddClutter() {
  Rng cr = rng_.Fork("clutter");
  const auto& c = spec_.clutter;
  const double aw = plan_.aisle_width_m;
  int next = 0;
  auto id = [&]() {
    char buf[16];
    std::snprintf(buf, sizeof buf, "C%03d", next++);
    return std::string(buf);
  };
  // Items stand beside a corridor, leaving at least half its width clear.
  auto beside_corridor = [&](double along_min, double size_across) {
    const auto& cor = plan_.corridors[cr.UniformInt(
        0, static_cast<int64_t>(plan_.corridors.size()) - 1)];
    const Vector2d dir = (cor.b - cor.a).normalized();
    const Vector2d n(-dir.y(), dir.x());
    const double len = (cor.b - cor.a).norm();
    const double t =
        cr.Uniform(std::min(along_min, len / 2), std::max(len / 2, len - 0.5));
    const double side = cr.Bernoulli(0.5) ? 1 : -1;
    const double off = std::max(0.0, cor.width_m / 2 - size_across / 2 - 0.05);
    return std::pair<Vector2d, Vector2d>{cor.a + t * dir + side * off * n, dir};
  };
  const scenes::Rgb cart_colors[] = {
      {200, 30, 30}, {30, 90, 200}, {40, 150, 60}, {230, 180, 20}};
  for (int i = 0; i < c.carts; ++i) {
    auto [p, dir] = beside_corridor(3.0, 0.55);
    scene_.clutter.push_back({id(),
                              scenes::ClutterType::kCart,
                              p,
                              {0.9, 0.55},
                              std::atan2(dir.y(), dir.x()),
                              1.0,
                              cart_colors[cr.UniformInt(0, 3)],
                              true});
  }
  for (int i = 0; i < c.crate_stacks; ++i) {
    auto [p, dir] = beside_corridor(1.5, 0.4);
    scene_.clutter.push_back(
        {id(),
         scenes::ClutterType::kCrateStack,
         p,
         {0.6, 0.4},
         std::atan2(dir.y(), dir.x()),
         0.3 * static_cast<double>(cr.UniformInt(1, 3)),
         {static_cast<uint8_t>(cr.UniformInt(120, 200)), 90, 40},
         true});
  }
  for (int i = 0; i < c.promo_displays; ++i) {
    auto [p, dir] = beside_corridor(2.0, std::min(0.8, aw / 2));
    scene_.clutter.push_back({id(),
                              scenes::ClutterType::kPromoDisplay,
                              p,
                              {0.8, std::min(0.8, aw / 2)},
                              0.0,
                              1.5,
                              {static_cast<uint8_t>(cr.UniformInt(0, 255)),
                               static_cast<uint8_t>(cr.UniformInt(0, 255)),
                               220},
                              true});
  }
  const double W = plan_.width_m, D = plan_.depth_m;
  for (int i = 0; i < c.wall_sections; ++i) {
    const double len = cr.Uniform(2.0, 5.0);
    const bool back = cr.Bernoulli(0.5);
    const Vector2d p = back ? Vector2d(cr.Uniform(len / 2, W - len / 2), D)
                            : Vector2d(cr.Bernoulli(0.5) ? 0.0 : W,
                                       cr.Uniform(len / 2, D - len / 2));
    scene_.clutter.push_back({id(),
                              scenes::ClutterType::kWallSection,
                              p,
                              {len, 0.0},
                              back ? 0.0 : M_PI / 2,
                              spec_.store.wall_height_m,
                              {static_cast<uint8_t>(cr.UniformInt(40, 250)),
                               static_cast<uint8_t>(cr.UniformInt(40, 250)),
                               static_cast<uint8_t>(cr.UniformInt(40, 250))},
                              true});
  }
}

void Generator::Rasterise() {
  const double r = kGroundTruthResolutionM;
  const double margin = 0.2;
  const double W = plan_.width_m, D = plan_.depth_m;
  const int cols = static_cast<int>(std::ceil((W + 2 * margin) / r));
  const int rows = static_cast<int>(std::ceil((D + 2 * margin) / r));
  map::OccupancyGrid grid(
      cols, rows, r, {-margin, -margin}, map::Cell::kUnknown);
  grid.FillBox(
      {-0.1, -0.1}, {W + 0.1, D + 0.1}, map::Cell::kOccupied);  // walls
  grid.FillBox({0, 0}, {W, D}, map::Cell::kFree);
  // The door.
  grid.FillBox({scene_.entrance.p_m.x() - 0.6, -0.1},
               {scene_.entrance.p_m.x() + 0.6, 0.0},
               map::Cell::kFree);
  for (const auto& f : scene_.fixtures)
    grid.FillBox(f.min_m, f.max_m, map::Cell::kOccupied);
  out_.occupancy = grid;

  // Zone of every free cell: the zone of the nearest stocked product front.
  cv::Mat seeds(rows, cols, CV_8UC1, cv::Scalar(255));
  std::map<std::pair<int, int>, int> zone_at;  // seed cell → zone index + 1
  std::map<std::string, int> zone_index;
  for (size_t z = 0; z < scene_.zones.size(); ++z)
    zone_index[scene_.zones[z].id] = static_cast<int>(z) + 1;
  for (const auto& p : scene_.placements) {
    const Fixture* f = scene_.FindFixture(p.fixture_id);
    const Vector2d front =
        p.position_m.head<2>() + 0.1 * f->faces[p.face].normal;
    const Eigen::Vector2i cell = grid.CellOf(front);
    if (!grid.Contains(cell.x(), cell.y())) continue;
    seeds.at<uint8_t>(cell.y(), cell.x()) = 0;
    zone_at.emplace(std::pair{cell.y(), cell.x()},
                    zone_index[p.zone]);  // first placement wins
  }
  out_.zone_raster = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(0));
  if (zone_at.empty()) return;
  cv::Mat dist, labels;
  cv::distanceTransform(
      seeds, dist, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  std::map<int, int> zone_of_label;
  for (const auto& [cell, z] : zone_at)
    zone_of_label[labels.at<int>(cell.first, cell.second)] = z;
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < cols; ++col) {
      if (grid.at(col, row) != map::Cell::kFree) continue;
      auto it = zone_of_label.find(labels.at<int>(row, col));
      if (it != zone_of_label.end())
        out_.zone_raster.at<uint8_t>(row, col) =
            static_cast<uint8_t>(it->second);
    }
  }
}

Result<GeneratedStore> Generator::Run() {
  const auto t0 = std::chrono::steady_clock::now();
  GIST_RETURN_IF_ERROR(spec_.Validate());
  scene_.preset = spec_.name;
  scene_.seed = seed_;
  scene_.spec = ToJson(spec_);
  GIST_ASSIGN_OR_RETURN(scene_.zones, LoadZones());
  GIST_RETURN_IF_ERROR(Catalogue());
  GIST_RETURN_IF_ERROR(Plan());
  MakeUnits();
  ScanSlots();
  AssignZones();
  Stock();
  PlaceScenarios();
  DrawScenarios();
  PlaceProbes();
  AddClutter();
  Rasterise();
  out_.generation_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return std::move(out_);
}

}  // namespace

Result<GeneratedStore> GenerateStore(const StoreSpec& spec,
                                     uint64_t seed,
                                     Progress& progress) {
  Generator g(spec, seed, progress);
  return g.Run();
}

}  // namespace gist::generators
