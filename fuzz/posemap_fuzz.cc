// posemap.bin as the localizer reads it (localize::ReadPoseMap). The last 8
// bytes are a checksum of the rest, which random bytes would almost never
// match: the target writes the right one over them, so the fuzzer gets past
// it to the sections (the mismatch itself is one comparison).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_support.h"
#include "gist/localize/pose_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path =
      gist::fuzz::ScratchDir() / "posemap.bin";
  std::string bytes(gist::fuzz::AsText(data, size));
  if (bytes.size() >= 8) {
    uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64, as pose_map_io.cc
    for (size_t i = 0; i < bytes.size() - 8; ++i)
      h = (h ^ static_cast<uint8_t>(bytes[i])) * 0x100000001b3ull;
    std::memcpy(bytes.data() + bytes.size() - 8, &h, 8);
  }
  gist::fuzz::WriteBytes(path, bytes);
  if (auto pm = gist::localize::ReadPoseMap(path)) {
    for (int i = 0; i < pm->size(); ++i) {
      (void)pm->products_of(i);
      (void)pm->embedding(i);
      (void)pm->Text(i);
    }
  }
  return 0;
}
