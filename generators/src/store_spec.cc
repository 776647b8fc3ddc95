#include "gist/generators/store_spec.h"

#include <sstream>

#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/scenes/embedded_data.h"

namespace gist::generators {
namespace {

// Reads or writes every field of the spec through one visitor, so the JSON
// reader, the writer and the field list can never disagree.
template <typename Visit>
void VisitStore(StoreSpec::Store& s, Visit&& v) {
  v("area_m2", s.area_m2);
  v("aspect_min", s.aspect_min);
  v("aspect_max", s.aspect_max);
  v("wall_height_m", s.wall_height_m);
}
template <typename Visit>
void VisitAisles(StoreSpec::Aisles& a, Visit&& v) {
  v("width_min_m", a.width_min_m);
  v("width_max_m", a.width_max_m);
  v("gondola_depth_m", a.gondola_depth_m);
  v("gondola_height_m", a.gondola_height_m);
  v("end_cap_depth_m", a.end_cap_depth_m);
  v("front_alley_m", a.front_alley_m);
  v("back_alley_m", a.back_alley_m);
  v("cross_aisle_m", a.cross_aisle_m);
  v("cross_aisle", a.cross_aisle);
  v("cross_aisle_min", a.cross_aisle_min);
  v("cross_aisle_max", a.cross_aisle_max);
}
template <typename Visit>
void VisitShelving(StoreSpec::Shelving& s, Visit&& v) {
  v("levels", s.levels);
  v("bottom_m", s.bottom_m);
  v("top_m", s.top_m);
  v("wall_shelf_depth_m", s.wall_shelf_depth_m);
}
template <typename Visit>
void VisitFront(StoreSpec::Front& f, Visit&& v) {
  v("depth_m", f.depth_m);
  v("checkouts", f.checkouts);
  v("produce_tables", f.produce_tables);
}
template <typename Visit>
void VisitCold(StoreSpec::Cold& c, Visit&& v) {
  v("cooler_length_m", c.cooler_length_m);
  v("freezer_length_m", c.freezer_length_m);
  v("depth_m", c.depth_m);
}
template <typename Visit>
void VisitClutter(StoreSpec::Clutter& c, Visit&& v) {
  v("carts", c.carts);
  v("crate_stacks", c.crate_stacks);
  v("promo_displays", c.promo_displays);
  v("wall_sections", c.wall_sections);
}

template <typename Struct, typename Visitor>
nlohmann::json WriteSection(Struct s, Visitor visitor) {
  nlohmann::json j = nlohmann::json::object();
  visitor(s, [&](const char* key, auto& field) { j[key] = field; });
  return j;
}

template <typename Struct, typename Visitor>
Status ReadSection(JsonReader& parent,
                   const char* key,
                   Struct& s,
                   Visitor visitor) {
  JsonReader r(parent.Object(key), parent.FieldPath(key));
  visitor(s, [&](const char* k, auto& field) { r.Optional(k, field); });
  return r.Finish();
}

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

Status StoreSpec::Validate() const {
  auto bad =
      [](const std::string& field, double value, const std::string& what) {
        return InvalidArgument(field + " = " + Num(value) + ": " + what);
      };
  auto range = [&](const std::string& field,
                   double value,
                   double lo,
                   double hi) -> Status {
    if (!(value >= lo && value <= hi)) {
      return bad(field, value, "must be in [" + Num(lo) + ", " + Num(hi) + "]");
    }
    return Ok();
  };
  if (kind != "grocery" && kind != "warehouse") {
    return InvalidArgument("kind = \"" + kind +
                           "\": must be \"grocery\" or \"warehouse\"");
  }
  // The limit on predicted work (store_spec.h): refused before generating.
  GIST_RETURN_IF_ERROR(range("store.area_m2", store.area_m2, 20, 20000));
  GIST_RETURN_IF_ERROR(range("store.aspect_min", store.aspect_min, 0.5, 3));
  GIST_RETURN_IF_ERROR(
      range("store.aspect_max", store.aspect_max, store.aspect_min, 3));
  GIST_RETURN_IF_ERROR(
      range("store.wall_height_m", store.wall_height_m, 2.2, 20));
  GIST_RETURN_IF_ERROR(range("aisles.width_min_m", aisles.width_min_m, 0.6, 4));
  GIST_RETURN_IF_ERROR(
      range("aisles.width_max_m", aisles.width_max_m, aisles.width_min_m, 4));
  GIST_RETURN_IF_ERROR(
      range("aisles.gondola_depth_m", aisles.gondola_depth_m, 0.3, 3));
  GIST_RETURN_IF_ERROR(
      range("aisles.gondola_height_m", aisles.gondola_height_m, 0.5, 12));
  GIST_RETURN_IF_ERROR(
      range("aisles.end_cap_depth_m", aisles.end_cap_depth_m, 0, 1));
  GIST_RETURN_IF_ERROR(
      range("aisles.front_alley_m", aisles.front_alley_m, 0.8, 5));
  GIST_RETURN_IF_ERROR(
      range("aisles.back_alley_m", aisles.back_alley_m, 0.8, 5));
  GIST_RETURN_IF_ERROR(
      range("aisles.cross_aisle_m", aisles.cross_aisle_m, 0.8, 5));
  GIST_RETURN_IF_ERROR(
      range("aisles.cross_aisle_min", aisles.cross_aisle_min, 0.15, 0.85));
  GIST_RETURN_IF_ERROR(range("aisles.cross_aisle_max",
                             aisles.cross_aisle_max,
                             aisles.cross_aisle_min,
                             0.85));
  GIST_RETURN_IF_ERROR(range("shelving.levels", shelving.levels, 1, 10));
  GIST_RETURN_IF_ERROR(range("shelving.bottom_m", shelving.bottom_m, 0, 2));
  GIST_RETURN_IF_ERROR(
      range("shelving.top_m", shelving.top_m, shelving.bottom_m, 11));
  if (shelving.top_m >= aisles.gondola_height_m) {
    return bad("shelving.top_m",
               shelving.top_m,
               "must be below aisles.gondola_height_m");
  }
  GIST_RETURN_IF_ERROR(range(
      "shelving.wall_shelf_depth_m", shelving.wall_shelf_depth_m, 0.2, 2));
  GIST_RETURN_IF_ERROR(range("front.depth_m", front.depth_m, 0, 10));
  GIST_RETURN_IF_ERROR(range("front.checkouts", front.checkouts, 0, 20));
  GIST_RETURN_IF_ERROR(
      range("front.produce_tables", front.produce_tables, 0, 50));
  GIST_RETURN_IF_ERROR(
      range("cold.cooler_length_m", cold.cooler_length_m, 0, 200));
  GIST_RETURN_IF_ERROR(
      range("cold.freezer_length_m", cold.freezer_length_m, 0, 200));
  GIST_RETURN_IF_ERROR(range("cold.depth_m", cold.depth_m, 0.3, 2));
  GIST_RETURN_IF_ERROR(range("clutter.carts", clutter.carts, 0, 1000));
  GIST_RETURN_IF_ERROR(
      range("clutter.crate_stacks", clutter.crate_stacks, 0, 1000));
  GIST_RETURN_IF_ERROR(
      range("clutter.promo_displays", clutter.promo_displays, 0, 1000));
  GIST_RETURN_IF_ERROR(
      range("clutter.wall_sections", clutter.wall_sections, 0, 1000));
  GIST_RETURN_IF_ERROR(range("zone_attempts", zone_attempts, 1, 100000));
  if (auto s = catalogue.Validate(); !s) return s;
  return Ok();
}

nlohmann::json ToJson(const StoreSpec& spec) {
  nlohmann::json j;
  j["format_version"] = kStoreSpecFormatVersion;
  j["name"] = spec.name;
  j["kind"] = spec.kind;
  j["store"] =
      WriteSection(spec.store, [](auto& s, auto&& v) { VisitStore(s, v); });
  j["aisles"] =
      WriteSection(spec.aisles, [](auto& s, auto&& v) { VisitAisles(s, v); });
  j["shelving"] = WriteSection(spec.shelving,
                               [](auto& s, auto&& v) { VisitShelving(s, v); });
  j["front"] =
      WriteSection(spec.front, [](auto& s, auto&& v) { VisitFront(s, v); });
  j["cold"] =
      WriteSection(spec.cold, [](auto& s, auto&& v) { VisitCold(s, v); });
  j["clutter"] =
      WriteSection(spec.clutter, [](auto& s, auto&& v) { VisitClutter(s, v); });
  j["catalogue"] = ToJson(spec.catalogue);
  j["scenarios"] = spec.scenarios;
  j["zone_attempts"] = spec.zone_attempts;
  return j;
}

Result<StoreSpec> StoreSpecFromJson(const nlohmann::json& j,
                                    const std::string& source) {
  StoreSpec spec;
  auto fail = [&](const Error& e) {
    return std::unexpected(e.WithContext(source));
  };
  JsonReader r(j, "");
  int version = 0;
  r.Required("format_version", version);
  if (r.ok() && version != kStoreSpecFormatVersion) {
    r.Fail("format_version",
           "must be " + std::to_string(kStoreSpecFormatVersion));
  }
  r.Optional("name", spec.name);
  r.Optional("kind", spec.kind);
  r.Optional("scenarios", spec.scenarios);
  r.Optional("zone_attempts", spec.zone_attempts);
  if (auto s = ReadSection(
          r, "store", spec.store, [](auto& x, auto&& v) { VisitStore(x, v); });
      !s)
    return fail(s.error());
  if (auto s = ReadSection(r,
                           "aisles",
                           spec.aisles,
                           [](auto& x, auto&& v) { VisitAisles(x, v); });
      !s)
    return fail(s.error());
  if (auto s = ReadSection(r,
                           "shelving",
                           spec.shelving,
                           [](auto& x, auto&& v) { VisitShelving(x, v); });
      !s)
    return fail(s.error());
  if (auto s = ReadSection(
          r, "front", spec.front, [](auto& x, auto&& v) { VisitFront(x, v); });
      !s)
    return fail(s.error());
  if (auto s = ReadSection(
          r, "cold", spec.cold, [](auto& x, auto&& v) { VisitCold(x, v); });
      !s)
    return fail(s.error());
  if (auto s = ReadSection(r,
                           "clutter",
                           spec.clutter,
                           [](auto& x, auto&& v) { VisitClutter(x, v); });
      !s)
    return fail(s.error());
  const nlohmann::json& cat = r.Object("catalogue");
  if (auto s = r.Finish(); !s) return fail(s.error());
  auto catalogue = CatalogueOptionsFromJson(cat, "catalogue");
  if (!catalogue) return fail(catalogue.error());
  spec.catalogue = *catalogue;
  if (auto s = spec.Validate(); !s) return fail(s.error());
  return spec;
}

Result<StoreSpec> LoadStoreSpec(const std::string& name_or_path,
                                const std::vector<std::string>& overrides) {
  auto with_overrides = [&](nlohmann::json j,
                            const std::string& source) -> Result<StoreSpec> {
    for (const auto& o : overrides) GIST_RETURN_IF_ERROR(ApplyOverride(j, o));
    return StoreSpecFromJson(j, source);
  };
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       name_or_path.ends_with(".json");
  if (!is_path) {
    const std::string key = "presets/" + name_or_path + ".json";
    auto text = scenes::EmbeddedFile(key);
    if (!text) {
      std::string names;
      for (const auto& n : PresetNames())
        names += (names.empty() ? "" : ", ") + n;
      return NotFound("preset '" + name_or_path +
                      "' does not exist (presets: " + names + ")");
    }
    GIST_ASSIGN_OR_RETURN(auto j, ParseJson(*text, key));
    return with_overrides(std::move(j), key);
  }
  GIST_ASSIGN_OR_RETURN(auto j, ReadJsonFile(name_or_path));
  return with_overrides(std::move(j), name_or_path);
}

std::vector<std::string> PresetNames() {
  std::vector<std::string> names;
  for (const std::string& f : scenes::EmbeddedFiles()) {
    if (f.starts_with("presets/") && f.ends_with(".json")) {
      names.push_back(f.substr(8, f.size() - 8 - 5));
    }
  }
  return names;
}

}  // namespace gist::generators
