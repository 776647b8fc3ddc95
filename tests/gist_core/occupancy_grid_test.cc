#include "gist/map/occupancy_grid.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace gist::map {
namespace {
namespace fs = std::filesystem;

TEST(OccupancyGrid, CellOfAndCenterOfAreInverse) {
  OccupancyGrid g(40, 20, 0.05, {-1.0, 2.0});
  const Eigen::Vector2d p = g.CenterOf(7, 3);
  EXPECT_NEAR(p.x(), -1.0 + 7.5 * 0.05, 1e-12);
  EXPECT_NEAR(p.y(), 2.0 + 3.5 * 0.05, 1e-12);
  EXPECT_EQ(g.CellOf(p), Eigen::Vector2i(7, 3));
}

TEST(OccupancyGrid, FillBoxCoversCellsWhoseCentreIsInside) {
  OccupancyGrid g(20, 20, 0.1, {0, 0}, Cell::kFree);
  g.FillBox({0.2, 0.2},
            {0.5, 0.4},
            Cell::kOccupied);  // centres 0.25..0.45 × 0.25..0.35
  EXPECT_EQ(g.Count(Cell::kOccupied), 3 * 2);
  EXPECT_EQ(g.at(2, 2), Cell::kOccupied);
  EXPECT_EQ(g.at(5, 2), Cell::kFree);
}

TEST(RosMap, WritesNav2TrinaryValuesTopRowFirstAndReadsBack) {
  OccupancyGrid g(4, 3, 0.05, {1.5, -2.0}, Cell::kFree);
  g.set(0, 0, Cell::kOccupied);  // bottom-left
  g.set(3, 2, Cell::kUnknown);   // top-right
  const cv::Mat img = g.ToImage();
  EXPECT_EQ(img.at<uint8_t>(2, 0), 0);  // bottom row is the last image row
  EXPECT_EQ(img.at<uint8_t>(0, 3), 205);
  EXPECT_EQ(img.at<uint8_t>(1, 1), 254);

  const fs::path dir =
      fs::temp_directory_path() / ("gist_rosmap_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ASSERT_TRUE(WriteRosMap(g, dir, "map").has_value());
  std::ifstream yaml(dir / "map.yaml");
  std::stringstream text;
  text << yaml.rdbuf();
  EXPECT_NE(text.str().find("origin: [1.5, -2, 0.0]"), std::string::npos);
  EXPECT_NE(text.str().find("image: map.pgm"), std::string::npos);
  auto back = ReadRosMap(dir / "map.yaml");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->width(), 4);
  EXPECT_EQ(back->height(), 3);
  EXPECT_EQ(back->cells(), g.cells());
  EXPECT_DOUBLE_EQ(back->origin_m().x(), 1.5);
  fs::remove_all(dir);
}

TEST(RosMap, MissingKeyAndMissingImageAreNamed) {
  const fs::path dir = fs::temp_directory_path() /
                       ("gist_rosmap_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "a.yaml") << "image: a.pgm\nresolution: 0.05\n";
  auto a = ReadRosMap(dir / "a.yaml");
  ASSERT_FALSE(a.has_value());
  EXPECT_NE(a.error().message.find("'origin' is missing"), std::string::npos);
  std::ofstream(dir / "b.yaml")
      << "image: nope.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
         "occupied_thresh: 0.65\nfree_thresh: 0.25\n";
  auto b = ReadRosMap(dir / "b.yaml");
  ASSERT_FALSE(b.has_value());
  EXPECT_NE(b.error().message.find("nope.pgm"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::map
