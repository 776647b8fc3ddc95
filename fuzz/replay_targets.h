// The fuzz targets as gist_fuzz_replay holds them (fuzz/CMakeLists.txt
// generates the table): each <name>_fuzz.cc's LLVMFuzzerTestOneInput,
// renamed GistFuzz_<name> so that all of them link into one binary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace gist::fuzz {

struct ReplayTarget {
  std::string_view name;
  int (*test_one_input)(const uint8_t* data, size_t size);
};

const std::vector<ReplayTarget>& ReplayTargets();

}  // namespace gist::fuzz
