#include "gist/semantic/crops.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace gist::semantic {
namespace {

// A frame with textured "products" at known places.
cv::Mat Checker(int width, int height, int square, cv::Scalar a, cv::Scalar b) {
  cv::Mat img(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool on = ((x / square) + (y / square)) % 2 == 0;
      const cv::Scalar& c = on ? a : b;
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(c[0]),
                                          static_cast<uint8_t>(c[1]),
                                          static_cast<uint8_t>(c[2]));
    }
  }
  return img;
}

Detection Det(double x, double y, double w, double h, DetectionPass pass) {
  return Detection{cv::Rect2d(x, y, w, h), 0.8, pass};
}

TEST(LaplacianVariance, SharperIsHigherAndFlatIsZero) {
  const cv::Mat sharp =
      Checker(64, 64, 4, cv::Scalar(0, 0, 0), cv::Scalar(255, 255, 255));
  cv::Mat blurred;
  cv::GaussianBlur(sharp, blurred, cv::Size(9, 9), 3);
  EXPECT_GT(LaplacianVariance(sharp), 10 * LaplacianVariance(blurred));
  EXPECT_EQ(LaplacianVariance(cv::Mat(20, 20, CV_8UC3, cv::Scalar(7, 7, 7))),
            0);
  EXPECT_EQ(LaplacianVariance(cv::Mat()), 0);
}

TEST(LaplacianVariance, MatchesADirectComputation) {
  // A single bright pixel in the middle of a 5×5 image: the 3×3 aperture
  // Laplacian kernel [0 1 0; 1 −4 1; 0 1 0] gives −4·255 at the centre and
  // 255 at its 4 neighbours, 0 elsewhere (BORDER_REFLECT_101 adds nothing
  // that far from the border). Values: {−1020, 255 ×4, 0 ×20}.
  cv::Mat img(5, 5, CV_8UC3, cv::Scalar(0, 0, 0));
  img.at<cv::Vec3b>(2, 2) = cv::Vec3b(255, 255, 255);
  const double mean = 0.0;  // −1020 + 4·255 = 0
  const double var = (1020.0 * 1020 + 4 * 255.0 * 255) / 25 - mean * mean;
  EXPECT_NEAR(LaplacianVariance(img), var, 1e-6);
}

TEST(CropOptions, StrategyIsPaperOrTracksByName) {
  CropOptions o;
  EXPECT_EQ(o.strategy, CropStrategy::kTracks);
  o.strategy = CropStrategy::kPaper;
  EXPECT_EQ(ToJson(o)["strategy"], "paper");
  auto back = CropOptionsFromJson(ToJson(o), "semantic.crops");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->strategy, CropStrategy::kPaper);
  auto tracks = CropOptionsFromJson({{"strategy", "tracks"}}, "semantic.crops");
  ASSERT_TRUE(tracks);
  EXPECT_EQ(tracks->strategy, CropStrategy::kTracks);
  auto bad = CropOptionsFromJson({{"strategy", "best"}}, "semantic.crops");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("semantic.crops.strategy"),
            std::string::npos);
  EXPECT_NE(bad.error().message.find("\"paper\" or \"tracks\""),
            std::string::npos);
}

TEST(CropOptions, DefaultsValidateAndJsonRoundTrips) {
  EXPECT_TRUE(CropOptions{}.Validate());
  CropOptions o;
  o.min_box_side_px = 10;
  o.crops_per_pass = 3;
  o.padding = 0.1;
  auto back = CropOptionsFromJson(ToJson(o), "crops");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
}

TEST(CropOptions, UnknownKeyAndRangeErrorsNameTheField) {
  auto r = CropOptionsFromJson({{"crops_per_frame", 2}}, "semantic.crops");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("semantic.crops.crops_per_frame"),
            std::string::npos)
      << r.error().message;
  auto s = CropOptionsFromJson({{"padding", 2.0}}, "c");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("c.padding = 2"), std::string::npos)
      << s.error().message;
  CropOptions o;
  o.crops_per_pass = 0;
  ASSERT_FALSE(o.Validate());
  EXPECT_NE(o.Validate().error().message.find("crops.crops_per_pass = 0"),
            std::string::npos);
}

// Frame: four 60×60 products. 0: red/white checker (sharp), 1: the same
// blurred, 2: red/white checker of another square size (sharp, similar
// colours), 3: blue/yellow stripes (very different).
struct Scene {
  cv::Mat frame;
  std::vector<Detection> detections;
};

Scene MakeScene() {
  Scene s;
  s.frame = cv::Mat(200, 400, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat red =
      Checker(60, 60, 6, cv::Scalar(0, 0, 255), cv::Scalar(255, 255, 255));
  red.copyTo(s.frame(cv::Rect(20, 20, 60, 60)));
  cv::Mat blurred;
  cv::GaussianBlur(red, blurred, cv::Size(15, 15), 5);
  blurred.copyTo(s.frame(cv::Rect(120, 20, 60, 60)));
  Checker(60, 60, 5, cv::Scalar(0, 0, 255), cv::Scalar(255, 255, 255))
      .copyTo(s.frame(cv::Rect(220, 20, 60, 60)));
  cv::Mat stripes(60, 60, CV_8UC3, cv::Scalar(255, 0, 0));
  for (int x = 0; x < 60; x += 10) {
    cv::rectangle(
        stripes, cv::Rect(x, 0, 5, 60), cv::Scalar(0, 255, 255), cv::FILLED);
  }
  stripes.copyTo(s.frame(cv::Rect(20, 120, 60, 60)));
  s.detections = {
      Det(20, 20, 60, 60, DetectionPass::kShelf),
      Det(120, 20, 60, 60, DetectionPass::kShelf),
      Det(220, 20, 60, 60, DetectionPass::kShelf),
      Det(20, 120, 60, 60, DetectionPass::kShelf),
  };
  return s;
}

TEST(SelectCrops, SharpestFirstThenTheMostDistant) {
  const Scene s = MakeScene();
  auto embedder = MakeClassicalEmbedder({});
  CropOptions o;
  o.padding = 0;
  auto crops = SelectCrops(3, s.frame, s.detections, *embedder, o);
  ASSERT_TRUE(crops) << crops.error().message;
  ASSERT_EQ(crops->size(), 2u);
  // Sharpest: the finer checker (0, 6 px squares) or 2 (5 px squares, more
  // edges); the 5 px one has more transitions, so it is the sharpest.
  const double s0 = LaplacianVariance(s.frame(cv::Rect(20, 20, 60, 60)));
  const double s2 = LaplacianVariance(s.frame(cv::Rect(220, 20, 60, 60)));
  const int sharpest = s2 > s0 ? 2 : 0;
  EXPECT_EQ((*crops)[0].detection, sharpest);
  // The most distant from a red/white checker is the blue/yellow stripes.
  EXPECT_EQ((*crops)[1].detection, 3);
  EXPECT_GE((*crops)[0].sharpness, (*crops)[1].sharpness);
  for (const Crop& c : *crops) {
    EXPECT_EQ(c.frame, 3);
    EXPECT_EQ(c.pass, DetectionPass::kShelf);
    EXPECT_EQ(c.image.type(), CV_8UC3);
    EXPECT_EQ(c.image.size(), c.box.size());
    EXPECT_EQ(c.detection_box, s.detections[c.detection].box);
  }
}

TEST(SelectCrops, TheBlurredCopyIsNeverTheSharpest) {
  Scene s = MakeScene();
  // Only the sharp checker and its blurred copy.
  s.detections = {Det(120, 20, 60, 60, DetectionPass::kShelf),
                  Det(20, 20, 60, 60, DetectionPass::kShelf)};
  auto embedder = MakeClassicalEmbedder({});
  CropOptions o;
  o.crops_per_pass = 1;
  auto crops = SelectCrops(0, s.frame, s.detections, *embedder, o);
  ASSERT_TRUE(crops);
  ASSERT_EQ(crops->size(), 1u);
  EXPECT_EQ((*crops)[0].detection, 1);
}

TEST(SelectCrops, SkipsSmallBoxesPadsClipsAndSelectsPerPass) {
  Scene s = MakeScene();
  s.detections = {
      Det(20, 20, 60, 60, DetectionPass::kShelf),
      Det(300, 150, 10, 40, DetectionPass::kShelf),  // too narrow
      Det(0, 0, 40, 40, DetectionPass::kProduce),    // at the corner
      Det(20, 120, 60, 60, DetectionPass::kProduce),
  };
  auto embedder = MakeClassicalEmbedder({});
  CropOptions o;
  o.padding = 0.1;
  o.crops_per_pass = 5;
  auto crops = SelectCrops(0, s.frame, s.detections, *embedder, o);
  ASSERT_TRUE(crops) << crops.error().message;
  ASSERT_EQ(crops->size(), 3u);
  EXPECT_EQ((*crops)[0].pass, DetectionPass::kShelf);
  EXPECT_EQ((*crops)[0].detection, 0);
  EXPECT_EQ((*crops)[0].box, cv::Rect(14, 14, 72, 72));  // 6 px padding
  for (size_t i = 1; i < 3; ++i) {
    EXPECT_EQ((*crops)[i].pass, DetectionPass::kProduce);
  }
  for (const Crop& c : *crops) {
    if (c.detection == 2) {
      EXPECT_EQ(c.box, cv::Rect(0, 0, 44, 44));  // clipped
    }
  }
}

TEST(SelectCrops, DeterministicTiesGoToTheLowerIndex) {
  // Three identical products: same sharpness, same distance.
  cv::Mat frame(100, 300, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat p =
      Checker(60, 60, 6, cv::Scalar(0, 0, 255), cv::Scalar(255, 255, 255));
  std::vector<Detection> dets;
  for (int k = 0; k < 3; ++k) {
    p.copyTo(frame(cv::Rect(20 + 90 * k, 20, 60, 60)));
    dets.push_back(Det(20 + 90 * k, 20, 60, 60, DetectionPass::kShelf));
  }
  auto embedder = MakeClassicalEmbedder({});
  CropOptions o;
  o.padding = 0;
  o.crops_per_pass = 3;
  auto crops = SelectCrops(0, frame, dets, *embedder, o);
  ASSERT_TRUE(crops);
  ASSERT_EQ(crops->size(), 3u);
  EXPECT_EQ((*crops)[0].detection, 0);
  EXPECT_EQ((*crops)[1].detection, 1);
  EXPECT_EQ((*crops)[2].detection, 2);
}

TEST(SelectCrops, ErrorsOnBadInput) {
  auto embedder = MakeClassicalEmbedder({});
  auto r = SelectCrops(4, cv::Mat(), {}, *embedder, CropOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("frame 4"), std::string::npos);
  CropOptions bad;
  bad.padding = -1;
  auto b = SelectCrops(0, cv::Mat(10, 10, CV_8UC3), {}, *embedder, bad);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("padding"), std::string::npos);
  auto none = SelectCrops(0, cv::Mat(10, 10, CV_8UC3), {}, *embedder, {});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
}

}  // namespace
}  // namespace gist::semantic
