#include "gist/semantic/mosaic.h"

#include <gtest/gtest.h>

namespace gist::semantic {
namespace {

Crop SolidCrop(int w, int h, cv::Scalar colour) {
  Crop c;
  c.image = cv::Mat(h, w, CV_8UC3, colour);
  c.box = cv::Rect(0, 0, w, h);
  return c;
}

TEST(MosaicOptions, DefaultsValidateAndJsonRoundTrips) {
  EXPECT_TRUE(MosaicOptions{}.Validate());
  MosaicOptions o;
  o.grid = 3;
  o.cell_px = 64;
  o.border_px = 0;
  auto back = MosaicOptionsFromJson(ToJson(o), "mosaic");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
}

TEST(MosaicOptions, UnknownKeyAndRangeErrorsNameTheField) {
  auto r = MosaicOptionsFromJson({{"grid_size", 5}}, "semantic.mosaic");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("semantic.mosaic.grid_size"),
            std::string::npos)
      << r.error().message;
  auto s = MosaicOptionsFromJson({{"cell_px", 8}}, "m");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("m.cell_px = 8"), std::string::npos)
      << s.error().message;
  MosaicOptions o;
  o.grid = 11;
  auto b = BuildMosaics({}, o);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("mosaic.grid = 11"), std::string::npos);
}

TEST(BuildMosaics, GeometryAndCellOrder) {
  // 27 crops, 5×5 grid: two mosaics, 25 + 2 cells.
  std::vector<Crop> crops;
  for (int i = 0; i < 27; ++i) {
    crops.push_back(SolidCrop(40, 20, cv::Scalar(i, 0, 0)));
  }
  MosaicOptions o;  // grid 5, cell 192, border 4
  auto mosaics = BuildMosaics(crops, o);
  ASSERT_TRUE(mosaics) << mosaics.error().message;
  ASSERT_EQ(mosaics->size(), 2u);
  const int side = 5 * 192 + 6 * 4;  // 984
  for (const Mosaic& m : *mosaics) {
    EXPECT_EQ(m.image.type(), CV_8UC3);
    EXPECT_EQ(m.image.cols, side);
    EXPECT_EQ(m.image.rows, side);
    EXPECT_EQ(m.crops.size(), m.cells.size());
  }
  EXPECT_EQ((*mosaics)[0].index, 0);
  EXPECT_EQ((*mosaics)[1].index, 1);
  ASSERT_EQ((*mosaics)[0].crops.size(), 25u);
  ASSERT_EQ((*mosaics)[1].crops.size(), 2u);
  EXPECT_EQ((*mosaics)[1].crops, (std::vector<int>{25, 26}));
  // Row-major: cell 7 is row 1, column 2.
  EXPECT_EQ((*mosaics)[0].cells[7],
            cv::Rect(4 + 2 * 196, 4 + 1 * 196, 192, 192));
  EXPECT_EQ((*mosaics)[0].cells[24],
            cv::Rect(4 + 4 * 196, 4 + 4 * 196, 192, 192));
  // A 40×20 crop scaled ×4.8 to 192×96, centred vertically: rows 48..143 of
  // the cell carry it, the rest is white. Crop 7 has blue = 7.
  const cv::Mat& img = (*mosaics)[0].image;
  const cv::Rect c7 = (*mosaics)[0].cells[7];
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 96, c7.x + 96), cv::Vec3b(7, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 48, c7.x), cv::Vec3b(7, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 47, c7.x), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 143, c7.x + 191), cv::Vec3b(7, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 144, c7.x), cv::Vec3b(255, 255, 255));
  // Gutters are white.
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(img.at<cv::Vec3b>(c7.y + 96, c7.x - 1), cv::Vec3b(255, 255, 255));
  // The empty cells of the last mosaic are white.
  const cv::Mat& last = (*mosaics)[1].image;
  EXPECT_EQ(last.at<cv::Vec3b>(side - 10, side - 10), cv::Vec3b(255, 255, 255));
}

TEST(BuildMosaics, TallCropIsCentredHorizontallyAndSmallOnesUpscale) {
  std::vector<Crop> crops = {SolidCrop(10, 40, cv::Scalar(0, 0, 200))};
  MosaicOptions o;
  o.grid = 1;
  o.cell_px = 80;
  o.border_px = 0;
  auto m = BuildMosaics(crops, o);
  ASSERT_TRUE(m);
  ASSERT_EQ(m->size(), 1u);
  const cv::Mat& img = (*m)[0].image;
  ASSERT_EQ(img.size(), cv::Size(80, 80));
  // 10×40 → 20×80, columns 30..49.
  EXPECT_EQ(img.at<cv::Vec3b>(40, 30), cv::Vec3b(0, 0, 200));
  EXPECT_EQ(img.at<cv::Vec3b>(40, 49), cv::Vec3b(0, 0, 200));
  EXPECT_EQ(img.at<cv::Vec3b>(40, 29), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(img.at<cv::Vec3b>(40, 50), cv::Vec3b(255, 255, 255));
}

TEST(BuildMosaics, NoCropsNoMosaics) {
  auto m = BuildMosaics({}, MosaicOptions{});
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->empty());
}

}  // namespace
}  // namespace gist::semantic
