// Outputs appear whole or not at all.
//
// A file is written to a temporary sibling and renamed into place, so a crash
// never leaves a truncated file under the final name. A whole output folder is
// built in a staging sibling ("DIR.partial-<pid>") and renamed into place by
// Commit(); if the staging object is destroyed without Commit() (an error, an
// exception), the staging folder is removed and any earlier DIR is untouched.
//
//   GIST_ASSIGN_OR_RETURN(auto stage, StagedDirectory::Create(out_dir));
//   GIST_RETURN_IF_ERROR(WriteFileAtomic(stage.path() / "scene.json", text));
//   GIST_RETURN_IF_ERROR(stage.Commit());
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string_view>

#include "gist/common/status.h"

namespace gist::io {

// Writes `data` to `path` via a temporary file in the same folder and rename().
Status WriteFileAtomic(const std::filesystem::path& path,
                       std::string_view data);

// Encodes `image` by the extension of `path` (.png, .jpg, .pgm) and writes it
// atomically.
Status WriteImageAtomic(const std::filesystem::path& path,
                        const cv::Mat& image);

class StagedDirectory {
 public:
  // Creates the staging folder beside `final_path`. Fails when the parent
  // cannot be created or written, naming the folder.
  static Result<StagedDirectory> Create(
      const std::filesystem::path& final_path);

  StagedDirectory(StagedDirectory&& other) noexcept;
  StagedDirectory& operator=(StagedDirectory&&) = delete;
  StagedDirectory(const StagedDirectory&) = delete;
  ~StagedDirectory();

  // Where to write the folder's contents until Commit().
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }

  // Replaces `final_path` (if it exists) with the staged folder.
  Status Commit();

 private:
  StagedDirectory(std::filesystem::path final_path,
                  std::filesystem::path staging);
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool active_ = false;
};

}  // namespace gist::io
