// The product catalogue of a generated store: every SKU with the fields a
// shopper, a labeller and a renderer care about. Ground truth: gist_core
// never reads it.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"

namespace gist::scenes {

inline constexpr int kCatalogueFormatVersion = 1;

enum class Packaging { kBag, kBox, kJar, kCan, kBottle, kPouch, kTray, kLoose };

// 8-bit sRGB colour, written as [r, g, b] in JSON.
using Rgb = std::array<uint8_t, 3>;

struct Sku {
  std::string id;            // "sku-000123", unique in the catalogue
  std::string name;          // shelf name without size: "Laxmi Chana Dal"
  std::string brand;         // "Laxmi"; "" for loose produce
  std::string product_type;  // "Chana Dal"
  std::string variant;       // "", "Organic", "Spicy", ...
  std::string category;      // catalogue category id: "lentils"
  std::string zone;          // ground-truth zone id: "lentils_beans_pulses"
  Packaging packaging = Packaging::kBox;
  std::string size;       // as printed: "2 lb", "500 g", "1 L"
  double width_m = 0.1;   // one facing, along the shelf
  double height_m = 0.2;  // vertical
  double depth_m = 0.1;   // into the shelf
  Rgb base_color{200, 200, 200};
  Rgb label_color{40, 40, 40};
  // Products sharing packaging and base colour across categories
  // ("white-bag": sugar, salt, flour); "" when not part of a family.
  std::string look_alike_family;
  int facings = 1;  // shelf facings, long-tailed over the catalogue
  bool organic = false;
  bool bulky = false;  // heavy bags and tins: stocked on the lower levels
};

struct Catalogue {
  int format_version = kCatalogueFormatVersion;
  std::vector<Sku> skus;

  // The SKU with this id, or nullptr.
  const Sku* Find(const std::string& id) const;
};

std::string_view PackagingName(Packaging p);

void to_json(nlohmann::json& j, const Sku& s);
void from_json(const nlohmann::json& j, Sku& s);

nlohmann::json CatalogueToJson(const Catalogue& catalogue);
// Errors name `source` and the offending SKU.
Result<Catalogue> CatalogueFromJson(const nlohmann::json& j,
                                    std::string_view source);
Result<Catalogue> ReadCatalogue(const std::filesystem::path& path);

}  // namespace gist::scenes
