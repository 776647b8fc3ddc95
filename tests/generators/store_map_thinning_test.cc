// topology::ThinZhangSuen against OpenCV's thinning on the free-space masks
// of generated stores (the input it gets in the pipeline, paper §3.4).
#include <gtest/gtest.h>

#include <cstdint>
#include <opencv2/ximgproc.hpp>
#include <string>
#include <vector>

#include "common/cached_store.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/thinning.h"

namespace gist::topology {
namespace {

// 255 on free cells, 0 on occupied and unknown ones; top row first.
cv::Mat FreeSpaceMask(const map::OccupancyGrid& grid) {
  cv::Mat mask(grid.height(), grid.width(), CV_8UC1, cv::Scalar(0));
  for (int row = 0; row < grid.height(); ++row) {
    uint8_t* out = mask.ptr<uint8_t>(grid.height() - 1 - row);
    for (int col = 0; col < grid.width(); ++col) {
      if (grid.at(col, row) == map::Cell::kFree) out[col] = 255;
    }
  }
  return mask;
}

// Tolerance: none; every pixel must be equal.
void ExpectSameAsOpenCvOnStore(const std::string& preset) {
  const map::OccupancyGrid& grid =
      test_support::CachedStore(preset, 1).occupancy;
  const cv::Mat mask = FreeSpaceMask(grid);
  ASSERT_GT(cv::countNonZero(mask), 0);

  Result<cv::Mat> ours = ThinZhangSuen(mask);
  ASSERT_TRUE(ours.has_value()) << ours.error().message;
  cv::Mat reference;
  cv::ximgproc::thinning(mask, reference, cv::ximgproc::THINNING_ZHANGSUEN);

  ASSERT_EQ(ours->size(), reference.size());
  ASSERT_EQ(ours->type(), reference.type());
  cv::Mat diff;
  cv::compare(*ours, reference, diff, cv::CMP_NE);
  const int differing = cv::countNonZero(diff);
  if (differing != 0) {
    std::vector<cv::Point> where;
    cv::findNonZero(diff, where);
    ADD_FAILURE() << preset << ": " << differing
                  << " pixels differ, first at (col " << where[0].x
                  << ", image row " << where[0].y << ")";
  }
  EXPECT_GT(cv::countNonZero(*ours), 0);
}

TEST(StoreMapThinning, MatchesOpenCvOnCiSmall) {
  ExpectSameAsOpenCvOnStore("ci-small");
}

TEST(StoreMapThinning, MatchesOpenCvOnPaperGrocery) {
  ExpectSameAsOpenCvOnStore("paper-grocery");
}

TEST(StoreMapThinning, MatchesOpenCvOnWarehouse) {
  ExpectSameAsOpenCvOnStore("warehouse");
}

}  // namespace
}  // namespace gist::topology
