#include "gist/topology/thinning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace gist::topology {
namespace {

// The reference: OpenCV's own Zhang–Suen thinning.
cv::Mat OpenCvThinning(const cv::Mat& binary) {
  cv::Mat out;
  cv::ximgproc::thinning(binary, out, cv::ximgproc::THINNING_ZHANGSUEN);
  return out;
}

// Tolerance: none. Every pixel of ours must equal OpenCV's; on a mismatch the
// message gives the count and the first differing pixel.
void ExpectSameAsOpenCv(const cv::Mat& binary, const std::string& what) {
  SCOPED_TRACE(what + " (" + std::to_string(binary.cols) + "x" +
               std::to_string(binary.rows) + ")");
  Result<cv::Mat> ours = ThinZhangSuen(binary);
  ASSERT_TRUE(ours.has_value()) << ours.error().message;
  const cv::Mat reference = OpenCvThinning(binary);
  ASSERT_EQ(ours->size(), binary.size());
  ASSERT_EQ(ours->type(), CV_8UC1);
  ASSERT_EQ(reference.size(), ours->size());
  cv::Mat diff;
  cv::compare(*ours, reference, diff, cv::CMP_NE);
  const int differing = cv::countNonZero(diff);
  if (differing != 0) {
    std::vector<cv::Point> where;
    cv::findNonZero(diff, where);
    ADD_FAILURE() << differing << " pixels differ, first at (col " << where[0].x
                  << ", row " << where[0].y << "): ours "
                  << int{ours->at<uint8_t>(where[0])} << ", OpenCV "
                  << int{reference.at<uint8_t>(where[0])};
  }
}

// Free floor with shelves and walls (occupied = 0), a perimeter wall, and
// speckle noise of both kinds: what a store's free-space mask looks like.
cv::Mat StoreLikeMask(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat mask(height, width, CV_8UC1, cv::Scalar(255));
  cv::rectangle(mask, {0, 0}, {width - 1, height - 1}, cv::Scalar(0), 3);
  for (int x = 20; x + 12 < width - 20; x += 30) {
    const int gap = static_cast<int>(rng() % 20);
    cv::rectangle(mask,
                  {x, 25 + gap},
                  {x + 8 + static_cast<int>(rng() % 5), height / 2 - 10},
                  cv::Scalar(0),
                  cv::FILLED);
    cv::rectangle(mask,
                  {x, height / 2 + 10},
                  {x + 10, height - 25 - gap},
                  cv::Scalar(0),
                  cv::FILLED);
  }
  cv::rectangle(mask,
                {width / 3, height / 2 - 4},
                {width / 3 + 40, height / 2 + 4},
                cv::Scalar(0),
                cv::FILLED);
  for (int i = 0; i < width * height / 200; ++i) {
    const int x = static_cast<int>(rng() % width);
    const int y = static_cast<int>(rng() % height);
    mask.at<uint8_t>(y, x) = (rng() % 3 == 0) ? 255 : 0;
  }
  return mask;
}

cv::Mat RandomBlobs(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat mask(height, width, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < 25; ++i) {
    const cv::Point centre(static_cast<int>(rng() % width),
                           static_cast<int>(rng() % height));
    const cv::Size axes(3 + static_cast<int>(rng() % 30),
                        3 + static_cast<int>(rng() % 30));
    const double angle_deg = static_cast<double>(rng() % 180);
    cv::ellipse(mask,
                centre,
                axes,
                angle_deg,
                0,
                360,
                cv::Scalar(i % 5 == 4 ? 0 : 255),
                cv::FILLED);
  }
  return mask;
}

// A perfect maze carved by depth-first search on a grid of cells; corridors
// `corridor_px` wide, walls `wall_px` wide.
cv::Mat Maze(
    int cells_x, int cells_y, int corridor_px, int wall_px, uint32_t seed) {
  std::mt19937 rng(seed);
  const int pitch = corridor_px + wall_px;
  cv::Mat mask(cells_y * pitch + wall_px,
               cells_x * pitch + wall_px,
               CV_8UC1,
               cv::Scalar(0));
  auto cell_rect = [&](int cx, int cy) {
    return cv::Rect(
        wall_px + cx * pitch, wall_px + cy * pitch, corridor_px, corridor_px);
  };
  std::vector<uint8_t> visited(static_cast<size_t>(cells_x * cells_y), 0);
  std::vector<std::pair<int, int>> stack = {{0, 0}};
  visited[0] = 1;
  mask(cell_rect(0, 0)).setTo(255);
  while (!stack.empty()) {
    const auto [cx, cy] = stack.back();
    std::vector<std::pair<int, int>> options;
    for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int nx = cx + dx;
      const int ny = cy + dy;
      if (nx >= 0 && ny >= 0 && nx < cells_x && ny < cells_y &&
          !visited[ny * cells_x + nx]) {
        options.emplace_back(nx, ny);
      }
    }
    if (options.empty()) {
      stack.pop_back();
      continue;
    }
    const auto [nx, ny] = options[rng() % options.size()];
    visited[ny * cells_x + nx] = 1;
    mask(cell_rect(cx, cy) | cell_rect(nx, ny)).setTo(255);
    stack.emplace_back(nx, ny);
  }
  return mask;
}

cv::Mat Noise(int width,
              int height,
              double foreground_fraction,
              uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat mask(height, width, CV_8UC1);
  const auto threshold =
      static_cast<uint32_t>(foreground_fraction * 4294967295.0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      mask.at<uint8_t>(y, x) = rng() < threshold ? 255 : 0;
    }
  }
  return mask;
}

int CountComponents8(const cv::Mat& binary) {
  cv::Mat labels;
  return cv::connectedComponents(binary, labels, 8) - 1;  // minus background
}

TEST(ThinZhangSuen, MatchesOpenCvOnStoreLikeMasks) {
  ExpectSameAsOpenCv(StoreLikeMask(300, 200, 1), "store 300x200 seed 1");
  ExpectSameAsOpenCv(StoreLikeMask(301, 199, 2), "store 301x199 seed 2");
  ExpectSameAsOpenCv(StoreLikeMask(257, 143, 3), "store 257x143 seed 3");
}

TEST(ThinZhangSuen, MatchesOpenCvOnRandomBlobs) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    ExpectSameAsOpenCv(RandomBlobs(160, 120, seed),
                       "blobs seed " + std::to_string(seed));
  }
}

TEST(ThinZhangSuen, MatchesOpenCvOnMazes) {
  ExpectSameAsOpenCv(Maze(15, 11, 6, 3, 1), "maze 6/3");
  ExpectSameAsOpenCv(Maze(20, 13, 1, 1, 2), "maze 1/1");
  ExpectSameAsOpenCv(Maze(9, 7, 13, 2, 3), "maze 13/2");
}

TEST(ThinZhangSuen, MatchesOpenCvOnThickAndThinLines) {
  for (int thickness : {1, 2, 3, 5, 8, 13}) {
    cv::Mat mask(97, 131, CV_8UC1, cv::Scalar(0));
    cv::line(mask, {5, 5}, {125, 90}, cv::Scalar(255), thickness);
    cv::line(mask, {10, 80}, {120, 12}, cv::Scalar(255), thickness);
    cv::line(mask, {65, 3}, {65, 93}, cv::Scalar(255), thickness);
    cv::line(mask, {3, 48}, {127, 48}, cv::Scalar(255), thickness);
    cv::line(mask, {20, 90}, {40, 10}, cv::Scalar(255), thickness, cv::LINE_AA);
    ExpectSameAsOpenCv(mask, "lines thickness " + std::to_string(thickness));
  }
}

TEST(ThinZhangSuen, MatchesOpenCvWhenForegroundTouchesTheBorder) {
  cv::Mat bars(60, 80, CV_8UC1, cv::Scalar(0));
  bars(cv::Rect(0, 0, 80, 7)).setTo(255);     // along the top edge
  bars(cv::Rect(0, 20, 12, 40)).setTo(255);   // into the bottom-left corner
  bars(cv::Rect(70, 15, 10, 30)).setTo(255);  // against the right edge
  bars(cv::Rect(30, 50, 9, 10)).setTo(255);   // against the bottom edge
  ExpectSameAsOpenCv(bars, "bars on the border");

  // Free floor to the border (no perimeter wall), with an obstacle.
  cv::Mat floor(45, 70, CV_8UC1, cv::Scalar(255));
  floor(cv::Rect(20, 15, 25, 10)).setTo(0);
  ExpectSameAsOpenCv(floor, "floor to the border");

  // Foreground on the border only.
  cv::Mat frame(30, 40, CV_8UC1, cv::Scalar(0));
  cv::rectangle(frame, {0, 0}, {39, 29}, cv::Scalar(255), 1);
  ExpectSameAsOpenCv(frame, "1-pixel frame");
  cv::rectangle(frame, {0, 0}, {39, 29}, cv::Scalar(255), 4);
  ExpectSameAsOpenCv(frame, "4-pixel frame");
}

TEST(ThinZhangSuen, MatchesOpenCvOnEmptyAndFullImages) {
  for (cv::Size size : {cv::Size(3, 3), cv::Size(64, 48), cv::Size(33, 17)}) {
    ExpectSameAsOpenCv(cv::Mat(size, CV_8UC1, cv::Scalar(0)), "all background");
    ExpectSameAsOpenCv(cv::Mat(size, CV_8UC1, cv::Scalar(255)),
                       "all foreground");
  }
}

TEST(ThinZhangSuen, MatchesOpenCvOnOnePixelLinesAndTinyImages) {
  for (cv::Size size : {cv::Size(1, 1),
                        cv::Size(1, 9),
                        cv::Size(9, 1),
                        cv::Size(2, 7),
                        cv::Size(7, 2),
                        cv::Size(3, 3),
                        cv::Size(3, 8),
                        cv::Size(8, 3)}) {
    ExpectSameAsOpenCv(cv::Mat(size, CV_8UC1, cv::Scalar(255)), "full tiny");
    ExpectSameAsOpenCv(Noise(size.width, size.height, 0.6, 7), "noisy tiny");
  }
  cv::Mat dot(5, 5, CV_8UC1, cv::Scalar(0));
  dot.at<uint8_t>(2, 2) = 255;
  ExpectSameAsOpenCv(dot, "single pixel");
  cv::Mat line(9, 21, CV_8UC1, cv::Scalar(0));
  line.row(4).colRange(2, 19).setTo(255);
  ExpectSameAsOpenCv(line, "1-pixel horizontal line");
  ExpectSameAsOpenCv(line.t(), "1-pixel vertical line");
}

TEST(ThinZhangSuen, MatchesOpenCvOnFourByFourImages) {
  // 2^13 of the 2^16 binary 4x4 images (a 2x2 interior inside all kinds of
  // border), picked by an odd-multiplier permutation of all of them. The full
  // set passes too but takes 3 s under ASan, mostly in OpenCV's allocations.
  cv::Mat image(4, 4, CV_8UC1);
  int differing_images = 0;
  for (uint32_t k = 0; k < (1u << 13); ++k) {
    const uint32_t bits = (k * 0x9E37u) & 0xFFFFu;
    for (int i = 0; i < 16; ++i) {
      image.at<uint8_t>(i / 4, i % 4) = ((bits >> i) & 1u) ? 255 : 0;
    }
    Result<cv::Mat> ours = ThinZhangSuen(image);
    ASSERT_TRUE(ours.has_value());
    const cv::Mat reference = OpenCvThinning(image);
    if (!std::equal(ours->begin<uint8_t>(),
                    ours->end<uint8_t>(),
                    reference.begin<uint8_t>())) {
      if (differing_images++ == 0) ADD_FAILURE() << "first at bits " << bits;
    }
  }
  EXPECT_EQ(differing_images, 0);
}

TEST(ThinZhangSuen, MatchesOpenCvOnRandomNoise) {
  uint32_t seed = 11;
  for (double fraction : {0.1, 0.3, 0.5, 0.7, 0.9, 0.97}) {
    for (cv::Size size : {cv::Size(63, 41), cv::Size(128, 96)}) {
      ExpectSameAsOpenCv(Noise(size.width, size.height, fraction, seed),
                         "noise " + std::to_string(fraction) + " seed " +
                             std::to_string(seed));
      ++seed;
    }
  }
}

TEST(ThinZhangSuen, TreatsValuesFrom128AsForegroundLikeOpenCv) {
  cv::Mat grey(40, 60, CV_8UC1);
  cv::randu(grey, cv::Scalar(0), cv::Scalar(256));
  ExpectSameAsOpenCv(grey, "uniform grey values");

  cv::Mat bands(30, 30, CV_8UC1, cv::Scalar(0));
  bands(cv::Rect(2, 2, 26, 12)).setTo(127);
  bands(cv::Rect(2, 16, 26, 12)).setTo(128);
  ExpectSameAsOpenCv(bands, "127 and 128 bands");
  Result<cv::Mat> ours = ThinZhangSuen(bands);
  ASSERT_TRUE(ours.has_value());
  EXPECT_EQ(cv::countNonZero((*ours)(cv::Rect(0, 0, 30, 15))), 0);
  EXPECT_GT(cv::countNonZero((*ours)(cv::Rect(0, 15, 30, 15))), 0);
}

TEST(ThinZhangSuen, AcceptsANonContinuousRegionOfInterest) {
  const cv::Mat big = StoreLikeMask(200, 150, 5);
  const cv::Mat roi = big(cv::Rect(13, 7, 151, 111));
  ASSERT_FALSE(roi.isContinuous());
  ExpectSameAsOpenCv(roi, "ROI of a store mask");
}

TEST(ThinZhangSuen, SkeletonIsASubsetOfTheForeground) {
  const cv::Mat mask = StoreLikeMask(300, 200, 9);
  Result<cv::Mat> skeleton = ThinZhangSuen(mask);
  ASSERT_TRUE(skeleton.has_value());
  cv::Mat outside;
  cv::bitwise_and(*skeleton, ~mask, outside);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  EXPECT_GT(cv::countNonZero(*skeleton), 0);
}

TEST(ThinZhangSuen, ThinningTheSkeletonAgainChangesNothing) {
  for (const cv::Mat& mask : {StoreLikeMask(300, 200, 4),
                              Maze(12, 9, 7, 2, 5),
                              Noise(90, 70, 0.6, 3)}) {
    Result<cv::Mat> once = ThinZhangSuen(mask);
    ASSERT_TRUE(once.has_value());
    Result<cv::Mat> twice = ThinZhangSuen(*once);
    ASSERT_TRUE(twice.has_value());
    EXPECT_EQ(cv::countNonZero(*once != *twice), 0);
    // OpenCV's is idempotent too, and we equal it on the skeleton as well.
    ExpectSameAsOpenCv(*once, "a skeleton");
  }
}

TEST(ThinZhangSuen, KeepsEachConnectedPieceConnected) {
  cv::Mat mask(80, 120, CV_8UC1, cv::Scalar(0));
  cv::rectangle(mask, {5, 5}, {50, 40}, cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, {20, 15}, {35, 28}, cv::Scalar(0), cv::FILLED);  // hole
  cv::circle(mask, {90, 40}, 22, cv::Scalar(255), cv::FILLED);
  cv::line(mask, {10, 70}, {110, 72}, cv::Scalar(255), 5);
  ASSERT_EQ(CountComponents8(mask), 3);
  Result<cv::Mat> skeleton = ThinZhangSuen(mask);
  ASSERT_TRUE(skeleton.has_value());
  EXPECT_EQ(CountComponents8(*skeleton), 3);
  // The ring around the hole stays a ring: its skeleton still encloses the
  // hole's centre (a flood fill from there does not reach the border).
  cv::Mat background = ~*skeleton;
  cv::floodFill(background, cv::Point(27, 21), cv::Scalar(0));
  EXPECT_EQ(background.at<uint8_t>(0, 0), 255);
}

TEST(ThinZhangSuen, RejectsAnEmptyImage) {
  Result<cv::Mat> result = ThinZhangSuen(cv::Mat());
  ASSERT_FALSE(result.has_value());
  EXPECT_EQ(result.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(result.error().message.find("empty"), std::string::npos)
      << result.error().message;
}

TEST(ThinZhangSuen, RejectsAnImageThatIsNotSingleChannel8Bit) {
  for (int type : {CV_8UC3, CV_16UC1, CV_32FC1}) {
    Result<cv::Mat> result =
        ThinZhangSuen(cv::Mat(10, 10, type, cv::Scalar::all(255)));
    ASSERT_FALSE(result.has_value());
    EXPECT_EQ(result.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(result.error().message.find(cv::typeToString(type)),
              std::string::npos)
        << result.error().message;
  }
}

}  // namespace
}  // namespace gist::topology
