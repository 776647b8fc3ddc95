#include "gist/semantic/frame_embedder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

namespace gist::semantic {
namespace {

// A synthetic shop-like scene: coloured boxes on a grey background, placed
// by `seed`.
cv::Mat MakeScene(uint32_t seed, int width = 960, int height = 720) {
  std::mt19937 rng(seed);
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(90, 90, 90));
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1),
      side(20, 200), c(0, 255);
  for (int i = 0; i < 40; ++i) {
    const cv::Point p(x(rng), y(rng));
    cv::rectangle(img,
                  cv::Rect(p.x, p.y, side(rng), side(rng)),
                  cv::Scalar(c(rng), c(rng), c(rng)),
                  cv::FILLED);
  }
  return img;
}

double Norm(const Embedding& e) {
  double s = 0;
  for (float v : e) s += static_cast<double>(v) * v;
  return std::sqrt(s);
}

TEST(ClassicalEmbedderOptions, DefaultsValidate) {
  EXPECT_TRUE(ClassicalEmbedderOptions{}.Validate());
}

TEST(ClassicalEmbedderOptions, JsonRoundTrip) {
  ClassicalEmbedderOptions o;
  o.work_width = 64;
  o.hue_bins = 12;
  o.orientation_bins = 9;
  auto back = ClassicalEmbedderOptionsFromJson(ToJson(o), "embedder");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto defaults =
      ClassicalEmbedderOptionsFromJson(ToJson(ClassicalEmbedderOptions{}), "e");
  ASSERT_TRUE(defaults);
  EXPECT_EQ(ToJson(*defaults), ToJson(ClassicalEmbedderOptions{}));
}

TEST(ClassicalEmbedderOptions, UnknownKeyIsAnErrorNamingIt) {
  auto r = ClassicalEmbedderOptionsFromJson({{"hue_binz", 8}}, "embedder");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("embedder.hue_binz"), std::string::npos)
      << r.error().message;
}

TEST(ClassicalEmbedderOptions, OutOfRangeNamesTheField) {
  ClassicalEmbedderOptions o;
  o.colour_grid = 0;
  auto s = o.Validate();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("classical_embedder.colour_grid = 0"),
            std::string::npos)
      << s.error().message;
  auto r = ClassicalEmbedderOptionsFromJson({{"work_width", 5000}}, "x");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("x.work_width = 5000"), std::string::npos)
      << r.error().message;
  auto t = ClassicalEmbedderOptionsFromJson({{"value_bins", 2.5}}, "x");
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("x.value_bins"), std::string::npos);
}

TEST(ClassicalEmbedder, InvalidOptionsReportedByEmbed) {
  ClassicalEmbedderOptions o;
  o.hue_bins = 1;
  auto embedder = MakeClassicalEmbedder(o);
  auto e = embedder->Embed(MakeScene(1));
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("hue_bins"), std::string::npos);
}

TEST(ClassicalEmbedder, DimensionAndUnitNorm) {
  auto embedder = MakeClassicalEmbedder({});
  // 2×2 cells × 8·3·3 colour bins + 4×4 cells × 8 orientations.
  EXPECT_EQ(embedder->dim(), 4 * 72 + 16 * 8);
  EXPECT_EQ(embedder->name(), "classical");
  for (uint32_t seed : {1u, 2u, 3u}) {
    auto e = embedder->Embed(MakeScene(seed));
    ASSERT_TRUE(e) << e.error().message;
    ASSERT_EQ(static_cast<int>(e->size()), embedder->dim());
    EXPECT_NEAR(Norm(*e), 1.0, 1e-5);
    for (float v : *e) EXPECT_GE(v, 0.0f);
  }
  // A flat image has no gradients but is still normalised (colour only).
  auto flat =
      embedder->Embed(cv::Mat(50, 70, CV_8UC3, cv::Scalar(10, 200, 30)));
  ASSERT_TRUE(flat);
  EXPECT_NEAR(Norm(*flat), 1.0, 1e-5);
}

TEST(ClassicalEmbedder, IdenticalImagesHaveSimilarityOneAndAreDeterministic) {
  auto embedder = MakeClassicalEmbedder({});
  const cv::Mat scene = MakeScene(7);
  auto a = embedder->Embed(scene);
  auto b = embedder->Embed(scene.clone());
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);  // bit-identical
  EXPECT_NEAR(CosineSimilarity(*a, *b), 1.0, 1e-9);
}

TEST(ClassicalEmbedder, SmallChangeStaysCloserThanAnotherScene) {
  auto embedder = MakeClassicalEmbedder({});
  const cv::Mat scene = MakeScene(11);
  // The same scene shifted by 8 pixels (a small camera motion).
  cv::Mat shifted;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 8, 0, 1, 0);
  cv::warpAffine(
      scene, shifted, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  auto a = embedder->Embed(scene);
  auto b = embedder->Embed(shifted);
  auto c = embedder->Embed(MakeScene(12));
  ASSERT_TRUE(a && b && c);
  const double near = CosineSimilarity(*a, *b);
  const double far = CosineSimilarity(*a, *c);
  EXPECT_GT(near, 0.95);
  EXPECT_LT(far, near);
  EXPECT_LT(far, 0.95);
}

TEST(ClassicalEmbedder, RejectsEmptyAndWrongTypedImages) {
  auto embedder = MakeClassicalEmbedder({});
  auto empty = embedder->Embed(cv::Mat());
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  auto grey = embedder->Embed(cv::Mat(10, 10, CV_8UC1, cv::Scalar(3)));
  ASSERT_FALSE(grey);
  EXPECT_NE(grey.error().message.find("CV_8UC3"), std::string::npos);
}

TEST(ClassicalEmbedder, ThreadSafeSameResultFromSeveralThreads) {
  auto embedder = MakeClassicalEmbedder({});
  const cv::Mat scene = MakeScene(5);
  auto ref = embedder->Embed(scene);
  ASSERT_TRUE(ref);
  std::vector<Embedding> got(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) {
        auto e = embedder->Embed(scene);
        if (e) got[static_cast<size_t>(t)] = *e;
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const Embedding& e : got) EXPECT_EQ(e, *ref);
}

TEST(CosineSimilarity, ZeroVectorGivesZero) {
  EXPECT_EQ(CosineSimilarity({0, 0}, {1, 0}), 0.0);
  EXPECT_NEAR(CosineSimilarity({1, 0}, {0.5f, 0.5f}), std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(CosineSimilarity({3, 4}, {3, 4}), 1.0, 1e-12);
}

}  // namespace
}  // namespace gist::semantic
