// Range checks shared by the semantic option structs' Validate() and
// *FromJson(): "crops.padding = 2: must be in [0, 1]"; the median; and the
// stages' wall clock. Private to gist_core/src/semantic.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/json_reader.h"
#include "gist/common/option_checks.h"
#include "gist/common/status.h"

namespace gist::semantic::internal {

// "prefix.name", or "name" when there is no prefix.
inline std::string Field(std::string_view prefix, std::string_view name) {
  if (prefix.empty()) return std::string(name);
  return std::string(prefix) + "." + std::string(name);
}

// Ok when lo <= v <= hi; integers print as integers.
inline Status InRange(std::string_view prefix,
                      std::string_view name,
                      double v,
                      double lo,
                      double hi) {
  return CheckOptionRange(prefix, name, v, lo, hi, /*open_lo=*/false);
}

// Reads an integer key wide and range-checks it before narrowing.
inline void OptionalInt(
    JsonReader& r, std::string_view key, int& out, int lo, int hi) {
  int64_t v = out;
  r.Optional(key, v);
  r.CheckRange(key, static_cast<double>(v), lo, hi);
  if (r.ok()) out = static_cast<int>(v);
}

// Median of a non-empty list (the mean of the two middle values for an even
// count).
inline double Median(std::vector<double> v) {
  GIST_CHECK(!v.empty(), "median of nothing");
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  }
  return m;
}

// Seconds of wall clock since `start`, for the stage timings.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace gist::semantic::internal
