#include "gist/metrics/zone_metrics.h"

#include <gtest/gtest.h>

namespace gist::metrics {
namespace {

using Eigen::Vector2d;
using map::Cell;
using map::OccupancyGrid;

// Truth: 20×10 cells of 0.1 m at the origin; zone "a" (1) in columns 0–9,
// "b" (2) in columns 10–19, bottom row 0 without a zone.
struct Truth {
  OccupancyGrid grid{20, 10, 0.1, Vector2d(0, 0), Cell::kFree};
  cv::Mat raster{10, 20, CV_8UC1, cv::Scalar(0)};
  std::vector<std::string> ids{"a", "b"};
  Truth() {
    for (int r = 1; r < 10; ++r)
      for (int c = 0; c < 20; ++c) raster.at<uint8_t>(r, c) = c < 10 ? 1 : 2;
  }
};

// A zone map on a built grid 0.5 m left of the truth's origin (built column
// = truth column + 5), ids in another order than the truth's.
struct Built {
  OccupancyGrid grid{30, 10, 0.1, Vector2d(-0.5, 0), Cell::kFree};
  semantic::ZoneMap zones;
  Built() {
    zones.zone_ids = {"b", "a"};
    zones.labels = cv::Mat(10, 30, CV_16SC1, cv::Scalar(-1));
  }
};

TEST(ScoreZones, CountsOnTheTruthLatticeThroughMapCoordinates) {
  const Truth truth;
  Built built;
  // Truth columns 0–7 → "a", 8–17 → "b", 18–19 nothing; the top row
  // (row 9) nothing anywhere.
  for (int r = 0; r < 9; ++r) {
    for (int c = 0; c < 30; ++c) {
      const int tc = c - 5;
      built.zones.labels.at<int16_t>(r, c) = tc < 8 ? 1 : (tc < 18 ? 0 : -1);
    }
  }
  auto s =
      ScoreZones(built.zones, built.grid, truth.grid, truth.raster, truth.ids);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  // By hand (rows 1–8 predicted, row 9 not):
  //   truth a (90): 64 predicted a, 16 predicted b (cols 8–9), 10 none.
  //   truth b (90): 64 predicted b, 26 none (cols 18–19 × 8 rows + row 9).
  EXPECT_EQ(s->truth_cells, 180);
  EXPECT_EQ(s->scored_cells, 144);
  EXPECT_EQ(s->correct_cells, 128);
  EXPECT_NEAR(s->accuracy, 128.0 / 144.0, 1e-12);
  EXPECT_NEAR(s->coverage, 0.8, 1e-12);
  ASSERT_EQ(s->zones.size(), 2u);
  EXPECT_EQ(s->zones[0].id, "a");  // truth order
  EXPECT_NEAR(s->zones[0].precision, 1.0, 1e-12);
  EXPECT_NEAR(s->zones[0].recall, 64.0 / 90.0, 1e-12);
  EXPECT_EQ(s->zones[1].id, "b");
  EXPECT_NEAR(s->zones[1].precision, 0.8, 1e-12);
  EXPECT_NEAR(s->zones[1].recall, 64.0 / 90.0, 1e-12);
  const double f1_a = 2 * 1.0 * (64.0 / 90) / (1.0 + 64.0 / 90);
  const double f1_b = 2 * 0.8 * (64.0 / 90) / (0.8 + 64.0 / 90);
  EXPECT_NEAR(s->macro_f1, 0.5 * (f1_a + f1_b), 1e-12);
  EXPECT_EQ(s->confusion.at("a").at("b"), 16);
  EXPECT_EQ(s->confusion.at("a").at(""), 10);
  EXPECT_EQ(s->confusion.at("b").count("a"), 0u);
  const nlohmann::json j = ToJson(*s);
  EXPECT_EQ(j["confusion"]["b"]["none"], 26);
  EXPECT_EQ(j["scored_cells"], 144);
  // No "organic" anywhere: the focus is empty, its shares null.
  EXPECT_EQ(s->focus.truth_cells, 0);
  EXPECT_TRUE(j["focus"]["truth_predicted_share"].is_null());
}

TEST(ScoreZones, PerfectPredictionScoresOneAndRasterDepthDoesNotMatter) {
  const Truth truth;
  Built built;
  for (int r = 0; r < 10; ++r)
    for (int c = 5; c < 25; ++c)
      built.zones.labels.at<int16_t>(r, c) =
          truth.raster.at<uint8_t>(r, c - 5) == 1
              ? 1
              : (truth.raster.at<uint8_t>(r, c - 5) == 2 ? 0 : -1);
  cv::Mat raster16;
  truth.raster.convertTo(raster16, CV_16U);
  for (const cv::Mat& raster : {truth.raster, raster16}) {
    auto s = ScoreZones(built.zones, built.grid, truth.grid, raster, truth.ids);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->accuracy, 1.0);
    EXPECT_EQ(s->coverage, 1.0);
    EXPECT_EQ(s->macro_f1, 1.0);
  }
}

TEST(ScoreZones, OrganicFocusReportsBothDirectionsOfItsConfusion) {
  // Truth: columns 10–19 are "organic" instead of "b". The map calls
  // columns 10–14 organic, 15–19 "a", and additionally columns 6–9 organic.
  Truth truth;
  truth.ids = {"a", "organic"};
  Built built;
  built.zones.zone_ids = {"organic", "a"};
  for (int r = 0; r < 10; ++r) {
    for (int c = 5; c < 25; ++c) {
      const int tc = c - 5;
      built.zones.labels.at<int16_t>(r, c) = (tc >= 6 && tc < 15) ? 0 : 1;
    }
  }
  auto s =
      ScoreZones(built.zones, built.grid, truth.grid, truth.raster, truth.ids);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  const FocusZoneScore& f = s->focus;
  EXPECT_EQ(f.id, "organic");
  // Rows 1–9: truth organic 90 cells, 45 predicted organic, 45 "a";
  // predicted organic = 45 right + 36 over truth "a" (cols 6–9).
  EXPECT_EQ(f.truth_cells, 90);
  EXPECT_EQ(f.predicted_cells, 81);
  EXPECT_EQ(f.true_positive, 45);
  EXPECT_NEAR(f.truth_predicted_share, 0.5, 1e-12);
  EXPECT_NEAR(f.predicted_truth_share, 45.0 / 81.0, 1e-12);
  EXPECT_EQ(f.truth_predicted_as.at("a"), 45);
  EXPECT_EQ(f.predicted_truth_is.at("a"), 36);
  // The focus equals the per-zone entry.
  EXPECT_NEAR(s->zones[1].recall, 0.5, 1e-12);
  const nlohmann::json j = ToJson(*s);
  EXPECT_EQ(j["focus"]["predicted_truth_is"]["organic"], 45);
}

TEST(ScoreZones,
     PredictedOnlyZonesAreListedAndTruthZonesNeverPredictedScoreZero) {
  const Truth truth;
  Built built;
  built.zones.zone_ids = {"c"};  // neither "a" nor "b"
  built.zones.labels.setTo(0);
  auto s =
      ScoreZones(built.zones, built.grid, truth.grid, truth.raster, truth.ids);
  ASSERT_TRUE(s.has_value());
  ASSERT_EQ(s->zones.size(), 3u);
  EXPECT_EQ(s->zones[2].id, "c");
  EXPECT_EQ(s->zones[2].predicted_cells, 180);
  EXPECT_EQ(s->zones[2].precision, 0.0);
  EXPECT_TRUE(std::isnan(s->zones[2].recall));
  EXPECT_TRUE(std::isnan(s->zones[0].precision));  // "a" never predicted
  EXPECT_EQ(s->macro_f1, 0.0);
  EXPECT_EQ(s->accuracy, 0.0);
  EXPECT_EQ(s->coverage, 1.0);
}

TEST(ScoreZones, ReportsMismatchedInputsSpecifically) {
  const Truth truth;
  Built built;
  auto size = ScoreZones(built.zones,
                         built.grid,
                         truth.grid,
                         truth.raster.colRange(0, 5),
                         truth.ids);
  ASSERT_FALSE(size.has_value());
  EXPECT_NE(size.error().message.find("raster is 5x10"), std::string::npos)
      << size.error().message;
  auto ids = ScoreZones(
      built.zones, built.grid, truth.grid, truth.raster, {"a"});  // 2 in use
  ASSERT_FALSE(ids.has_value());
  EXPECT_NE(ids.error().message.find("= 2 but there are 1 truth zones"),
            std::string::npos)
      << ids.error().message;
  auto type = ScoreZones(built.zones,
                         built.grid,
                         truth.grid,
                         cv::Mat(10, 20, CV_32F, cv::Scalar(0)),
                         truth.ids);
  ASSERT_FALSE(type.has_value());
  EXPECT_NE(type.error().message.find("8- or 16-bit"), std::string::npos);
  semantic::ZoneMap wrong = built.zones;
  wrong.labels = cv::Mat(3, 3, CV_16SC1, cv::Scalar(-1));
  auto labels =
      ScoreZones(wrong, built.grid, truth.grid, truth.raster, truth.ids);
  ASSERT_FALSE(labels.has_value());
  EXPECT_NE(labels.error().message.find("zone labels are 3x3"),
            std::string::npos);
}

}  // namespace
}  // namespace gist::metrics
