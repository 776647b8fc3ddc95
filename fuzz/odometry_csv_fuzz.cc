// odometry.csv as Capture::Open reads it: the input replaces the template
// capture's odometry.csv (two frames, 15-column header).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "gist/capture/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path& dir = gist::fuzz::TemplateCapture();
  gist::fuzz::FileSwap swap(dir / "odometry.csv",
                            gist::fuzz::AsText(data, size));
  auto capture = gist::capture::Capture::Open(dir);
  if (capture) {
    // A capture that opens has usable frames: poses and intrinsics.
    for (const auto& f : capture->frames()) {
      (void)f.world_T_camera.translation().norm();
      if (f.rgb_intrinsics) (void)f.rgb_intrinsics->K();
    }
  }
  return 0;
}
