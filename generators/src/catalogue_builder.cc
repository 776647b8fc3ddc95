#include "gist/generators/catalogue_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/scenes/embedded_data.h"

namespace gist::generators {
namespace {

using scenes::Packaging;
using scenes::Rgb;
using scenes::Sku;

constexpr int64_t kMinSkuCount = 50;
constexpr int64_t kMaxSkuCount = 100000;
constexpr int64_t kMaxMaxFacings = 20;
constexpr double kMaxZipfS = 4.0;
constexpr int kSourceFormatVersion = 1;
constexpr std::string_view kOrganicZone = "organic";
constexpr uint16_t kNoBrand = 0xFFFF;  // brand "" (loose produce)
constexpr Rgb kDefaultLabelColor{40, 40, 40};
// Source limits (they bound the packed sort key of a drawn SKU).
constexpr size_t kMaxCategories = 255;
constexpr size_t kMaxTypes = 0xFFFF;
constexpr size_t kMaxVariants = 0xFFF;
constexpr size_t kMaxSizes = 0xFFF;

// ---------------------------------------------------------------------------
// Options.

std::string FieldName(std::string_view prefix, std::string_view key) {
  return prefix.empty() ? std::string(key)
                        : std::string(prefix) + "." + std::string(key);
}

std::string FormatNumber(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// A source name without '/' and ".json" names an embedded file.
bool IsEmbeddedName(std::string_view source) {
  return source.find('/') == std::string_view::npos &&
         source.find(".json") == std::string_view::npos;
}

std::string EmbeddedLabel(std::string_view source) {
  return "catalogue/" + std::string(source) + ".json";
}

// Integers are taken as int64_t so that a value outside int is reported, not
// narrowed.
Status ValidateFields(std::string_view prefix,
                      const std::string& source,
                      int64_t sku_count,
                      double facings_zipf_s,
                      int64_t max_facings) {
  if (source.empty()) {
    return InvalidArgument(FieldName(prefix, "source") + ": must not be empty");
  }
  if (IsEmbeddedName(source) && !scenes::EmbeddedFile(EmbeddedLabel(source))) {
    return NotFound(FieldName(prefix, "source") + " = \"" + source +
                    "\": no embedded catalogue source " +
                    EmbeddedLabel(source));
  }
  if (sku_count < kMinSkuCount || sku_count > kMaxSkuCount) {
    return InvalidArgument(FieldName(prefix, "sku_count") + " = " +
                           std::to_string(sku_count) + ": must be in [" +
                           std::to_string(kMinSkuCount) + ", " +
                           std::to_string(kMaxSkuCount) + "]");
  }
  if (!(facings_zipf_s > 0.0 && facings_zipf_s <= kMaxZipfS)) {
    return InvalidArgument(FieldName(prefix, "facings_zipf_s") + " = " +
                           FormatNumber(facings_zipf_s) + ": must be in (0, " +
                           FormatNumber(kMaxZipfS) + "]");
  }
  if (max_facings < 1 || max_facings > kMaxMaxFacings) {
    return InvalidArgument(FieldName(prefix, "max_facings") + " = " +
                           std::to_string(max_facings) + ": must be in [1, " +
                           std::to_string(kMaxMaxFacings) + "]");
  }
  return Ok();
}

// ---------------------------------------------------------------------------
// The catalogue source, parsed and validated.

enum class OrganicLine { kNone, kLine, kOnly };

struct SourceFamily {
  std::string id;
  Packaging packaging = Packaging::kBag;
  Rgb color{};
};

struct SourceBrand {
  std::string name;
  Rgb label_color{};
  OrganicLine organic = OrganicLine::kNone;
};

struct SourceSize {
  std::string size;
  Packaging packaging = Packaging::kBox;
  double width_m = 0;
  double height_m = 0;
  double depth_m = 0;
  bool bulky = false;
};

struct SourceType {
  std::string name;
  Rgb base_color{};
  int family = -1;               // index into Source::families
  uint32_t packaging_mask = 0;   // bit per Packaging
  std::vector<uint16_t> brands;  // empty: every brand of the category
};

struct SourceVariant {
  std::string name;
  double weight = 1;
  bool organic = false;
  std::vector<int> types;  // empty: every type
};

struct SourceCategory {
  std::string id;
  std::string name;
  std::string zone;
  double weight = 1;
  Rgb base_color{};
  Rgb label_color = kDefaultLabelColor;
  int color_jitter = 0;
  bool bulky = false;
  bool unbranded = false;
  uint32_t packaging_mask = 0;
  std::vector<SourceSize> sizes;
  std::vector<SourceType> types;
  std::vector<SourceVariant> variants;
  std::vector<uint16_t>
      brands;  // brands listing this category, in source order
  std::unordered_map<std::string, int> type_index;
};

// One draw of a (category, variant) pool.
struct Combo {
  uint16_t brand = kNoBrand;
  uint16_t type = 0;
  uint16_t size = 0;
};

// Every combination of one category and variant; drawn from with the weight.
struct Pool {
  int category = 0;
  int variant = 0;
  bool organic = false;
  double weight = 0;
  std::vector<Combo> combos;
};

struct Source {
  std::string label;  // "catalogue/grocery.json" or the file path, for messages
  double organic_share = 0.07;
  int color_jitter = 10;
  std::vector<SourceFamily> families;
  std::vector<SourceBrand> brands;
  std::vector<SourceCategory> categories;
  std::unordered_map<std::string, int> category_index;
  std::unordered_map<std::string, int> brand_index;
  std::vector<Pool> pools;
};

constexpr uint32_t Bit(Packaging p) { return 1u << static_cast<int>(p); }

std::optional<Packaging> PackagingFromName(std::string_view name) {
  static constexpr std::pair<std::string_view, Packaging> kNames[] = {
      {"bag", Packaging::kBag},
      {"box", Packaging::kBox},
      {"jar", Packaging::kJar},
      {"can", Packaging::kCan},
      {"bottle", Packaging::kBottle},
      {"pouch", Packaging::kPouch},
      {"tray", Packaging::kTray},
      {"loose", Packaging::kLoose}};
  for (const auto& [n, p] : kNames) {
    if (n == name) return p;
  }
  return std::nullopt;
}

// A value inside a JSON document, read through JsonReader without copying it:
// JsonReader marks the key as known, from_json keeps a pointer to the value.
struct JsonRef {
  const nlohmann::json* value = nullptr;
};
void from_json(const nlohmann::json& j, JsonRef& ref) { ref.value = &j; }

std::string Indexed(std::string_view key, size_t i) {
  return std::string(key) + "[" + std::to_string(i) + "]";
}

// The array under `key`, or nullptr (absent, or an error recorded in `r`).
const nlohmann::json* ReadArray(JsonReader& r,
                                std::string_view key,
                                bool required) {
  JsonRef ref;
  if (required) {
    r.Required(key, ref);
  } else {
    r.Optional(key, ref);
  }
  if (!r.ok() || ref.value == nullptr) return nullptr;
  if (!ref.value->is_array()) {
    r.Fail(key, "must be an array");
    return nullptr;
  }
  return ref.value;
}

// Reads [r, g, b]; false when absent or malformed (the error is in `r`).
bool ReadColor(JsonReader& r, std::string_view key, bool required, Rgb& out) {
  JsonRef ref;
  if (required) {
    r.Required(key, ref);
  } else {
    r.Optional(key, ref);
  }
  if (!r.ok() || ref.value == nullptr) return false;
  const nlohmann::json& v = *ref.value;
  bool good = v.is_array() && v.size() == 3;
  for (size_t i = 0; good && i < 3; ++i) {
    good = v[i].is_number_integer() && v[i].get<int64_t>() >= 0 &&
           v[i].get<int64_t>() <= 255;
  }
  if (!good) {
    r.Fail(key, "must be [r, g, b] with integers in [0, 255]");
    return false;
  }
  for (size_t i = 0; i < 3; ++i) out[i] = static_cast<uint8_t>(v[i].get<int>());
  return true;
}

bool ReadStringList(JsonReader& r,
                    std::string_view key,
                    bool required,
                    std::vector<std::string>& out) {
  const nlohmann::json* array = ReadArray(r, key, required);
  if (array == nullptr) return false;
  out.clear();
  for (size_t i = 0; i < array->size(); ++i) {
    if (!(*array)[i].is_string()) {
      r.Fail(Indexed(key, i), "must be a string");
      return false;
    }
    out.push_back((*array)[i].get<std::string>());
  }
  return true;
}

// Reads a packaging list into a bit mask; every entry must be a packaging name
// and, when `allowed` is non-zero, one of `allowed`.
bool ReadPackagingList(JsonReader& r,
                       std::string_view key,
                       bool required,
                       uint32_t allowed,
                       uint32_t& mask) {
  std::vector<std::string> names;
  if (!ReadStringList(r, key, required, names)) return false;
  if (names.empty()) {
    r.Fail(key, "must not be empty");
    return false;
  }
  mask = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::optional<Packaging> p = PackagingFromName(names[i]);
    const std::string at = Indexed(key, i) + " = \"" + names[i] + "\"";
    if (!p) {
      r.Fail(at,
             "must be one of bag, box, jar, can, bottle, pouch, tray, loose");
      return false;
    }
    if (allowed != 0 && (allowed & Bit(*p)) == 0) {
      r.Fail(at, "not among the category's packaging");
      return false;
    }
    if (mask & Bit(*p)) {
      r.Fail(at, "listed twice");
      return false;
    }
    mask |= Bit(*p);
  }
  return true;
}

void CheckPositiveWeight(JsonReader& r, std::string_view key, double value) {
  if (r.ok() && !(value > 0.0 && value <= 1000.0)) {
    r.Fail(std::string(key) + " = " + FormatNumber(value),
           "must be in (0, 1000]");
  }
}

// The zone ids of the embedded zones.json, or nullptr when it is unavailable.
const std::set<std::string, std::less<>>* KnownZones() {
  static const std::optional<std::set<std::string, std::less<>>> zones =
      []() -> std::optional<std::set<std::string, std::less<>>> {
    const std::optional<std::string_view> text =
        scenes::EmbeddedFile("zones.json");
    if (!text) return std::nullopt;
    Result<nlohmann::json> j = ParseJson(*text, "zones.json");
    if (!j || !j->is_object() || !j->contains("zones") ||
        !(*j)["zones"].is_array()) {
      return std::nullopt;
    }
    std::set<std::string, std::less<>> ids;
    for (const nlohmann::json& z : (*j)["zones"]) {
      if (z.is_object() && z.contains("id") && z["id"].is_string()) {
        ids.insert(z["id"].get<std::string>());
      }
    }
    return ids;
  }();
  return zones ? &*zones : nullptr;
}

class SourceParser {
 public:
  explicit SourceParser(Source& src) : src_(src) {}

  Status Parse(const nlohmann::json& doc) {
    JsonReader r(doc, "");
    int64_t version = 0;
    r.Required("format_version", version);
    if (r.ok() && version != kSourceFormatVersion) {
      r.Fail("format_version = " + std::to_string(version),
             "must be " + std::to_string(kSourceFormatVersion));
    }
    std::string about;
    r.Optional("about", about);
    r.Optional("organic_share", src_.organic_share);
    r.CheckRange("organic_share", src_.organic_share, 0.0, 0.5);
    int64_t jitter = src_.color_jitter;
    r.Optional("color_jitter", jitter);
    r.CheckRange("color_jitter", static_cast<double>(jitter), 0, 64);
    src_.color_jitter = static_cast<int>(jitter);
    const nlohmann::json* families = ReadArray(r, "look_alike_families", false);
    const nlohmann::json* brands = ReadArray(r, "brands", true);
    const nlohmann::json* categories = ReadArray(r, "categories", true);
    GIST_RETURN_IF_ERROR(r.Finish());

    if (families != nullptr) {
      for (size_t i = 0; i < families->size(); ++i) {
        GIST_RETURN_IF_ERROR(
            ParseFamily((*families)[i], Indexed("look_alike_families", i)));
      }
    }
    if (categories->empty() || categories->size() > kMaxCategories) {
      return InvalidArgument("categories: must have 1 to " +
                             std::to_string(kMaxCategories) + " entries");
    }
    type_brand_names_.resize(categories->size());
    for (size_t i = 0; i < categories->size(); ++i) {
      GIST_RETURN_IF_ERROR(
          ParseCategory((*categories)[i], Indexed("categories", i), i));
    }
    for (size_t i = 0; i < brands->size(); ++i) {
      GIST_RETURN_IF_ERROR(ParseBrand((*brands)[i], Indexed("brands", i)));
    }
    GIST_RETURN_IF_ERROR(ResolveTypeBrands());
    return CheckConsistency();
  }

 private:
  Status ParseFamily(const nlohmann::json& j, const std::string& path) {
    JsonReader r(j, path);
    SourceFamily f;
    std::string packaging;
    r.Required("id", f.id);
    r.Required("packaging", packaging);
    ReadColor(r, "base_color", true, f.color);
    if (r.ok() && f.id.empty()) r.Fail("id", "must not be empty");
    if (r.ok() && !PackagingFromName(packaging)) {
      r.Fail("packaging = \"" + packaging + "\"", "unknown packaging");
    }
    GIST_RETURN_IF_ERROR(r.Finish());
    f.packaging = *PackagingFromName(packaging);
    if (!family_index_.emplace(f.id, static_cast<int>(src_.families.size()))
             .second) {
      return InvalidArgument(path + ".id = \"" + f.id +
                             "\": duplicate family id");
    }
    src_.families.push_back(std::move(f));
    return Ok();
  }

  Status ParseCategory(const nlohmann::json& j,
                       const std::string& path,
                       size_t index) {
    JsonReader r(j, path);
    SourceCategory c;
    r.Required("id", c.id);
    r.Required("name", c.name);
    r.Required("zone", c.zone);
    r.Required("weight", c.weight);
    CheckPositiveWeight(r, "weight", c.weight);
    ReadColor(r, "base_color", true, c.base_color);
    ReadColor(r, "label_color", false, c.label_color);
    int64_t jitter = src_.color_jitter;
    r.Optional("color_jitter", jitter);
    r.CheckRange("color_jitter", static_cast<double>(jitter), 0, 64);
    c.color_jitter = static_cast<int>(jitter);
    r.Optional("bulky", c.bulky);
    r.Optional("unbranded", c.unbranded);
    ReadPackagingList(r, "packaging", true, 0, c.packaging_mask);
    const nlohmann::json* sizes = ReadArray(r, "sizes", true);
    const nlohmann::json* types = ReadArray(r, "types", true);
    const nlohmann::json* variants = ReadArray(r, "variants", true);
    if (r.ok() && c.id.empty()) r.Fail("id", "must not be empty");
    if (r.ok()) {
      const auto* zones = KnownZones();
      if (zones != nullptr && !zones->contains(c.zone)) {
        r.Fail("zone = \"" + c.zone + "\"", "unknown zone (not in zones.json)");
      }
    }
    if (r.ok() && (sizes->empty() || sizes->size() > kMaxSizes)) {
      r.Fail("sizes",
             "must have 1 to " + std::to_string(kMaxSizes) + " entries");
    }
    if (r.ok() && (types->empty() || types->size() > kMaxTypes)) {
      r.Fail("types",
             "must have 1 to " + std::to_string(kMaxTypes) + " entries");
    }
    if (r.ok() && (variants->empty() || variants->size() > kMaxVariants)) {
      r.Fail("variants",
             "must have 1 to " + std::to_string(kMaxVariants) + " entries");
    }
    GIST_RETURN_IF_ERROR(r.Finish());

    uint32_t sized = 0;
    std::set<std::string, std::less<>> labels;
    for (size_t i = 0; i < sizes->size(); ++i) {
      const std::string at = path + "." + Indexed("sizes", i);
      JsonReader sr((*sizes)[i], at);
      SourceSize s;
      s.bulky = c.bulky;
      std::string packaging;
      sr.Required("size", s.size);
      sr.Required("packaging", packaging);
      sr.Required("width_m", s.width_m);
      sr.CheckRange("width_m", s.width_m, 0.001, 3.0);
      sr.Required("height_m", s.height_m);
      sr.CheckRange("height_m", s.height_m, 0.001, 3.0);
      sr.Required("depth_m", s.depth_m);
      sr.CheckRange("depth_m", s.depth_m, 0.001, 3.0);
      sr.Optional("bulky", s.bulky);
      if (sr.ok() && s.size.empty()) sr.Fail("size", "must not be empty");
      if (sr.ok() && !labels.insert(s.size).second) {
        sr.Fail("size = \"" + s.size + "\"", "duplicate size in the category");
      }
      const std::optional<Packaging> p = PackagingFromName(packaging);
      if (sr.ok() && (!p || (c.packaging_mask & Bit(*p)) == 0)) {
        sr.Fail("packaging = \"" + packaging + "\"",
                "not among the category's packaging");
      }
      GIST_RETURN_IF_ERROR(sr.Finish());
      s.packaging = *p;
      sized |= Bit(s.packaging);
      c.sizes.push_back(std::move(s));
    }
    if (sized != c.packaging_mask) {
      return InvalidArgument(
          path + ".packaging: every packaging needs at least one size");
    }

    for (size_t i = 0; i < types->size(); ++i) {
      const std::string at = path + "." + Indexed("types", i);
      SourceType t;
      t.base_color = c.base_color;
      t.packaging_mask = c.packaging_mask;
      std::vector<std::string> brand_names;
      if ((*types)[i].is_string()) {
        t.name = (*types)[i].get<std::string>();
      } else {
        JsonReader tr((*types)[i], at);
        std::string family;
        tr.Required("name", t.name);
        ReadColor(tr, "base_color", false, t.base_color);
        tr.Optional("family", family);
        JsonRef packaging;
        tr.Optional("packaging", packaging);
        if (packaging.value != nullptr) {
          ReadPackagingList(
              tr, "packaging", false, c.packaging_mask, t.packaging_mask);
        }
        ReadStringList(tr, "brands", false, brand_names);
        if (tr.ok() && !family.empty()) {
          auto it = family_index_.find(family);
          if (it == family_index_.end()) {
            tr.Fail("family = \"" + family + "\"", "unknown look-alike family");
          } else if ((t.packaging_mask &
                      Bit(src_.families[it->second].packaging)) == 0) {
            tr.Fail("family = \"" + family + "\"",
                    "the family's packaging is not among the type's packaging");
          } else {
            t.family = it->second;
          }
        }
        GIST_RETURN_IF_ERROR(tr.Finish());
      }
      if (t.name.empty())
        return InvalidArgument(at + ": the type name must not be empty");
      if (!c.type_index.emplace(t.name, static_cast<int>(c.types.size()))
               .second) {
        return InvalidArgument(at + " = \"" + t.name +
                               "\": duplicate type in the category");
      }
      type_brand_names_[index].push_back(std::move(brand_names));
      c.types.push_back(std::move(t));
    }

    std::set<std::string, std::less<>> variant_names;
    for (size_t i = 0; i < variants->size(); ++i) {
      const std::string at = path + "." + Indexed("variants", i);
      JsonReader vr((*variants)[i], at);
      SourceVariant v;
      std::vector<std::string> type_names;
      vr.Required("name", v.name);
      vr.Required("weight", v.weight);
      CheckPositiveWeight(vr, "weight", v.weight);
      vr.Optional("organic", v.organic);
      ReadStringList(vr, "types", false, type_names);
      if (vr.ok() && !variant_names.insert(v.name).second) {
        vr.Fail("name = \"" + v.name + "\"",
                "duplicate variant in the category");
      }
      for (size_t k = 0; vr.ok() && k < type_names.size(); ++k) {
        auto it = c.type_index.find(type_names[k]);
        if (it == c.type_index.end()) {
          vr.Fail(Indexed("types", k) + " = \"" + type_names[k] + "\"",
                  "not a type of the category");
        } else {
          v.types.push_back(it->second);
        }
      }
      GIST_RETURN_IF_ERROR(vr.Finish());
      c.variants.push_back(std::move(v));
    }

    if (!src_.category_index
             .emplace(c.id, static_cast<int>(src_.categories.size()))
             .second) {
      return InvalidArgument(path + ".id = \"" + c.id +
                             "\": duplicate category id");
    }
    src_.categories.push_back(std::move(c));
    return Ok();
  }

  Status ParseBrand(const nlohmann::json& j, const std::string& path) {
    JsonReader r(j, path);
    SourceBrand b;
    std::string organic = "none";
    std::vector<std::string> categories;
    r.Required("name", b.name);
    ReadColor(r, "label_color", true, b.label_color);
    r.Optional("organic", organic);
    ReadStringList(r, "categories", true, categories);
    if (r.ok() && b.name.empty()) r.Fail("name", "must not be empty");
    if (r.ok()) {
      if (organic == "none") {
        b.organic = OrganicLine::kNone;
      } else if (organic == "line") {
        b.organic = OrganicLine::kLine;
      } else if (organic == "only") {
        b.organic = OrganicLine::kOnly;
      } else {
        r.Fail("organic = \"" + organic + "\"",
               "must be \"none\", \"line\" or \"only\"");
      }
    }
    if (r.ok() && categories.empty()) r.Fail("categories", "must not be empty");
    const auto brand = static_cast<uint16_t>(src_.brands.size());
    std::vector<int> made;
    for (size_t k = 0; r.ok() && k < categories.size(); ++k) {
      const std::string at =
          Indexed("categories", k) + " = \"" + categories[k] + "\"";
      auto it = src_.category_index.find(categories[k]);
      if (it == src_.category_index.end()) {
        r.Fail(at, "unknown category");
        break;
      }
      if (std::find(made.begin(), made.end(), it->second) != made.end()) {
        r.Fail(at, "listed twice");
        break;
      }
      const SourceCategory& c = src_.categories[it->second];
      if (b.organic == OrganicLine::kOnly &&
          std::none_of(c.variants.begin(),
                       c.variants.end(),
                       [](const SourceVariant& v) { return v.organic; })) {
        r.Fail(at,
               "the brand sells only organic products but the category has no "
               "organic variant");
        break;
      }
      made.push_back(it->second);
    }
    GIST_RETURN_IF_ERROR(r.Finish());
    if (src_.brands.size() >= kNoBrand)
      return InvalidArgument(path + ": too many brands");
    if (!src_.brand_index.emplace(b.name, brand).second) {
      return InvalidArgument(path + ".name = \"" + b.name +
                             "\": duplicate brand");
    }
    for (int c : made) src_.categories[c].brands.push_back(brand);
    src_.brands.push_back(std::move(b));
    return Ok();
  }

  Status ResolveTypeBrands() {
    for (size_t ci = 0; ci < src_.categories.size(); ++ci) {
      SourceCategory& c = src_.categories[ci];
      for (size_t ti = 0; ti < c.types.size(); ++ti) {
        const std::vector<std::string>& names = type_brand_names_[ci][ti];
        for (size_t k = 0; k < names.size(); ++k) {
          const std::string at = "categories[" + std::to_string(ci) +
                                 "].types[" + std::to_string(ti) + "].brands[" +
                                 std::to_string(k) + "] = \"" + names[k] + "\"";
          auto it = src_.brand_index.find(names[k]);
          if (it == src_.brand_index.end())
            return InvalidArgument(at + ": unknown brand");
          const auto brand = static_cast<uint16_t>(it->second);
          if (std::find(c.brands.begin(), c.brands.end(), brand) ==
              c.brands.end()) {
            return InvalidArgument(at + ": the brand does not make category '" +
                                   c.id + "'");
          }
          c.types[ti].brands.push_back(brand);
        }
      }
    }
    return Ok();
  }

  Status CheckConsistency() {
    for (size_t ci = 0; ci < src_.categories.size(); ++ci) {
      const SourceCategory& c = src_.categories[ci];
      if (c.brands.empty() && !c.unbranded) {
        return InvalidArgument(Indexed("categories", ci) + " (" + c.id +
                               "): no brand makes it and it is not unbranded");
      }
    }
    for (size_t fi = 0; fi < src_.families.size(); ++fi) {
      std::set<int> categories;
      for (size_t ci = 0; ci < src_.categories.size(); ++ci) {
        for (const SourceType& t : src_.categories[ci].types) {
          if (t.family == static_cast<int>(fi))
            categories.insert(static_cast<int>(ci));
        }
      }
      if (categories.size() < 2) {
        return InvalidArgument(
            Indexed("look_alike_families", fi) + " (" + src_.families[fi].id +
            "): used by types of " + std::to_string(categories.size()) +
            " categories; a look-alike family must span at least 2");
      }
    }
    return Ok();
  }

  Source& src_;
  std::unordered_map<std::string, int> family_index_;
  // Per category, per type: the brand names of its "brands" restriction,
  // resolved once every brand is known.
  std::vector<std::vector<std::vector<std::string>>> type_brand_names_;
};

bool BrandSellsVariant(const Source& src,
                       uint16_t brand,
                       const SourceVariant& v) {
  const OrganicLine line =
      brand == kNoBrand ? OrganicLine::kNone : src.brands[brand].organic;
  return v.organic ? line != OrganicLine::kNone : line != OrganicLine::kOnly;
}

// Every (category, variant) pool with all its brand × type × size combinations.
void EnumeratePools(Source& src) {
  for (size_t ci = 0; ci < src.categories.size(); ++ci) {
    const SourceCategory& c = src.categories[ci];
    std::vector<uint16_t> makers = c.brands;
    if (c.unbranded) makers.push_back(kNoBrand);
    double class_weight[2] = {0, 0};
    for (const SourceVariant& v : c.variants)
      class_weight[v.organic] += v.weight;
    for (size_t vi = 0; vi < c.variants.size(); ++vi) {
      const SourceVariant& v = c.variants[vi];
      Pool pool;
      pool.category = static_cast<int>(ci);
      pool.variant = static_cast<int>(vi);
      pool.organic = v.organic;
      pool.weight = c.weight * v.weight / class_weight[v.organic];
      std::vector<int> types = v.types;
      if (types.empty()) {
        types.resize(c.types.size());
        std::iota(types.begin(), types.end(), 0);
      }
      for (uint16_t brand : makers) {
        if (!BrandSellsVariant(src, brand, v)) continue;
        for (int ti : types) {
          const SourceType& t = c.types[ti];
          if (!t.brands.empty() &&
              std::find(t.brands.begin(), t.brands.end(), brand) ==
                  t.brands.end()) {
            continue;
          }
          for (size_t si = 0; si < c.sizes.size(); ++si) {
            const SourceSize& s = c.sizes[si];
            if ((t.packaging_mask & Bit(s.packaging)) == 0) continue;
            if (s.packaging == Packaging::kLoose && brand != kNoBrand) continue;
            pool.combos.push_back(Combo{
                brand, static_cast<uint16_t>(ti), static_cast<uint16_t>(si)});
          }
        }
      }
      if (!pool.combos.empty()) src.pools.push_back(std::move(pool));
    }
  }
}

Result<std::shared_ptr<const Source>> ParseSource(const nlohmann::json& doc,
                                                  std::string label) {
  auto src = std::make_shared<Source>();
  src->label = std::move(label);
  SourceParser parser(*src);
  if (Status s = parser.Parse(doc); !s)
    return std::unexpected(s.error().WithContext(src->label));
  EnumeratePools(*src);
  return std::shared_ptr<const Source>(std::move(src));
}

// Embedded sources are immutable, so each is parsed once per process.
Result<std::shared_ptr<const Source>> LoadSource(const std::string& source) {
  if (!IsEmbeddedName(source)) {
    GIST_ASSIGN_OR_RETURN(nlohmann::json doc, ReadJsonFile(source));
    return ParseSource(doc, source);
  }
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const Source>, std::less<>>
      cache;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(source); it != cache.end()) return it->second;
  const std::string label = EmbeddedLabel(source);
  const std::optional<std::string_view> text = scenes::EmbeddedFile(label);
  if (!text) {
    return NotFound("catalogue.source = \"" + source +
                    "\": no embedded catalogue source " + label);
  }
  GIST_ASSIGN_OR_RETURN(nlohmann::json doc, ParseJson(*text, label));
  GIST_ASSIGN_OR_RETURN(std::shared_ptr<const Source> parsed,
                        ParseSource(doc, label));
  cache.emplace(source, parsed);
  return parsed;
}

// ---------------------------------------------------------------------------
// SKUs.

// "<brand> <variant> <type>" with empty parts omitted; the brand is also
// omitted when the type already starts with it ("Parle G").
std::string SkuName(std::string_view brand,
                    std::string_view variant,
                    std::string_view type) {
  std::string name;
  auto append = [&name](std::string_view part) {
    if (part.empty()) return;
    if (!name.empty()) name += ' ';
    name += part;
  };
  const bool type_has_brand =
      !brand.empty() && type.starts_with(brand) &&
      (type.size() == brand.size() || type[brand.size()] == ' ');
  if (!type_has_brand) append(brand);
  append(variant);
  append(type);
  return name;
}

std::string ProductKey(std::string_view brand,
                       std::string_view type,
                       std::string_view variant) {
  std::string key;
  key.reserve(brand.size() + type.size() + variant.size() + 2);
  key.append(brand).append(1, '\x1f').append(type).append(1, '\x1f').append(
      variant);
  return key;
}

// The base colour of a product; look-alike families share theirs exactly, the
// rest are jittered per product (the same for every size of it).
Rgb BaseColor(const Source& src,
              const SourceCategory& c,
              const SourceType* t,
              Packaging packaging,
              const Rng& color_rng,
              const std::string& product_key,
              std::string& family) {
  if (t != nullptr && t->family >= 0 &&
      src.families[t->family].packaging == packaging) {
    family = src.families[t->family].id;
    return src.families[t->family].color;
  }
  family.clear();
  Rgb color = t != nullptr ? t->base_color : c.base_color;
  if (c.color_jitter == 0) return color;
  Rng jitter = color_rng.Fork(c.id + '\x1f' + product_key);
  for (uint8_t& channel : color) {
    const int64_t v =
        channel + jitter.UniformInt(-c.color_jitter, c.color_jitter);
    channel = static_cast<uint8_t>(std::clamp<int64_t>(v, 0, 255));
  }
  return color;
}

void SetSize(const SourceSize& s, Sku& sku) {
  sku.packaging = s.packaging;
  sku.size = s.size;
  sku.width_m = s.width_m;
  sku.height_m = s.height_m;
  sku.depth_m = s.depth_m;
  sku.bulky = s.bulky;
}

Sku PinnedSku(const Source& src,
              int category,
              const PinnedProduct& p,
              const Rng& color_rng) {
  const SourceCategory& c = src.categories[category];
  const auto type_it = c.type_index.find(p.product_type);
  const SourceType* t =
      type_it == c.type_index.end() ? nullptr : &c.types[type_it->second];
  const uint32_t mask = t != nullptr ? t->packaging_mask : c.packaging_mask;
  // The first size the type allows (loose only when unbranded), else the first.
  const SourceSize* size = nullptr;
  for (const SourceSize& s : c.sizes) {
    if ((mask & Bit(s.packaging)) != 0 &&
        (s.packaging != Packaging::kLoose || p.brand.empty())) {
      size = &s;
      break;
    }
  }
  if (size == nullptr) size = &c.sizes.front();

  Sku sku;
  sku.name = p.name;
  sku.brand = p.brand;
  sku.product_type = p.product_type;
  sku.variant = p.variant;
  sku.category = c.id;
  sku.zone = p.organic ? std::string(kOrganicZone) : c.zone;
  sku.organic = p.organic;
  SetSize(*size, sku);
  sku.base_color = BaseColor(src,
                             c,
                             t,
                             size->packaging,
                             color_rng,
                             ProductKey(p.brand, p.product_type, p.variant),
                             sku.look_alike_family);
  const auto brand_it = src.brand_index.find(p.brand);
  sku.label_color = p.brand.empty() || brand_it == src.brand_index.end()
                        ? c.label_color
                        : src.brands[brand_it->second].label_color;
  return sku;
}

struct Drawn {
  int category = 0;
  int variant = 0;
  Combo combo;
  std::string name;

  // Source order: category, type, brand (unbranded last), variant, size. The
  // parser bounds every index to its field width.
  uint64_t Order() const {
    return static_cast<uint64_t>(category) << 56 |
           static_cast<uint64_t>(combo.type) << 40 |
           static_cast<uint64_t>(combo.brand) << 24 |
           static_cast<uint64_t>(variant) << 12 | combo.size;
  }
};

Sku DrawnSku(const Source& src, Drawn& d, const Rng& color_rng) {
  const SourceCategory& c = src.categories[d.category];
  const SourceVariant& v = c.variants[d.variant];
  const SourceType& t = c.types[d.combo.type];
  Sku sku;
  sku.name = std::move(d.name);
  if (d.combo.brand != kNoBrand) sku.brand = src.brands[d.combo.brand].name;
  sku.product_type = t.name;
  sku.variant = v.name;
  sku.category = c.id;
  sku.zone = v.organic ? std::string(kOrganicZone) : c.zone;
  sku.organic = v.organic;
  const SourceSize& s = c.sizes[d.combo.size];
  SetSize(s, sku);
  sku.base_color = BaseColor(src,
                             c,
                             &t,
                             s.packaging,
                             color_rng,
                             ProductKey(sku.brand, t.name, v.name),
                             sku.look_alike_family);
  sku.label_color = d.combo.brand == kNoBrand
                        ? c.label_color
                        : src.brands[d.combo.brand].label_color;
  return sku;
}

bool SamePinned(const PinnedProduct& a, const PinnedProduct& b) {
  return std::tie(a.name,
                  a.brand,
                  a.product_type,
                  a.variant,
                  a.category,
                  a.organic) ==
         std::tie(
             b.name, b.brand, b.product_type, b.variant, b.category, b.organic);
}

// Draws distinct SKUs without replacement: a (category, variant) pool by its
// weight, then a uniform remaining combination of it.
class Drawer {
 public:
  Drawer(const Source& src, Rng rng) : src_(src), rng_(rng) {
    combos_.reserve(src.pools.size());
    for (const Pool& p : src.pools) combos_.push_back(p.combos);
  }

  // Names (and brand/type/variant products) that pinned products own.
  void Reserve(const Sku& pinned) {
    reserved_names_.insert(pinned.name);
    reserved_products_.insert(
        ProductKey(pinned.brand, pinned.product_type, pinned.variant));
    taken_.insert(pinned.name + '\n' + pinned.size);
  }

  // Appends up to `count` SKUs from the organic or the other pools; returns how
  // many.
  int64_t Draw(bool organic, int64_t count, std::vector<Drawn>& out) {
    taken_.reserve(taken_.size() + static_cast<size_t>(count));
    std::vector<size_t> pools;
    std::vector<double> weights;
    for (size_t i = 0; i < src_.pools.size(); ++i) {
      if (src_.pools[i].organic == organic && !combos_[i].empty()) {
        pools.push_back(i);
        weights.push_back(src_.pools[i].weight);
      }
    }
    size_t active = pools.size();
    int64_t drawn = 0;
    while (drawn < count && active > 0) {
      const size_t k = rng_.Weighted(weights);
      const Pool& pool = src_.pools[pools[k]];
      std::vector<Combo>& combos = combos_[pools[k]];
      const auto j = static_cast<size_t>(
          rng_.UniformInt(0, static_cast<int64_t>(combos.size()) - 1));
      const Combo combo = combos[j];
      combos[j] = combos.back();
      combos.pop_back();
      if (combos.empty()) {
        weights[k] = 0;
        --active;
      }
      const SourceCategory& c = src_.categories[pool.category];
      const std::string& brand =
          combo.brand == kNoBrand ? kEmpty : src_.brands[combo.brand].name;
      const std::string& type = c.types[combo.type].name;
      const std::string& variant = c.variants[pool.variant].name;
      std::string name = SkuName(brand, variant, type);
      if (reserved_names_.contains(name) ||
          reserved_products_.contains(ProductKey(brand, type, variant)) ||
          !taken_.insert(name + '\n' + c.sizes[combo.size].size).second) {
        continue;
      }
      out.push_back(Drawn{pool.category, pool.variant, combo, std::move(name)});
      ++drawn;
    }
    return drawn;
  }

 private:
  inline static const std::string kEmpty;
  const Source& src_;
  Rng rng_;
  std::vector<std::vector<Combo>> combos_;
  std::unordered_set<std::string> reserved_names_;
  std::unordered_set<std::string> reserved_products_;
  std::unordered_set<std::string> taken_;  // name '\n' size
};

std::string SkuId(size_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "sku-%06zu", index);
  return buffer;
}

}  // namespace

Status CatalogueOptions::Validate() const {
  return ValidateFields(
      "catalogue", source, sku_count, facings_zipf_s, max_facings);
}

nlohmann::json ToJson(const CatalogueOptions& o) {
  return nlohmann::json{{"source", o.source},
                        {"sku_count", o.sku_count},
                        {"facings_zipf_s", o.facings_zipf_s},
                        {"max_facings", o.max_facings}};
}

Result<CatalogueOptions> CatalogueOptionsFromJson(const nlohmann::json& j,
                                                  const std::string& path) {
  CatalogueOptions o;
  int64_t sku_count = o.sku_count;
  int64_t max_facings = o.max_facings;
  JsonReader r(j, path);
  r.Optional("source", o.source);
  r.Optional("sku_count", sku_count);
  r.Optional("facings_zipf_s", o.facings_zipf_s);
  r.Optional("max_facings", max_facings);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(
      ValidateFields(path, o.source, sku_count, o.facings_zipf_s, max_facings));
  o.sku_count = static_cast<int>(sku_count);
  o.max_facings = static_cast<int>(max_facings);
  return o;
}

Result<scenes::Catalogue> BuildCatalogue(
    const CatalogueOptions& options,
    const std::vector<PinnedProduct>& pinned,
    uint64_t seed) {
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_ASSIGN_OR_RETURN(std::shared_ptr<const Source> source,
                        LoadSource(options.source));
  const Source& src = *source;
  const Rng rng(seed);
  const Rng color_rng = rng.Fork("color");
  Drawer drawer(src, rng.Fork("selection"));

  scenes::Catalogue catalogue;
  std::vector<Sku>& skus = catalogue.skus;
  skus.reserve(static_cast<size_t>(options.sku_count));

  // Pinned products first, each once.
  std::unordered_map<std::string, const PinnedProduct*> seen;
  int64_t pinned_organic = 0;
  for (const PinnedProduct& p : pinned) {
    if (p.name.empty()) {
      return InvalidArgument("pinned product (product_type '" + p.product_type +
                             "'): name must not be empty");
    }
    auto [it, inserted] = seen.emplace(p.name, &p);
    if (!inserted) {
      if (!SamePinned(*it->second, p)) {
        return InvalidArgument("pinned product '" + p.name +
                               "' is given twice with different fields");
      }
      continue;
    }
    auto category = src.category_index.find(p.category);
    if (category == src.category_index.end()) {
      return InvalidArgument("pinned product '" + p.name +
                             "': unknown category '" + p.category +
                             "' (not in " + src.label + ")");
    }
    skus.push_back(PinnedSku(src, category->second, p, color_rng));
    drawer.Reserve(skus.back());
    pinned_organic += p.organic ? 1 : 0;
  }
  const auto pinned_count = static_cast<int64_t>(skus.size());
  if (pinned_count > options.sku_count) {
    return InvalidArgument(
        "catalogue.sku_count = " + std::to_string(options.sku_count) +
        ": fewer than the " + std::to_string(pinned_count) +
        " pinned products");
  }

  // The rest: the organic share first, then the others; whichever runs out is
  // made up from the other kind.
  const int64_t to_draw = options.sku_count - pinned_count;
  const int64_t organic_target = std::clamp<int64_t>(
      std::llround(src.organic_share * options.sku_count) - pinned_organic,
      0,
      to_draw);
  std::vector<Drawn> drawn;
  drawn.reserve(static_cast<size_t>(to_draw));
  int64_t got = drawer.Draw(true, organic_target, drawn);
  got += drawer.Draw(false, to_draw - got, drawn);
  if (got < to_draw) got += drawer.Draw(true, to_draw - got, drawn);
  if (got < to_draw) {
    return FailedPrecondition(
        src.label + " can yield only " + std::to_string(got + pinned_count) +
        " distinct SKUs (" + std::to_string(pinned_count) +
        " of them pinned); catalogue.sku_count = " +
        std::to_string(options.sku_count));
  }
  std::vector<std::pair<uint64_t, size_t>> order(drawn.size());
  for (size_t i = 0; i < drawn.size(); ++i) order[i] = {drawn[i].Order(), i};
  std::sort(order.begin(), order.end());
  for (const auto& [key, i] : order)
    skus.push_back(DrawnSku(src, drawn[i], color_rng));

  // Ids in the final order; facings by a random popularity rank (Zipf).
  std::vector<int64_t> ranks(skus.size());
  std::iota(ranks.begin(), ranks.end(), 1);
  Rng facings_rng = rng.Fork("facings");
  facings_rng.Shuffle(ranks);
  for (size_t i = 0; i < skus.size(); ++i) {
    skus[i].id = SkuId(i + 1);
    // Zipf over the relative rank x = r / N, so the shape does not depend on
    // the catalogue's size: about 63% of SKUs get one facing, a tenth the cap.
    const double x =
        static_cast<double>(ranks[i]) / static_cast<double>(skus.size());
    const double facings = 0.5 * std::pow(x, -options.facings_zipf_s);
    skus[i].facings = std::clamp(
        static_cast<int>(std::lround(facings)), 1, options.max_facings);
  }
  return catalogue;
}

}  // namespace gist::generators
