// Outputs appear whole or not at all.
//
// A file is written to a temporary sibling and renamed into place, so a crash
// never leaves a truncated file under the final name. A whole output folder is
// built in a staging sibling ("DIR.partial-<pid>") and renamed into place by
// Commit(); if the staging object is destroyed without Commit() (an error, an
// exception), the staging folder is removed and any earlier DIR is untouched.
//
//   GIST_ASSIGN_OR_RETURN(auto stage,
//                         StagedDirectory::Create(out_dir, {.kind = "store"}));
//   GIST_RETURN_IF_ERROR(WriteFileAtomic(stage.path() / "scene.json", text));
//   GIST_RETURN_IF_ERROR(stage.Commit());
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"

namespace gist::io {

// Writes `data` to `path` via a temporary file in the same folder and rename().
Status WriteFileAtomic(const std::filesystem::path& path,
                       std::string_view data);

// Encodes `image` by the extension of `path` (.png, .jpg, .pgm) and writes it
// atomically.
Status WriteImageAtomic(const std::filesystem::path& path,
                        const cv::Mat& image);

// What an output folder holds and what it must never replace. Every folder
// gist writes carries a marker file, kOutputMarker, naming its kind; a later
// run may replace it only with the same kind.
struct OutputOptions {
  // "store", "capture", "map", ...: recorded in the marker.
  std::string kind;
  // Folders the command reads: the output may be none of them and may
  // contain none of them.
  std::vector<std::filesystem::path> inputs;
  // Replace an existing non-empty folder that is not an output of this kind
  // (never `/`, the home folder, a git work tree or an input).
  bool force = false;
};
inline constexpr std::string_view kOutputMarker = ".gist-output";

// Whether `out` may be (re)written as `options.kind`: it does not exist, is
// an empty folder, or holds kOutputMarker of the same kind (or
// options.force). Always refused: a path that exists and is not a folder,
// `/`, $HOME, a folder holding `.git`, an input, a folder containing an
// input. InvalidArgument naming `out` and what to do. Commands call it
// before their work starts; StagedDirectory::Create calls it again.
Status CheckOutputFolder(const std::filesystem::path& out,
                         const OutputOptions& options);
// What a command calls before its work: CheckOutputFolder, and with
// options.force on an existing non-empty folder of another kind, marks it as
// `kind` so that the staged write replaces it at the end (the user's
// consent, given with --force).
Status ClaimOutputFolder(const std::filesystem::path& out,
                         const OutputOptions& options);
// Writes kOutputMarker of `kind` into `dir`.
Status WriteOutputMarker(const std::filesystem::path& dir,
                         std::string_view kind);

// Removes the staging folders of this process's StagedDirectory objects
// not yet committed or destroyed: what an interrupt handler calls before the
// process exits (thread-safe; not async-signal-safe: call it from a thread
// that waits for the signal, as harness::RemoveStagingOnInterrupt does).
void RemoveActiveStagingFolders();

class StagedDirectory {
 public:
  // Creates the staging folder beside `final_path` after CheckOutputFolder,
  // with the marker of `options.kind` inside. Fails when the parent cannot
  // be created or written, naming the folder.
  static Result<StagedDirectory> Create(const std::filesystem::path& final_path,
                                        const OutputOptions& options);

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
