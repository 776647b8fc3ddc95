#include "bench/stage_cache.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <system_error>
#include <utility>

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

StageLock::StageLock(StageLock&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), waited_(other.waited_) {}

StageLock::~StageLock() { Release(); }

void StageLock::Release() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
  fd_ = -1;
}

StageCache::StageCache(fs::path root) : root_(std::move(root)) {}

Result<StageLock> StageCache::Lock(const std::string& stage,
                                   const nlohmann::json& key,
                                   const std::function<void()>& on_wait) const {
  std::error_code ec;
  fs::create_directories(root_, ec);
  if (ec)
    return IoError(root_.string() + ": cannot create folder: " + ec.message());
  // Hidden, so that a listing of the stage folders (render-*) shows none.
  const fs::path path =
      root_ / StrFormat(".%s-%s.lock", stage.c_str(), StageHash(key).c_str());
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    return IoError(path.string() +
                   ": cannot open the lock file: " + std::strerror(errno));
  bool waited = false;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) {
      const int err = errno;
      ::close(fd);
      return IoError(path.string() + ": cannot lock: " + std::strerror(err));
    }
    waited = true;
    if (on_wait) on_wait();
    int rc;
    while ((rc = ::flock(fd, LOCK_EX)) != 0 && errno == EINTR) {
    }
    if (rc != 0) {
      const int err = errno;
      ::close(fd);
      return IoError(path.string() + ": cannot lock: " + std::strerror(err));
    }
  }
  return StageLock(fd, waited);
}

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
