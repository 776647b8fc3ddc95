// printf-style formatting into a std::string (GCC 12 has no <format>), and
// the small text helpers the CSV readers share.
//
//   StrFormat("%s.nodes[%zu]: %.3f m", source.c_str(), i, length_m);
//   SplitFields("1, 2.5 ,x") → {"1", "2.5", "x"}
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace gist {

[[gnu::format(printf, 1, 2)]] std::string StrFormat(const char* format, ...);

// `s` without leading and trailing spaces, tabs, CR and LF.
std::string_view Trim(std::string_view s);

// The comma-separated fields of one CSV line, each trimmed (no quoting: the
// CSVs gist reads carry numbers and plain names).
std::vector<std::string_view> SplitFields(std::string_view line);

}  // namespace gist
