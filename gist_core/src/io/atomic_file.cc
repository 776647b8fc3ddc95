#include "gist/io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <system_error>
#include <vector>

namespace gist::io {
namespace fs = std::filesystem;

namespace {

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

StagedDirectory::StagedDirectory(fs::path final_path, fs::path staging)
    : final_(std::move(final_path)),
      staging_(std::move(staging)),
      active_(true) {}

StagedDirectory::StagedDirectory(StagedDirectory&& other) noexcept
    : final_(std::move(other.final_)),
      staging_(std::move(other.staging_)),
      active_(std::exchange(other.active_, false)) {}

Result<StagedDirectory> StagedDirectory::Create(const fs::path& final_path) {
  fs::path target = final_path;
  if (target.has_filename() == false)
    target = target.parent_path();  // "out/" → "out"
  if (target.empty()) return InvalidArgument("output folder: empty path");
  std::error_code ec;
  fs::path parent = target.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec)
      return IoError(parent.string() +
                     ": cannot create folder: " + ec.message());
  }
  if (fs::exists(target, ec) && !fs::is_directory(target, ec)) {
    return InvalidArgument(target.string() + ": exists and is not a folder");
  }
  fs::path staging = target;
  staging += ".partial-" + UniqueSuffix();
  fs::create_directory(staging, ec);
  if (ec)
    return IoError(staging.string() +
                   ": cannot create folder: " + ec.message());
  return StagedDirectory(target, staging);
}

StagedDirectory::~StagedDirectory() {
  if (!active_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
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
  if (!old.empty()) fs::remove_all(old, ec);
  return Ok();
}

}  // namespace gist::io
