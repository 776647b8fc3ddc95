// Strict reading of JSON objects into plain structs: every key is checked for
// type and range, and a key the struct does not know is an error naming it.
//
//   JsonReader r(json, "store");          // "store" prefixes every message
//   r.Optional("width_m", opts.width_m);   // keeps the default when absent
//   r.Required("name", opts.name);
//   GIST_RETURN_IF_ERROR(r.Finish());      // "store.widht_m: unknown key"
//
// The first problem found is the one reported; later calls are no-ops.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "gist/common/status.h"

namespace gist {

// Parses text as JSON; the error names `source` (a file path, or "--set").
// A key repeated within one object is an error (nlohmann would keep the last).
Result<nlohmann::json> ParseJson(std::string_view text,
                                 std::string_view source);

// The size cap of ReadJsonFile: far above any file gist writes (a warehouse's
// map.json is a few MB), far below what would exhaust memory when parsed.
inline constexpr uint64_t kMaxJsonFileBytes = uint64_t{64} << 20;

// Reads and parses a JSON file of at most `max_bytes`; errors name the path
// (missing, a folder, too large, malformed, a repeated key).
Result<nlohmann::json> ReadJsonFile(const std::string& path,
                                    uint64_t max_bytes = kMaxJsonFileBytes);

class JsonReader {
 public:
  // `json` must outlive the reader. `path` is the dotted location of `json`
  // in its document ("" for the root) and prefixes every error message.
  JsonReader(const nlohmann::json& json, std::string path);

  // Reads `key` into `out` when present; absent keys leave `out` unchanged.
  template <typename T>
  void Optional(std::string_view key, T& out);
  // As Optional, but an absent key is an error.
  template <typename T>
  void Required(std::string_view key, T& out);

  // The object under `key` (an empty object when absent), for nested structs.
  // Its unknown keys are reported by the child's own Finish().
  const nlohmann::json& Object(std::string_view key);

  // Records a range or consistency problem with the field `key`.
  void Fail(std::string_view key, std::string_view what);
  // Fails unless lo <= value <= hi; "store.width_m = -1: must be in [1, 500]".
  void CheckRange(std::string_view key, double value, double lo, double hi);

  std::string FieldPath(std::string_view key) const;
  bool ok() const { return !error_.has_value(); }

  // Reports the first problem, or the first unknown key.
  Status Finish();

 private:
  template <typename T>
  void Read(const nlohmann::json& value, std::string_view key, T& out);

  const nlohmann::json& json_;
  std::string path_;
  std::set<std::string, std::less<>> seen_;
  std::optional<Error> error_;
};

// ---------------------------------------------------------------------------

template <typename T>
void JsonReader::Optional(std::string_view key, T& out) {
  if (error_ || !json_.is_object()) return;
  seen_.emplace(key);
  auto it = json_.find(key);
  if (it == json_.end()) return;
  Read(*it, key, out);
}

template <typename T>
void JsonReader::Required(std::string_view key, T& out) {
  if (error_ || !json_.is_object()) return;
  seen_.emplace(key);
  auto it = json_.find(key);
  if (it == json_.end()) {
    Fail(key, "required key is missing");
    return;
  }
  Read(*it, key, out);
}

template <typename T>
void JsonReader::Read(const nlohmann::json& value,
                      std::string_view key,
                      T& out) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!value.is_boolean()) return Fail(key, "must be true or false");
    out = value.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!value.is_number_integer()) return Fail(key, "must be an integer");
    // Range-checked before the conversion, which would wrap (4294967299 → 3).
    using Limits = std::numeric_limits<T>;
    if (value.is_number_unsigned()) {
      const uint64_t v = value.get<uint64_t>();
      if (v > static_cast<uint64_t>(Limits::max())) {
        return Fail(key,
                    "= " + std::to_string(v) + ": too large for an integer " +
                        "here (at most " + std::to_string(Limits::max()) + ")");
      }
      out = static_cast<T>(v);
    } else {
      const int64_t v = value.get<int64_t>();
      if constexpr (std::is_unsigned_v<T>) {
        if (v < 0) {
          return Fail(key, "= " + std::to_string(v) + ": must not be negative");
        }
      } else {
        if (v < static_cast<int64_t>(Limits::min()) ||
            v > static_cast<int64_t>(Limits::max())) {
          return Fail(key,
                      "= " + std::to_string(v) + ": out of range for an " +
                          "integer here");
        }
      }
      out = static_cast<T>(v);
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!value.is_number()) return Fail(key, "must be a number");
    out = value.get<T>();
    if (!std::isfinite(out)) return Fail(key, "must be finite");
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!value.is_string()) return Fail(key, "must be a string");
    out = value.get<std::string>();
  } else {
    try {
      out = value.get<T>();
    } catch (const nlohmann::json::exception& e) {
      Fail(key, std::string("has the wrong type (") + e.what() + ")");
    }
  }
}

}  // namespace gist
