// camera_matrix.csv as Capture::Open reads it: the input replaces the
// template capture's camera_matrix.csv, and its odometry.csv is the 9-column
// one (no per-frame intrinsics), so K comes from this file alone. The
// depth intrinsics are K scaled to the depth size.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "gist/capture/capture.h"

namespace {

// The template's odometry.csv without the per-frame fx, fy, cx, cy columns.
std::string NineColumnOdometry() {
  return "timestamp, frame, x, y, z, qx, qy, qz, qw\n"
         "0, 000000, 0.3, 0, -0.8, 0, 0, 0, 1\n"
         "0.1, 000001, 0.5, 0, -0.8, 0, 0, 0, 1\n";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path& dir =
      []() -> const std::filesystem::path& {
    const std::filesystem::path& d = gist::fuzz::TemplateCapture();
    static gist::fuzz::FileSwap odometry(d / "odometry.csv",
                                         NineColumnOdometry());
    return d;
  }();
  gist::fuzz::FileSwap swap(dir / "camera_matrix.csv",
                            gist::fuzz::AsText(data, size));
  auto capture = gist::capture::Capture::Open(dir);
  if (capture) {
    (void)capture->rgb_intrinsics().K();
    (void)capture->depth_intrinsics().K();
    (void)capture->LoadDepth(0);
  }
  return 0;
}
