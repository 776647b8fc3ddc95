// A store spec as `gist generate --spec FILE --set KEY=VALUE ...` reads it
// (generators::LoadStoreSpec): the input up to its first NUL byte is the
// spec file, each line after it one --set override.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.h"
#include "gist/generators/store_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path =
      gist::fuzz::ScratchDir() / "spec.json";
  const std::string_view input = gist::fuzz::AsText(data, size);
  const size_t nul = input.find('\0');
  gist::fuzz::WriteBytes(path, input.substr(0, nul));
  std::vector<std::string> overrides;
  if (nul != std::string_view::npos) {
    std::string_view rest = input.substr(nul + 1);
    while (!rest.empty()) {
      const size_t nl = rest.find('\n');
      overrides.emplace_back(rest.substr(0, nl));
      if (nl == std::string_view::npos) break;
      rest.remove_prefix(nl + 1);
    }
  }
  if (auto spec = gist::generators::LoadStoreSpec(path.string(), overrides)) {
    (void)gist::generators::ToJson(*spec).dump();
  }
  return 0;
}
