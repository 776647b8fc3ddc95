#include "gist/io/bounded_read.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

namespace gist::io {
namespace {

namespace fs = std::filesystem;

class BoundedReadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gist_bounded_read_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  fs::path dir_;
};

TEST_F(BoundedReadTest, ReadsAFileWithinItsCap) {
  const fs::path p = Write("a.txt", "hello");
  auto text = ReadFileBounded(p, 5, "a greeting");
  ASSERT_TRUE(text.has_value()) << text.error().message;
  EXPECT_EQ(*text, "hello");
}

TEST_F(BoundedReadTest, RefusesALargerFileBeforeReadingIt) {
  const fs::path p = dir_ / "huge.json";
  // Sparse: 3 GB to every reader, no disk.
  ASSERT_EQ(::truncate(Write("huge.json", "").c_str(), off_t{3} << 30), 0);
  auto text = ReadFileBounded(p, 1 << 20, "a JSON file");
  ASSERT_FALSE(text.has_value());
  EXPECT_EQ(text.error().message,
            p.string() +
                ": 3221225472 bytes is too large for a JSON file (the limit "
                "is 1048576 bytes)");
}

TEST_F(BoundedReadTest, NamesWhyAPathIsNotAFile) {
  EXPECT_EQ(CheckRegularFile(dir_).error().message,
            dir_.string() + ": is a folder, not a file");
  EXPECT_EQ(CheckRegularFile(dir_ / "none").error().message,
            (dir_ / "none").string() + ": no such file");
  fs::create_symlink(dir_ / "loop", dir_ / "loop");
  EXPECT_NE(
      CheckRegularFile(dir_ / "loop").error().message.find("symlink loop"),
      std::string::npos);
  EXPECT_NE(CheckFolder(dir_ / "loop", "capture folder")
                .error()
                .message.find("symlink loop"),
            std::string::npos);
  const fs::path f = Write("f", "x");
  EXPECT_EQ(CheckFolder(f, "capture folder").error().message,
            f.string() + ": is a file, not a capture folder");
  EXPECT_EQ(CheckFolder(dir_ / "none", "map bundle folder").error().message,
            (dir_ / "none").string() + ": map bundle folder does not exist");
  EXPECT_TRUE(CheckFolder(dir_, "capture folder").has_value());
}

TEST_F(BoundedReadTest, ReadsImageSizesFromHeadersOnly) {
  const cv::Mat image(30, 40, CV_8UC1, cv::Scalar(9));
  for (const char* ext : {".png", ".jpg", ".pgm"}) {
    const fs::path p = dir_ / (std::string("i") + ext);
    ASSERT_TRUE(cv::imwrite(p.string(), image));
    const std::optional<ImageHeader> h = ReadImageHeader(p);
    ASSERT_TRUE(h.has_value()) << ext;
    EXPECT_EQ(h->width, 40) << ext;
    EXPECT_EQ(h->height, 30) << ext;
  }
  // A PGM header with comments, and one claiming 100000 × 100000.
  auto h = ImageHeaderOf("P5\n# made by hand\n7 5\n255\n");
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->width, 7);
  EXPECT_EQ(h->height, 5);
  h = ImageHeaderOf("P5\n100000 100000\n255\n");
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->width, 100000);
  EXPECT_FALSE(ImageHeaderOf("P5\n7 5\n0\n").has_value());  // maxval 0
  EXPECT_FALSE(ImageHeaderOf("GIF89a").has_value());
  EXPECT_FALSE(ImageHeaderOf("").has_value());
}

TEST_F(BoundedReadTest, ACutJpegIsNotComplete) {
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(
      ".jpg", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)), jpeg));
  const std::string whole(jpeg.begin(), jpeg.end());
  EXPECT_TRUE(JpegLooksComplete(whole));
  EXPECT_TRUE(JpegLooksComplete(whole + std::string(4, '\0')));  // padding
  EXPECT_FALSE(JpegLooksComplete(whole.substr(0, whole.size() / 2)));
  EXPECT_TRUE(JpegLooksComplete("not a jpeg"));
}

}  // namespace
}  // namespace gist::io
