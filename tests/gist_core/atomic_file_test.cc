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
    auto stage = StagedDirectory::Create(out);
    ASSERT_TRUE(stage.has_value());
    ASSERT_TRUE(WriteFileAtomic(stage->path() / "x.txt", "x").has_value());
    EXPECT_FALSE(fs::exists(out));
    ASSERT_TRUE(stage->Commit().has_value());
  }
  EXPECT_EQ(Read(out / "x.txt"), "x");
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(StagedDirectory, AbandonedStageLeavesNothingAndKeepsPreviousOutput) {
  const fs::path dir = TempDir("abandon");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  ASSERT_TRUE(WriteFileAtomic(out / "old.txt", "old").has_value());
  {
    auto stage = StagedDirectory::Create(out);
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
  ASSERT_TRUE(WriteFileAtomic(out / "old.txt", "old").has_value());
  auto stage = StagedDirectory::Create(out);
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
  auto stage = StagedDirectory::Create(dir / "f");
  ASSERT_FALSE(stage.has_value());
  EXPECT_NE(stage.error().message.find("not a folder"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::io
