// The stage cache of `gist bench`: each stage's output lives in
// DIR/cache/<stage>-<hash>/, keyed by a hash of everything that determines
// it (its parameters and the upstream stage's hash), so a rerun after
// changing a mapping parameter finds the store and the capture cached and
// rebuilds only the map.
//
// A folder counts as cached only when its marker (bench_stage.json, written
// last, atomically) is there and names the same hash. The stage's own output
// is written through a staging folder and renamed into place by the library
// (io::StagedDirectory), so a crash leaves either nothing, or a complete
// folder without a marker, which the next run rebuilds.
//
//   StageCache cache(out / "cache");
//   StageCache::Entry e = cache.Find("render", key);
//   if (!e.hit) { ...render into e.dir...; cache.Commit(e, record); }
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "gist/common/status.h"

namespace gist::harness::bench {

// 64-bit FNV-1a of `bytes` as 16 lowercase hex digits.
std::string HashHex(std::string_view bytes);

// Hash of a stage key: FNV-1a of key.dump(). nlohmann::json objects keep
// their keys sorted, so equal configurations hash equal whatever the order
// they were written in.
std::string StageHash(const nlohmann::json& key);

class StageCache {
 public:
  // `root` is DIR/cache; it is created on the first Commit().
  explicit StageCache(std::filesystem::path root);

  struct Entry {
    std::string stage;          // "render"
    std::string hash;           // 16 hex digits
    std::filesystem::path dir;  // root/<stage>-<hash>
    bool hit = false;           // complete output with a matching marker
    // What Commit() recorded (timings, summaries) when `hit`; else empty.
    nlohmann::json record;
  };

  // Looks the stage up; never fails (an unreadable marker is a miss).
  Entry Find(const std::string& stage, const nlohmann::json& key) const;

  // Writes the marker into entry.dir (which the stage has filled): the key
  // and `record`. Marks `entry` as a hit.
  Status Commit(Entry& entry,
                const nlohmann::json& key,
                const nlohmann::json& record) const;

  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

// Name of the marker file inside a stage folder.
inline constexpr const char* kStageMarker = "bench_stage.json";

}  // namespace gist::harness::bench
