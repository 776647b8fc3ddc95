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
// Runs that share one cache folder (the jobs of a sweep, `--cache DIR`) take
// the stage's lock around the look-up, the build and the commit: a second run
// needing the same stage waits for the first and then finds it cached, so a
// stage is never built twice at once and never replaced while read.
//
//   StageCache cache(out / "cache");
//   GIST_ASSIGN_OR_RETURN(StageLock lock, cache.Lock("render", key));
//   StageCache::Entry e = cache.Find("render", key);
//   if (!e.hit) { ...render into e.dir...; cache.Commit(e, record); }
#pragma once

#include <filesystem>
#include <functional>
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

// An exclusive flock(2) on root/.<stage>-<hash>.lock, released when destroyed
// (or when the process dies). The lock file itself stays.
class StageLock {
 public:
  StageLock(StageLock&& other) noexcept;
  StageLock& operator=(StageLock&&) = delete;
  StageLock(const StageLock&) = delete;
  ~StageLock();

  // Whether another process held the lock when it was asked for.
  bool waited() const { return waited_; }
  // Releases the lock now (the destructor then does nothing).
  void Release();

 private:
  friend class StageCache;
  StageLock(int fd, bool waited) : fd_(fd), waited_(waited) {}
  int fd_ = -1;
  bool waited_ = false;
};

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

  // Blocks until this process holds the stage's lock. `on_wait` is called
  // once before blocking when another process holds it. Fails when the cache
  // folder or the lock file cannot be created.
  Result<StageLock> Lock(const std::string& stage,
                         const nlohmann::json& key,
                         const std::function<void()>& on_wait = {}) const;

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
