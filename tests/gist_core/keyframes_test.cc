#include "gist/semantic/keyframes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <thread>

namespace gist::semantic {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("gist_keyframes_test_" + name +
                                            "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

Embedding Unit(std::vector<float> v) {
  double n = 0;
  for (float x : v) n += x * x;
  for (float& x : v) x = static_cast<float>(x / std::sqrt(n));
  return v;
}

// Frame i of the test capture: three "scenes" of 4 frames each (0–3, 4–7,
// 8–11), each a distinct pattern that drifts by 2 pixels per frame.
cv::Mat SceneFrame(int i) {
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  const int scene = i / 4, step = i % 4;
  const cv::Scalar colours[] = {cv::Scalar(20, 40, 220),
                                cv::Scalar(200, 60, 20),
                                cv::Scalar(40, 200, 60)};
  for (int k = 0; k < 6; ++k) {
    const int x = 10 + 25 * k + 2 * step;
    if (scene == 0) {
      cv::rectangle(img, cv::Rect(x, 20, 12, 80), colours[0], cv::FILLED);
    } else if (scene == 1) {
      cv::circle(img, cv::Point(x + 6, 60), 10, colours[1], cv::FILLED);
    } else {
      cv::line(img, cv::Point(x, 10), cv::Point(x + 20, 110), colours[2], 4);
    }
  }
  return img;
}

capture::Capture WriteTestCapture(const fs::path& dir, int frames) {
  capture::Intrinsics k{100, 100, 80, 60, 160, 120};
  auto writer = capture::CaptureWriter::Create(dir, k, {});
  EXPECT_TRUE(writer) << writer.error().message;
  std::vector<capture::Frame> poses;
  const cv::Mat depth(
      capture::kDepthHeight, capture::kDepthWidth, CV_16UC1, cv::Scalar(1000));
  for (int i = 0; i < frames; ++i) {
    EXPECT_TRUE(writer->WriteFrame(i, SceneFrame(i), depth, cv::Mat()));
    capture::Frame f;
    f.index = i;
    f.id = capture::FrameId(i);
    f.timestamp_s = 0.1 * i;
    poses.push_back(f);
  }
  EXPECT_TRUE(writer->Finish(poses, {}));
  auto c = capture::Capture::Open(dir);
  EXPECT_TRUE(c) << c.error().message;
  return std::move(*c);
}

TEST(KeyframeOptions, DefaultsValidate) {
  EXPECT_TRUE(KeyframeOptions{}.Validate());
}

TEST(KeyframeOptions, JsonRoundTrip) {
  KeyframeOptions o;
  o.similarity_threshold = 0.9;
  o.frame_stride = 3;
  o.threads = 2;
  auto back = KeyframeOptionsFromJson(ToJson(o), "keyframes");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->similarity_threshold, 0.9);
  EXPECT_EQ(back->frame_stride, 3);
  EXPECT_EQ(back->threads, 2);
  auto defaults = KeyframeOptionsFromJson(ToJson(KeyframeOptions{}), "k");
  ASSERT_TRUE(defaults);
  EXPECT_EQ(ToJson(*defaults), ToJson(KeyframeOptions{}));
}

TEST(KeyframeOptions, UnknownKeyAndRangeErrorsNameTheField) {
  auto r = KeyframeOptionsFromJson({{"similarity", 0.9}}, "semantic.keyframes");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("semantic.keyframes.similarity"),
            std::string::npos)
      << r.error().message;
  auto t = KeyframeOptionsFromJson({{"similarity_threshold", 0}}, "k");
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("k.similarity_threshold = 0"),
            std::string::npos)
      << t.error().message;
  auto s = KeyframeOptionsFromJson({{"frame_stride", 0}}, "k");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("k.frame_stride"), std::string::npos);
  KeyframeOptions o;
  o.threads = -1;
  ASSERT_FALSE(o.Validate());
  EXPECT_NE(o.Validate().error().message.find("keyframes.threads = -1"),
            std::string::npos);
}

TEST(FilterSequential, KeepsFirstAndFramesDissimilarToTheLastKeyframe) {
  // Angles 0°, 10°, 20°, 30°, 40°, 50° on a circle: cos to the last kept.
  std::vector<Embedding> e;
  for (int k = 0; k < 6; ++k) {
    const double a = k * 10.0 * M_PI / 180.0;
    e.push_back(Unit(
        {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))}));
  }
  // cos 20° = 0.940 < 0.95 < cos 10° = 0.985: every second frame.
  EXPECT_EQ(FilterSequential(e, 0.95), (std::vector<int>{0, 2, 4}));
  // Threshold 1: every frame not identical to the last keyframe.
  EXPECT_EQ(FilterSequential(e, 1.0), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  // Nothing is below cos 50° = 0.643 relative to frame 0.
  EXPECT_EQ(FilterSequential(e, 0.5), (std::vector<int>{0}));
  EXPECT_TRUE(FilterSequential({}, 0.9).empty());
}

TEST(FilterSequential, ComparesWithTheLastKeyframeNotThePreviousFrame) {
  // Each step is 5° (cos 0.996) but the drift accumulates.
  std::vector<Embedding> e;
  for (int k = 0; k < 10; ++k) {
    const double a = k * 5.0 * M_PI / 180.0;
    e.push_back(Unit(
        {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))}));
  }
  // cos 15° = 0.966 < 0.97 < cos 10° = 0.985.
  EXPECT_EQ(FilterSequential(e, 0.97), (std::vector<int>{0, 3, 6, 9}));
}

TEST(SelectKeyframes, KeepsOneFramePerSceneOnATinyCapture) {
  const fs::path dir = TempDir("scenes");
  capture::Capture cap = WriteTestCapture(dir / "cap", 12);
  auto embedder = MakeClassicalEmbedder({});
  // Within a scene, frames differ by a 2–6 px drift; across scenes the
  // pattern changes. Print the similarities to make a failure readable.
  std::vector<Embedding> e;
  for (int i = 0; i < 12; ++i) e.push_back(*embedder->Embed(SceneFrame(i)));
  for (int i = 1; i < 12; ++i) {
    std::printf(
        "sim(%d, %d) = %.4f\n", i - 1, i, CosineSimilarity(e[i - 1], e[i]));
  }
  KeyframeOptions o;
  o.similarity_threshold = 0.9;
  o.threads = 1;
  auto one = SelectKeyframes(cap, *embedder, o, NullProgress());
  ASSERT_TRUE(one) << one.error().message;
  EXPECT_EQ(one->frames_considered, 12);
  EXPECT_EQ(one->keyframes, (std::vector<int>{0, 4, 8}));
  o.threads = 3;
  auto three = SelectKeyframes(cap, *embedder, o, NullProgress());
  ASSERT_TRUE(three) << three.error().message;
  EXPECT_EQ(three->keyframes, one->keyframes);
  EXPECT_GT(three->embed_seconds, 0);

  // Stride 2 considers frames 0, 2, ..., 10.
  o.frame_stride = 2;
  auto strided = SelectKeyframes(cap, *embedder, o, NullProgress());
  ASSERT_TRUE(strided);
  EXPECT_EQ(strided->frames_considered, 6);
  EXPECT_EQ(strided->keyframes, (std::vector<int>{0, 4, 8}));
  fs::remove_all(dir);
}

TEST(SelectKeyframes, ReportsTheLowestFrameThatFailsToLoad) {
  const fs::path dir = TempDir("broken");
  capture::Capture cap = WriteTestCapture(dir / "cap", 12);
  // Corrupt frames 5 and 9 (not the last, which may legitimately be missing).
  for (int i : {9, 5}) {
    const fs::path jpg = dir / "cap" / "rgb" / (capture::FrameId(i) + ".jpg");
    ASSERT_TRUE(fs::exists(jpg));
    std::FILE* f = std::fopen(jpg.c_str(), "wb");
    std::fputs("not a jpeg", f);
    std::fclose(f);
  }
  auto embedder = MakeClassicalEmbedder({});
  KeyframeOptions o;
  for (int threads : {1, 2, 4}) {
    o.threads = threads;
    auto r = SelectKeyframes(cap, *embedder, o, NullProgress());
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("000005.jpg"), std::string::npos)
        << r.error().message;
  }
  fs::remove_all(dir);
}

TEST(SelectKeyframes, DropsAMissingLastFrame) {
  const fs::path dir = TempDir("short");
  capture::Capture written = WriteTestCapture(dir / "cap", 12);
  fs::remove(dir / "cap" / "rgb" / (capture::FrameId(11) + ".jpg"));
  auto cap = capture::Capture::Open(dir / "cap");
  ASSERT_TRUE(cap) << cap.error().message;
  auto embedder = MakeClassicalEmbedder({});
  KeyframeOptions o;
  o.similarity_threshold = 0.9;
  auto r = SelectKeyframes(*cap, *embedder, o, NullProgress());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->frames_considered, 11);
  EXPECT_EQ(r->keyframes, (std::vector<int>{0, 4, 8}));
  fs::remove_all(dir);
}

TEST(SelectKeyframes, InvalidOptionsAreReported) {
  const fs::path dir = TempDir("options");
  capture::Capture cap = WriteTestCapture(dir / "cap", 2);
  auto embedder = MakeClassicalEmbedder({});
  KeyframeOptions o;
  o.frame_stride = 0;
  auto r = SelectKeyframes(cap, *embedder, o, NullProgress());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("frame_stride"), std::string::npos);
  fs::remove_all(dir);
}

// Calibration of KeyframeOptions::similarity_threshold (see keyframes.h).
// Run with
//   GIST_CALIBRATION_CAPTURE=/tmp/scratch/pg-cap gist_core_tests
//     --gtest_also_run_disabled_tests --gtest_filter='*KeepShareOnCapture'
// It embeds every frame once and prints the share kept per threshold.
TEST(KeyframesCalibration, DISABLED_KeepShareOnCapture) {
  const char* path = std::getenv("GIST_CALIBRATION_CAPTURE");
  if (path == nullptr) GTEST_SKIP() << "set GIST_CALIBRATION_CAPTURE";
  auto cap = capture::Capture::Open(path);
  ASSERT_TRUE(cap) << cap.error().message;
  auto embedder = MakeClassicalEmbedder({});
  std::vector<Embedding> e(static_cast<size_t>(cap->size()));
  std::atomic<int> next{0};
  auto run = [&] {
    for (int i = next++; i < cap->size(); i = next++) {
      auto rgb = cap->LoadRgb(i, KeyframeOptions{}.decode_reduction);
      if (!rgb) continue;  // a missing last frame
      e[static_cast<size_t>(i)] = *embedder->Embed(*rgb);
    }
  };
  std::thread t1(run), t2(run);
  t1.join();
  t2.join();
  while (!e.empty() && e.back().empty()) e.pop_back();
  std::printf("%s: %zu frames; default threshold %.3f\n",
              path,
              e.size(),
              KeyframeOptions{}.similarity_threshold);
  // The paper's share: 660 of 8,668 frames.
  const double target = 660.0 / 8668.0;
  double best_threshold = 0, best_gap = 1;
  for (int t = 300; t <= 999; t += 1) {
    const double threshold = t / 1000.0;
    const size_t kept = FilterSequential(e, threshold).size();
    const double share =
        static_cast<double>(kept) / static_cast<double>(e.size());
    std::printf(
        "threshold %.3f: %zu kept (%.2f %%)\n", threshold, kept, 100.0 * share);
    if (std::abs(share - target) < best_gap) {
      best_gap = std::abs(share - target);
      best_threshold = threshold;
    }
  }
  const size_t kept_default =
      FilterSequential(e, KeyframeOptions{}.similarity_threshold).size();
  std::printf("default threshold %.3f keeps %zu of %zu\n",
              KeyframeOptions{}.similarity_threshold,
              kept_default,
              e.size());
  std::printf(
      "closest to %.2f %%: threshold %.3f\n", 100.0 * target, best_threshold);
}

}  // namespace
}  // namespace gist::semantic
