#include "gist/io/atomic_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace gist::io {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() /
               ("gist_atomic_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(WriteFileAtomic, WritesAndReplacesWithoutLeavingTemporaries) {
  const fs::path dir = TempDir("file");
  ASSERT_TRUE(WriteFileAtomic(dir / "a.txt", "one").has_value());
  ASSERT_TRUE(WriteFileAtomic(dir / "a.txt", "two").has_value());
  EXPECT_EQ(Read(dir / "a.txt"), "two");
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(WriteFileAtomic, UnwritableFolderIsAnIoErrorNamingThePath) {
  auto s = WriteFileAtomic("/nonexistent-folder/x.txt", "x");
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("/nonexistent-folder/x.txt"),
            std::string::npos);
}

TEST(StagedDirectory, AppearsOnlyOnCommit) {
  const fs::path dir = TempDir("stage");
  const fs::path out = dir / "out";
  {
    auto stage = StagedDirectory::Create(out, {.kind = "test"});
    ASSERT_TRUE(stage.has_value());
    ASSERT_TRUE(WriteFileAtomic(stage->path() / "x.txt", "x").has_value());
    EXPECT_FALSE(fs::exists(out));
    ASSERT_TRUE(stage->Commit().has_value());
  }
  EXPECT_EQ(Read(out / "x.txt"), "x");
  EXPECT_EQ(Read(out / kOutputMarker), "gist output: test\n");
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(StagedDirectory, AbandonedStageLeavesNothingAndKeepsPreviousOutput) {
  const fs::path dir = TempDir("abandon");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  ASSERT_TRUE(WriteOutputMarker(out, "test").has_value());
  ASSERT_TRUE(WriteFileAtomic(out / "old.txt", "old").has_value());
  {
    auto stage = StagedDirectory::Create(out, {.kind = "test"});
    ASSERT_TRUE(stage.has_value());
    ASSERT_TRUE(WriteFileAtomic(stage->path() / "new.txt", "new").has_value());
    // Destroyed without Commit(), as when a later write fails.
  }
  EXPECT_EQ(Read(out / "old.txt"), "old");
  EXPECT_FALSE(fs::exists(out / "new.txt"));
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(StagedDirectory, CommitReplacesPreviousOutput) {
  const fs::path dir = TempDir("replace");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  ASSERT_TRUE(WriteOutputMarker(out, "test").has_value());
  ASSERT_TRUE(WriteFileAtomic(out / "old.txt", "old").has_value());
  auto stage = StagedDirectory::Create(out, {.kind = "test"});
  ASSERT_TRUE(stage.has_value());
  ASSERT_TRUE(WriteFileAtomic(stage->path() / "new.txt", "new").has_value());
  ASSERT_TRUE(stage->Commit().has_value());
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  EXPECT_TRUE(fs::exists(out / "new.txt"));
  fs::remove_all(dir);
}

TEST(StagedDirectory, TargetThatIsAFileIsRejected) {
  const fs::path dir = TempDir("isfile");
  ASSERT_TRUE(WriteFileAtomic(dir / "f", "x").has_value());
  auto stage = StagedDirectory::Create(dir / "f", {.kind = "test"});
  ASSERT_FALSE(stage.has_value());
  EXPECT_NE(stage.error().message.find("not a folder"), std::string::npos);
  fs::remove_all(dir);
}

// A folder gist did not write, or wrote as another kind, is never replaced
// without --force; an input, a folder holding one, the root, the home folder
// and a git work tree never.
TEST(CheckOutputFolder, RefusesWhatTheCommandDidNotCreate) {
  const fs::path dir = TempDir("claim");
  auto refused =
      [](const fs::path& out, const OutputOptions& o, std::string_view why) {
        auto s = CheckOutputFolder(out, o);
        ASSERT_FALSE(s.has_value()) << out;
        EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
        EXPECT_NE(s.error().message.find(why), std::string::npos)
            << s.error().message;
        EXPECT_NE(s.error().message.find(out.string()), std::string::npos)
            << s.error().message;
      };
  // Absent and empty folders are fine.
  EXPECT_TRUE(CheckOutputFolder(dir / "new", {.kind = "map"}).has_value());
  fs::create_directories(dir / "empty");
  EXPECT_TRUE(CheckOutputFolder(dir / "empty", {.kind = "map"}).has_value());

  // A user's folder: refused, and untouched even by a staged write.
  fs::create_directories(dir / "mine");
  ASSERT_TRUE(WriteFileAtomic(dir / "mine" / "keep.txt", "k").has_value());
  refused(dir / "mine", {.kind = "store"}, "--force");
  EXPECT_FALSE(
      StagedDirectory::Create(dir / "mine", {.kind = "store"}).has_value());
  EXPECT_EQ(Read(dir / "mine" / "keep.txt"), "k");
  // --force: claimed (marked), then replaced by the staged write.
  ASSERT_TRUE(ClaimOutputFolder(dir / "mine", {.kind = "store", .force = true})
                  .has_value());
  {
    auto stage = StagedDirectory::Create(dir / "mine", {.kind = "store"});
    ASSERT_TRUE(stage.has_value()) << stage.error().message;
    ASSERT_TRUE(stage->Commit().has_value());
  }
  EXPECT_FALSE(fs::exists(dir / "mine" / "keep.txt"));

  // Another kind of gist output: refused, naming both kinds.
  refused(dir / "mine", {.kind = "map"}, "gist wrote a store there");
  EXPECT_TRUE(CheckOutputFolder(dir / "mine", {.kind = "store"}).has_value());

  // Inputs: the same folder, through another spelling, or inside the output.
  fs::create_directories(dir / "cap" / "depth");
  refused(
      dir / "cap", {.kind = "map", .inputs = {dir / "cap"}}, "is the input");
  refused(dir / "cap" / ".." / "cap",
          {.kind = "map", .inputs = {dir / "cap"}, .force = true},
          "is the input");
  refused(dir,
          {.kind = "map", .inputs = {dir / "cap"}, .force = true},
          "contains the input");
  EXPECT_TRUE(CheckOutputFolder(dir / "cap" / "map",
                                {.kind = "map", .inputs = {dir / "cap"}})
                  .has_value());

  // Never, even with --force.
  refused("/", {.kind = "store", .force = true}, "root");
  fs::create_directories(dir / "repo" / ".git");
  refused(dir / "repo", {.kind = "store", .force = true}, "git work tree");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::io
