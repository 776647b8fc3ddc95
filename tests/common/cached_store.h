// Generated stores shared by the tests (and benchmarks) of one process: each
// (preset, seed) is generated once, on first use, and kept.
//
//   const generators::GeneratedStore& store =
//   test_support::CachedStore("ci-small");
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "gist/generators/store_generator.h"

namespace gist::test_support {

// GIST_CHECKs that the preset loads and generates (a test fixture, not input).
inline const generators::GeneratedStore& CachedStore(const std::string& preset,
                                                     uint64_t seed = 1) {
  static std::mutex mu;
  static std::map<std::pair<std::string, uint64_t>,
                  std::unique_ptr<generators::GeneratedStore>>
      cache;
  std::lock_guard lock(mu);
  auto& slot = cache[{preset, seed}];
  if (!slot) {
    auto spec = generators::LoadStoreSpec(preset);
    GIST_CHECK(spec.has_value(), spec.has_value() ? "" : spec.error().message);
    auto store = generators::GenerateStore(*spec, seed);
    GIST_CHECK(store.has_value(),
               store.has_value() ? "" : store.error().message);
    slot = std::make_unique<generators::GeneratedStore>(*std::move(store));
  }
  return *slot;
}

}  // namespace gist::test_support
