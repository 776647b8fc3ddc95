#include "cli_flags.h"

#include <charconv>
#include <string>
#include <system_error>

namespace gist::harness {

CLI::Validator IntegerIn(int64_t lo, int64_t hi) {
  const std::string range =
      "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        int64_t v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (text.empty() || ec != std::errc() || ptr != end || v < lo ||
            v > hi) {
          return "'" + text + "' must be an integer in " + range;
        }
        return {};
      },
      "INT in " + range);
}

CLI::Validator SeedValue() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        uint64_t v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        if (text.empty() || ec != std::errc() || ptr != end) {
          return "'" + text +
                 "' must be a whole number in [0, 18446744073709551615]";
        }
        return {};
      },
      "UINT64");
}

CLI::Validator NonEmptyPath() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return text.empty() ? "must not be empty" : std::string();
      },
      "PATH");
}

}  // namespace gist::harness
