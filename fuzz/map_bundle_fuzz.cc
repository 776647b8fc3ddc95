// A map bundle as `gist route`, `gist search` and `gist serve` read it
// (bundle::ReadMapBundle): map.json, the occupancy map's YAML and PGM
// (map::ReadRosMap) and the zone raster. The input's first byte picks which
// file of the template bundle the rest replaces.
#include <array>
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "gist/bundle/map_bundle.h"

namespace {

constexpr std::array<const char*, 4> kFiles = {
    "map.json", "occupancy.yaml", "occupancy.pgm", "zones_index.png"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path& dir = gist::fuzz::TemplateMap();
  if (size == 0) return 0;
  gist::fuzz::FileSwap swap(dir / kFiles[data[0] % kFiles.size()],
                            gist::fuzz::AsText(data + 1, size - 1));
  if (auto map = gist::bundle::ReadMapBundle(dir)) {
    (void)gist::bundle::ToJson(map->params).dump();
  }
  return 0;
}
