// scene.json as every reader of a generated store reads it
// (scenes::ReadScene); a scene that parses is written back out.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "gist/scenes/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path =
      gist::fuzz::ScratchDir() / "scene.json";
  gist::fuzz::WriteBytes(path, gist::fuzz::AsText(data, size));
  if (auto scene = gist::scenes::ReadScene(path)) {
    (void)gist::scenes::SceneToText(*scene);
  }
  return 0;
}
