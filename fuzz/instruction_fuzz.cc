// The rubric judge's instruction parser (metrics::ParseInstruction) with the
// shipped judge config (its own vocabulary): the input up to its first NUL byte
// is the instruction text, the rest (if any) the target product's name.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_support.h"
#include "gist/metrics/instruction_judge.h"

namespace {

struct Shipped {
  gist::metrics::JudgeConfig config;
};

const Shipped& Load() {
  static const Shipped* shipped = [] {
    auto config = gist::metrics::JudgeConfig::Load(
        gist::metrics::JudgeConfig::DefaultPath());
    if (!config) {
      std::fprintf(stderr, "cannot load the judge config\n");
      std::abort();
    }
    return new Shipped{std::move(*config)};
  }();
  return *shipped;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const Shipped& s = Load();
  const std::string_view input = gist::fuzz::AsText(data, size);
  const size_t nul = input.find('\0');
  const std::string text(input.substr(0, nul));
  const std::string target = nul == std::string_view::npos
                                 ? std::string("Swad Basmati Rice")
                                 : std::string(input.substr(nul + 1));
  const gist::metrics::ParsedInstruction ir =
      gist::metrics::ParseInstruction(text, s.config, target);
  (void)ir.steps.size();
  return 0;
}
