#include "bench/stage_cache.h"

#include <cstdint>
#include <system_error>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"

namespace gist::harness::bench {

namespace fs = std::filesystem;

std::string HashHex(std::string_view bytes) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a offset basis
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;  // FNV prime
  }
  return StrFormat("%016llx", static_cast<unsigned long long>(h));
}

std::string StageHash(const nlohmann::json& key) { return HashHex(key.dump()); }

StageCache::StageCache(fs::path root) : root_(std::move(root)) {}

StageCache::Entry StageCache::Find(const std::string& stage,
                                   const nlohmann::json& key) const {
  Entry e;
  e.stage = stage;
  e.hash = StageHash(key);
  e.dir = root_ / (stage + "-" + e.hash);
  std::error_code ec;
  const fs::path marker = e.dir / kStageMarker;
  if (!fs::is_regular_file(marker, ec)) return e;
  auto doc = ReadJsonFile(marker.string());
  if (!doc || !doc->is_object() || doc->value("hash", "") != e.hash) return e;
  e.hit = true;
  e.record = doc->value("record", nlohmann::json::object());
  return e;
}

Status StageCache::Commit(Entry& entry,
                          const nlohmann::json& key,
                          const nlohmann::json& record) const {
  nlohmann::json doc = {{"format_version", 1},
                        {"stage", entry.stage},
                        {"hash", entry.hash},
                        {"key", key},
                        {"record", record}};
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(entry.dir / kStageMarker, doc.dump(1) + "\n"));
  entry.hit = true;
  entry.record = record;
  return Ok();
}

}  // namespace gist::harness::bench
