// The capture folder loader end to end: Capture::Open and every frame's
// depth, confidence and RGB (full and reduced). The input's first byte picks
// which file of the template capture the rest replaces (or, with its high
// bit set, which file is removed); the template is restored afterwards.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <system_error>

#include "fuzz_support.h"
#include "gist/capture/capture.h"

namespace {

constexpr std::array<const char*, 9> kFiles = {"odometry.csv",
                                               "camera_matrix.csv",
                                               "imu.csv",
                                               "rgb/000000.jpg",
                                               "depth/000000.png",
                                               "confidence/000000.png",
                                               "rgb/000001.jpg",
                                               "depth/000001.png",
                                               "confidence/000001.png"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  static const fs::path& dir = gist::fuzz::TemplateCapture();
  if (size == 0) return 0;
  const fs::path file = dir / kFiles[(data[0] & 0x7f) % kFiles.size()];
  const bool remove = (data[0] & 0x80) != 0;
  std::optional<gist::fuzz::FileSwap> swap;
  std::string removed;
  if (remove) {
    removed = gist::fuzz::ReadBytes(file);
    std::error_code ec;
    fs::remove(file, ec);
  } else {
    swap.emplace(file, gist::fuzz::AsText(data + 1, size - 1));
  }
  if (auto capture = gist::capture::Capture::Open(dir)) {
    for (int i = 0; i < capture->size(); ++i) {
      (void)capture->LoadDepth(i);
      (void)capture->LoadConfidence(i);
      if (capture->has_rgb()) {
        (void)capture->LoadRgb(i);
        (void)capture->LoadRgb(i, 4);
      }
    }
  }
  if (remove) gist::fuzz::WriteBytes(file, removed);
  return 0;
}
