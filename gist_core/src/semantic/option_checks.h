// Range checks shared by the semantic option structs' Validate():
// "crops.padding = 2: must be in [0, 1]". Private to gist_core/src/semantic.
#pragma once

#include <sstream>
#include <string>
#include <string_view>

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
  if (v >= lo && v <= hi) return Ok();
  std::ostringstream msg;
  msg << Field(prefix, name) << " = " << v << ": must be in [" << lo << ", "
      << hi << "]";
  return InvalidArgument(msg.str());
}

}  // namespace gist::semantic::internal
