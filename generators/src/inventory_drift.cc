#include "gist/generators/inventory_drift.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"

namespace gist::generators {
namespace {

namespace fs = std::filesystem;

Status Fraction(std::string_view prefix, const char* name, double v) {
  if (v >= 0 && v <= 1) return Ok();
  return InvalidArgument(StrFormat("%.*s%s = %g: must be in [0, 1]",
                                   static_cast<int>(prefix.size()),
                                   prefix.data(),
                                   name,
                                   v));
}

Status ValidateDrift(std::string_view prefix, const InventoryDriftOptions& o) {
  GIST_RETURN_IF_ERROR(Fraction(prefix, "moved_fraction", o.moved_fraction));
  GIST_RETURN_IF_ERROR(
      Fraction(prefix, "out_of_stock_fraction", o.out_of_stock_fraction));
  GIST_RETURN_IF_ERROR(
      Fraction(prefix, "substituted_fraction", o.substituted_fraction));
  const double sum =
      o.moved_fraction + o.out_of_stock_fraction + o.substituted_fraction;
  if (sum > 1 + 1e-12) {
    return InvalidArgument(StrFormat(
        "%.*ssubstituted_fraction: the three fractions sum to %g (> 1)",
        static_cast<int>(prefix.size()),
        prefix.data(),
        sum));
  }
  return Ok();
}

std::string Dot(std::string_view source) {
  return source.empty() ? std::string() : std::string(source) + ".";
}

// Restocks placement p with `sku` in its slot, as the generator places runs.
Status Restock(const scenes::Scene& scene,
               const scenes::Sku& sku,
               double slot_width_m,
               scenes::Placement* p) {
  const scenes::Fixture* f = scene.FindFixture(p->fixture_id);
  if (!f || p->face < 0 || p->face >= static_cast<int>(f->faces.size()) ||
      p->level < 0 || p->level >= static_cast<int>(f->shelf_heights_m.size()))
    return InvalidArgument("inventory drift: placement of " + p->sku_id +
                           " on an unknown fixture, face or level");
  const scenes::ShelfFace& face = f->faces[p->face];
  p->sku_id = sku.id;
  p->facings = std::max(
      1, static_cast<int>(std::floor(slot_width_m / sku.width_m + 1e-9)));
  p->width_m = p->facings * sku.width_m;
  const Eigen::Vector2d t = (face.b - face.a).normalized();
  const Eigen::Vector2d c = face.a + (p->offset_m + p->width_m / 2) * t;
  p->position_m = Eigen::Vector3d(
      c.x(), c.y(), f->shelf_heights_m[p->level] + sku.height_m / 2);
  p->zone = sku.zone;
  return Ok();
}

}  // namespace

Status InventoryDriftOptions::Validate() const {
  return ValidateDrift("InventoryDriftOptions.", *this);
}

nlohmann::json ToJson(const InventoryDriftOptions& o) {
  return {{"moved_fraction", o.moved_fraction},
          {"out_of_stock_fraction", o.out_of_stock_fraction},
          {"substituted_fraction", o.substituted_fraction},
          {"keep_target_skus", o.keep_target_skus}};
}

Result<InventoryDriftOptions> InventoryDriftOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  InventoryDriftOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("moved_fraction", o.moved_fraction);
  r.Optional("out_of_stock_fraction", o.out_of_stock_fraction);
  r.Optional("substituted_fraction", o.substituted_fraction);
  r.Optional("keep_target_skus", o.keep_target_skus);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateDrift(Dot(source), o));
  return o;
}

Result<DriftedScene> ApplyInventoryDrift(const scenes::Scene& scene,
                                         const scenes::Catalogue& catalogue,
                                         const InventoryDriftOptions& options,
                                         uint64_t seed) {
  GIST_RETURN_IF_ERROR(options.Validate());
  DriftedScene out;
  out.scene = scene;
  std::vector<scenes::Placement>& pl = out.scene.placements;
  std::set<std::string> pinned;
  if (options.keep_target_skus) {
    for (const auto& s : scene.scenarios) pinned.insert(s.sku_id);
    for (const auto& p : scene.probes) pinned.insert(p.sku_id);
  }
  std::vector<int> order;
  for (size_t i = 0; i < pl.size(); ++i) {
    if (!catalogue.Find(pl[i].sku_id))
      return NotFound("inventory drift: placement " + std::to_string(i) +
                      ": SKU " + pl[i].sku_id + " not in the catalogue");
    if (!pinned.count(pl[i].sku_id)) order.push_back(static_cast<int>(i));
  }
  Rng rng = Rng(seed).Fork("inventory-drift");
  for (size_t i = order.size(); i > 1; --i)  // Fisher–Yates
    std::swap(order[i - 1],
              order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
  const int n = static_cast<int>(pl.size());
  const int n_moved = static_cast<int>(std::lround(options.moved_fraction * n));
  const int n_out =
      static_cast<int>(std::lround(options.out_of_stock_fraction * n));
  const int n_sub =
      static_cast<int>(std::lround(options.substituted_fraction * n));
  size_t next = 0;
  std::vector<bool> touched(pl.size(), false);
  // Moves: pair each drawn placement with the next drawn one of another zone.
  std::vector<int> pending;
  while (out.moved + 1 < n_moved && next < order.size()) {
    const int a = order[next++];
    auto it = std::find_if(pending.begin(), pending.end(), [&](int b) {
      return pl[b].zone != pl[a].zone;
    });
    if (it == pending.end()) {
      pending.push_back(a);
      continue;
    }
    const int b = *it;
    pending.erase(it);
    const scenes::Sku* sa = catalogue.Find(pl[a].sku_id);
    const scenes::Sku* sb = catalogue.Find(pl[b].sku_id);
    const double wa = pl[a].width_m, wb = pl[b].width_m;
    GIST_RETURN_IF_ERROR(Restock(out.scene, *sb, wa, &pl[a]));
    GIST_RETURN_IF_ERROR(Restock(out.scene, *sa, wb, &pl[b]));
    touched[a] = touched[b] = true;
    out.moved += 2;
  }
  // Placements drawn but left unpaired go back to the pool, in draw order.
  std::vector<int> rest(pending.begin(), pending.end());
  rest.insert(rest.end(), order.begin() + next, order.end());
  size_t ri = 0;
  // Substitutes: SKUs by category, not yet in the scene.
  std::set<std::string> in_scene;
  for (const auto& p : pl) in_scene.insert(p.sku_id);
  std::map<std::string, std::vector<const scenes::Sku*>> by_category;
  for (const auto& s : catalogue.skus) by_category[s.category].push_back(&s);
  while (out.substituted < n_sub && ri < rest.size()) {
    const int a = rest[ri++];
    const scenes::Sku* old = catalogue.Find(pl[a].sku_id);
    std::vector<const scenes::Sku*> cands;
    for (const scenes::Sku* s : by_category[old->category])
      if (!in_scene.count(s->id)) cands.push_back(s);
    if (cands.empty()) {  // a SKU stocked elsewhere, of the same category
      for (const scenes::Sku* s : by_category[old->category])
        if (s->id != old->id) cands.push_back(s);
    }
    if (cands.empty()) {
      for (const auto& s : catalogue.skus)
        if (s.id != old->id) cands.push_back(&s);
    }
    if (cands.empty()) break;  // a one-SKU catalogue
    const scenes::Sku* s =
        cands[rng.UniformInt(0, static_cast<int64_t>(cands.size()) - 1)];
    in_scene.insert(s->id);
    GIST_RETURN_IF_ERROR(Restock(out.scene, *s, pl[a].width_m, &pl[a]));
    touched[a] = true;
    ++out.substituted;
  }
  std::vector<bool> remove(pl.size(), false);
  while (out.out_of_stock < n_out && ri < rest.size()) {
    remove[rest[ri++]] = true;
    ++out.out_of_stock;
  }
  std::vector<scenes::Placement> kept;
  for (size_t i = 0; i < pl.size(); ++i)
    if (!remove[i]) kept.push_back(std::move(pl[i]));
  pl = std::move(kept);
  return out;
}

Status DriftWalkOptions::Validate() const {
  GIST_RETURN_IF_ERROR(ValidateDrift("DriftWalkOptions.drift.", drift));
  if (frames < 1 || frames > 100000)
    return InvalidArgument(StrFormat(
        "DriftWalkOptions.frames = %d: must be in [1, 100000]", frames));
  if (frame_every < 1 || frame_every > 600)
    return InvalidArgument(StrFormat(
        "DriftWalkOptions.frame_every = %d: must be in [1, 600]", frame_every));
  if (seed_offset < 1)
    return InvalidArgument("DriftWalkOptions.seed_offset = 0: must be >= 1");
  return Ok();
}

nlohmann::json ToJson(const DriftWalkOptions& o) {
  return {{"drift", ToJson(o.drift)},
          {"frames", o.frames},
          {"frame_every", o.frame_every},
          {"seed_offset", o.seed_offset}};
}

Result<DriftWalkOptions> DriftWalkOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source) {
  DriftWalkOptions o;
  JsonReader r(j, std::string(source));
  const nlohmann::json& drift = r.Object("drift");
  r.Optional("frames", o.frames);
  r.Optional("frame_every", o.frame_every);
  r.Optional("seed_offset", o.seed_offset);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_ASSIGN_OR_RETURN(
      o.drift, InventoryDriftOptionsFromJson(drift, r.FieldPath("drift")));
  if (auto s = o.Validate(); !s)
    return std::unexpected(s.error().WithContext(source));
  return o;
}

Result<DriftWalk> RenderDriftWalk(const scenes::Scene& scene,
                                  const scenes::Catalogue& catalogue,
                                  const RenderOptions& first_walk,
                                  uint64_t first_seed,
                                  const DriftWalkOptions& options,
                                  uint64_t drift_seed,
                                  const fs::path& scene_dir,
                                  const fs::path& capture_dir,
                                  Progress& progress) {
  GIST_RETURN_IF_ERROR(options.Validate());
  DriftWalk walk;
  GIST_ASSIGN_OR_RETURN(
      walk.drifted,
      ApplyInventoryDrift(scene, catalogue, options.drift, drift_seed));
  std::error_code ec;
  fs::create_directories(scene_dir, ec);
  if (ec)
    return IoError(scene_dir.string() + ": cannot create: " + ec.message());
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
      scene_dir / "scene.json", scenes::SceneToText(walk.drifted.scene)));
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(scene_dir / scene.catalogue_file,
                          scenes::CatalogueToJson(catalogue).dump(1) + "\n"));
  RenderOptions ro = first_walk;
  ro.max_frames = options.frames;
  ro.trajectory.frame_every = options.frame_every;
  GIST_ASSIGN_OR_RETURN(walk.render,
                        RenderCapture(scene_dir,
                                      capture_dir,
                                      ro,
                                      first_seed + options.seed_offset,
                                      progress));
  return walk;
}

}  // namespace gist::generators
