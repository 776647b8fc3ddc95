// printf-style formatting into a std::string (GCC 12 has no <format>).
//
//   StrFormat("%s.nodes[%zu]: %.3f m", source.c_str(), i, length_m);
#pragma once

#include <string>

namespace gist {

[[gnu::format(printf, 1, 2)]] std::string StrFormat(const char* format, ...);

}  // namespace gist
