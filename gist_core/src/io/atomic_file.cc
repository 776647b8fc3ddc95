#include "gist/io/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <system_error>
#include <thread>
#include <vector>

namespace gist::io {
namespace fs = std::filesystem;

namespace {

// The staging folders of live StagedDirectory objects.
std::mutex& ActiveMutex() {
  static std::mutex m;
  return m;
}
std::set<std::string>& Active() {
  static std::set<std::string> s;
  return s;
}

// Staging folders ("DIR.partial-<pid>-<n>") and moved-aside outputs
// ("DIR.old-<pid>-<n>") beside `target` whose process is gone: left by a
// crash or a kill -9. Removed when the next run stages the same folder.
void RemoveStaleSiblings(const fs::path& target) {
  std::error_code ec;
  const fs::path parent =
      target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string base = target.filename().string();
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    for (const std::string_view tag : {".partial-", ".old-"}) {
      const std::string prefix = base + std::string(tag);
      if (!name.starts_with(prefix)) continue;
      const std::string rest = name.substr(prefix.size());
      const size_t dash = rest.find('-');
      if (dash == 0 || dash == std::string::npos) continue;
      const std::string pid_text = rest.substr(0, dash);
      if (pid_text.find_first_not_of("0123456789") != std::string::npos)
        continue;
      const long pid = std::strtol(pid_text.c_str(), nullptr, 10);
      if (pid <= 0 || pid == ::getpid()) continue;
      if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
        stale.push_back(e.path());
    }
  }
  for (const auto& p : stale) fs::remove_all(p, ec);
}

std::string UniqueSuffix() {
  static std::atomic<unsigned> counter{0};
  return std::to_string(::getpid()) + "-" +
         std::to_string(counter.fetch_add(1));
}

}  // namespace

Status WriteFileAtomic(const fs::path& path, std::string_view data) {
  fs::path tmp = path;
  tmp += ".tmp-" + UniqueSuffix();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return IoError(path.string() + ": cannot open for writing");
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      return IoError(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return IoError(path.string() +
                   ": cannot rename into place: " + ec.message());
  }
  return Ok();
}

Status WriteImageAtomic(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(path.extension().string(), image, bytes)) {
      return IoError(path.string() + ": image encoding failed");
    }
  } catch (const cv::Exception& e) {
    return IoError(path.string() + ": image encoding failed: " + e.what());
  }
  return WriteFileAtomic(
      path,
      std::string_view(reinterpret_cast<const char*>(bytes.data()),
                       bytes.size()));
}

void RemoveActiveStagingFolders() {
  std::lock_guard lock(ActiveMutex());
  for (const std::string& p : Active()) {
    // Worker threads may still be writing into the folder: renamed first
    // (atomic), their next open under the old path fails, and the few files
    // opened before the rename are caught by the retries. The new name keeps
    // the "DIR.partial-<pid>-" pattern, so a run killed meanwhile leaves a
    // folder the next run of the same output removes.
    fs::path doomed = p + "-removing";
    std::error_code ec;
    fs::rename(p, doomed, ec);
    if (ec) doomed = p;
    for (int attempt = 0; attempt < 50; ++attempt) {
      ec.clear();
      fs::remove_all(doomed, ec);
      if (!ec && !fs::exists(doomed, ec)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  Active().clear();
}

StagedDirectory::StagedDirectory(fs::path final_path, fs::path staging)
    : final_(std::move(final_path)),
      staging_(std::move(staging)),
      active_(true) {
  std::lock_guard lock(ActiveMutex());
  Active().insert(staging_.string());
}

StagedDirectory::StagedDirectory(StagedDirectory&& other) noexcept
    : final_(std::move(other.final_)),
      staging_(std::move(other.staging_)),
      active_(std::exchange(other.active_, false)) {}

namespace {

// The absolute, normalised form of p (symlinks resolved where they exist).
fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p, ec).lexically_normal();
  if (r.has_filename() == false) r = r.parent_path();
  return r;
}

// a is b or lies inside b.
bool Within(const fs::path& a, const fs::path& b) {
  auto ai = a.begin();
  for (auto bi = b.begin(); bi != b.end(); ++bi, ++ai) {
    if (ai == a.end() || *ai != *bi) return false;
  }
  return true;
}

std::string MarkerKind(const fs::path& dir) {
  std::ifstream in(dir / kOutputMarker);
  std::string line;
  if (!in || !std::getline(in, line)) return {};
  constexpr std::string_view kPrefix = "gist output: ";
  return line.starts_with(kPrefix) ? line.substr(kPrefix.size()) : "";
}

}  // namespace

Status CheckOutputFolder(const fs::path& out, const OutputOptions& options) {
  if (out.empty()) return InvalidArgument("output folder: empty path");
  const fs::path target = Resolved(out);
  const std::string name = out.string();
  for (const fs::path& input : options.inputs) {
    const fs::path in = Resolved(input);
    if (Within(in, target))
      return InvalidArgument(
          name + ": the output " +
          (in == target ? "is the input " : "contains the input ") +
          input.string() +
          "; choose another --out (inputs are never replaced)");
  }
  std::error_code ec;
  if (!fs::exists(target, ec)) return Ok();
  if (!fs::is_directory(target, ec))
    return InvalidArgument(name + ": exists and is not a folder");
  if (target == target.root_path())
    return InvalidArgument(name + ": refusing to write into the root folder");
  if (const char* home = std::getenv("HOME");
      home != nullptr && *home != '\0' && Resolved(home) == target)
    return InvalidArgument(name + ": refusing to replace the home folder");
  if (fs::exists(target / ".git", ec))
    return InvalidArgument(name +
                           ": is a git work tree; refusing to replace it");
  if (fs::is_empty(target, ec) && !ec) return Ok();
  const std::string kind = MarkerKind(target);
  if (kind == options.kind || options.force) return Ok();
  return InvalidArgument(
      name + ": exists and is not " +
      (kind.empty()
           ? std::string("a folder gist wrote")
           : "a " + options.kind + " (gist wrote a " + kind + " there)") +
      "; it would be replaced: choose another --out, remove it, or pass "
      "--force");
}

Status ClaimOutputFolder(const fs::path& out, const OutputOptions& options) {
  GIST_RETURN_IF_ERROR(CheckOutputFolder(out, options));
  std::error_code ec;
  if (!options.force || !fs::is_directory(out, ec) || fs::is_empty(out, ec) ||
      MarkerKind(out) == options.kind)
    return Ok();
  return WriteOutputMarker(out, options.kind);
}

Status WriteOutputMarker(const fs::path& dir, std::string_view kind) {
  return WriteFileAtomic(dir / kOutputMarker,
                         "gist output: " + std::string(kind) + "\n");
}

Result<StagedDirectory> StagedDirectory::Create(const fs::path& final_path,
                                                const OutputOptions& options) {
  fs::path target = final_path;
  if (target.has_filename() == false)
    target = target.parent_path();  // "out/" → "out"
  GIST_RETURN_IF_ERROR(CheckOutputFolder(target, options));
  std::error_code ec;
  fs::path parent = target.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec)
      return IoError(parent.string() +
                     ": cannot create folder: " + ec.message());
  }
  RemoveStaleSiblings(target);
  fs::path staging = target;
  staging += ".partial-" + UniqueSuffix();
  fs::create_directory(staging, ec);
  if (ec)
    return IoError(staging.string() +
                   ": cannot create folder: " + ec.message());
  StagedDirectory stage(target, staging);
  GIST_RETURN_IF_ERROR(WriteOutputMarker(staging, options.kind));
  return stage;
}

StagedDirectory::~StagedDirectory() {
  if (!active_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
  std::lock_guard lock(ActiveMutex());
  Active().erase(staging_.string());
}

Status StagedDirectory::Commit() {
  if (!active_)
    return FailedPrecondition(final_.string() + ": already committed");
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_, ec)) {
    old = final_;
    old += ".old-" + UniqueSuffix();
    fs::rename(final_, old, ec);
    if (ec)
      return IoError(
          final_.string() +
          ": cannot move the previous output aside: " + ec.message());
  }
  fs::rename(staging_, final_, ec);
  if (ec) {
    if (!old.empty()) {
      std::error_code ignored;
      fs::rename(old, final_, ignored);
    }
    return IoError(final_.string() +
                   ": cannot rename into place: " + ec.message());
  }
  active_ = false;
  {
    std::lock_guard lock(ActiveMutex());
    Active().erase(staging_.string());
  }
  if (!old.empty()) fs::remove_all(old, ec);
  return Ok();
}

}  // namespace gist::io
