#include "gist/scenes/catalogue.h"

#include <set>

#include "gist/common/json_reader.h"

namespace gist::scenes {

NLOHMANN_JSON_SERIALIZE_ENUM(Packaging,
                             {{Packaging::kBag, "bag"},
                              {Packaging::kBox, "box"},
                              {Packaging::kJar, "jar"},
                              {Packaging::kCan, "can"},
                              {Packaging::kBottle, "bottle"},
                              {Packaging::kPouch, "pouch"},
                              {Packaging::kTray, "tray"},
                              {Packaging::kLoose, "loose"}})

std::string_view PackagingName(Packaging p) {
  switch (p) {
    case Packaging::kBag:
      return "bag";
    case Packaging::kBox:
      return "box";
    case Packaging::kJar:
      return "jar";
    case Packaging::kCan:
      return "can";
    case Packaging::kBottle:
      return "bottle";
    case Packaging::kPouch:
      return "pouch";
    case Packaging::kTray:
      return "tray";
    case Packaging::kLoose:
      return "loose";
  }
  return "box";
}

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Sku,
                                   id,
                                   name,
                                   brand,
                                   product_type,
                                   variant,
                                   category,
                                   zone,
                                   packaging,
                                   size,
                                   width_m,
                                   height_m,
                                   depth_m,
                                   base_color,
                                   label_color,
                                   look_alike_family,
                                   facings,
                                   organic,
                                   bulky)

const Sku* Catalogue::Find(const std::string& id) const {
  for (const Sku& s : skus) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

nlohmann::json CatalogueToJson(const Catalogue& catalogue) {
  nlohmann::json j;
  j["format_version"] = catalogue.format_version;
  j["skus"] = catalogue.skus;
  return j;
}

Result<Catalogue> CatalogueFromJson(const nlohmann::json& j,
                                    std::string_view source) {
  const std::string where(source);
  if (!j.is_object()) return ParseError(where + ": must be a JSON object");
  Catalogue c;
  if (!j.contains("format_version") ||
      j["format_version"] != kCatalogueFormatVersion) {
    return InvalidArgument(where + ": format_version must be " +
                           std::to_string(kCatalogueFormatVersion));
  }
  if (!j.contains("skus") || !j["skus"].is_array()) {
    return ParseError(where + ": 'skus' must be an array");
  }
  std::set<std::string> ids;
  for (size_t i = 0; i < j["skus"].size(); ++i) {
    try {
      c.skus.push_back(j["skus"][i].get<Sku>());
    } catch (const nlohmann::json::exception& e) {
      return ParseError(where + ": skus[" + std::to_string(i) +
                        "]: " + e.what());
    }
    if (!ids.insert(c.skus.back().id).second) {
      return InvalidArgument(where + ": skus[" + std::to_string(i) +
                             "]: duplicate id '" + c.skus.back().id + "'");
    }
  }
  return c;
}

Result<Catalogue> ReadCatalogue(const std::filesystem::path& path) {
  GIST_ASSIGN_OR_RETURN(auto j, ReadJsonFile(path.string()));
  return CatalogueFromJson(j, path.string());
}

}  // namespace gist::scenes
