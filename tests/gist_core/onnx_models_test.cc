// The ONNX back ends against tiny models that make_tiny_onnx.py writes (an
// embedder whose output is the image's channel means, and detectors whose
// output is a fixed table of boxes), so every expected value is known.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include "gist/localize/onnx_text_encoder.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/frame_embedder.h"

namespace gist::semantic {
namespace {
namespace fs = std::filesystem;

// Writes the models once per test binary run; nullopt when no python3 with
// the onnx module is found (the tests then skip, saying so).
const std::optional<fs::path>& Models() {
  static const std::optional<fs::path> dir = []() -> std::optional<fs::path> {
    const fs::path script =
        fs::path(__FILE__).parent_path() / "make_tiny_onnx.py";
    if (!fs::exists(script)) return std::nullopt;
    const fs::path out =
        fs::temp_directory_path() /
        ("gist_onnx_models_test_" + std::to_string(::getpid()));
    fs::remove_all(out);
    // pyenv and venvs may shadow the system python3 that has python3-onnx.
    for (const char* python : {"python3", "/usr/bin/python3"}) {
      const std::string probe =
          std::string(python) + " -c 'import onnx, numpy' >/dev/null 2>&1";
      if (std::system(probe.c_str()) != 0) continue;
      const std::string cmd = std::string(python) + " '" + script.string() +
                              "' '" + out.string() + "'";
      if (std::system(cmd.c_str()) == 0) return out;
    }
    return std::nullopt;
  }();
  return dir;
}

#define REQUIRE_MODELS()                                                   \
  if (!Models()) {                                                         \
    GTEST_SKIP() << "python3 with the onnx module (Debian: python3-onnx) " \
                    "is not available to write the tiny test models";      \
  }

// The box table of make_tiny_onnx.py, decoded for a 128×64 frame through a
// 64×64 letterbox: scale 0.5, no horizontal padding, 16 rows of padding on
// top, so frame = ((x − 0) / 0.5, (y − 16) / 0.5).
//   A (16, 32, 8, 8) 0.9 cls 0 → (24, 24, 16, 16)
//   B overlaps A with IoU 0.78 → suppressed at nms_iou 0.45
//   C best score 0.2 → below 0.25
//   D (48, 24, 8, 4) 0.7 cls 1 → (88, 12, 16, 8)
//   E (2, 20, 8, 8) 0.6 → (−4, 0, 16, 16) clipped to (0, 0, 12, 16)
//   F in the top padding → clipped away
void ExpectDetections(const std::vector<Detection>& d,
                      const std::vector<std::pair<cv::Rect2d, double>>& want,
                      DetectionPass pass) {
  ASSERT_EQ(d.size(), want.size());
  for (size_t i = 0; i < d.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(d[i].box.x, want[i].first.x, 1e-4);
    EXPECT_NEAR(d[i].box.y, want[i].first.y, 1e-4);
    EXPECT_NEAR(d[i].box.width, want[i].first.width, 1e-4);
    EXPECT_NEAR(d[i].box.height, want[i].first.height, 1e-4);
    EXPECT_NEAR(d[i].confidence, want[i].second, 1e-6);
    EXPECT_EQ(d[i].pass, pass);
  }
}

const std::vector<std::pair<cv::Rect2d, double>> kAllClasses = {
    {cv::Rect2d(24, 24, 16, 16), 0.9},
    {cv::Rect2d(88, 12, 16, 8), 0.7},
    {cv::Rect2d(0, 0, 12, 16), 0.6},
};

OnnxDetectorOptions DetectorOptions(const std::string& file) {
  OnnxDetectorOptions o;
  o.model = *Models() / file;
  o.input_size = 64;
  return o;
}

TEST(OnnxDetector, DecodesChannelsFirstOutputLetterboxThresholdAndNms) {
  REQUIRE_MODELS();
  auto det = MakeOnnxDetector(DetectorOptions("detector_v8.onnx"));
  ASSERT_TRUE(det) << det.error().message;
  EXPECT_EQ((*det)->name(), "onnx:detector_v8.onnx");
  const cv::Mat frame(64, 128, CV_8UC3, cv::Scalar(10, 20, 30));
  auto d = (*det)->Detect(0, frame);
  ASSERT_TRUE(d) << d.error().message;
  ExpectDetections(*d, kAllClasses, DetectionPass::kShelf);
}

TEST(OnnxDetector, DecodesAnchorsFirstOutputWithObjectness) {
  REQUIRE_MODELS();
  OnnxDetectorOptions o = DetectorOptions("detector_v5.onnx");
  o.pass = DetectionPass::kProduce;
  auto det = MakeOnnxDetector(o);
  ASSERT_TRUE(det) << det.error().message;
  auto d = (*det)->Detect(0, cv::Mat(64, 128, CV_8UC3, cv::Scalar(0, 0, 0)));
  ASSERT_TRUE(d) << d.error().message;
  ExpectDetections(*d, kAllClasses, DetectionPass::kProduce);
  // The explicit layout gives the same; the wrong one finds nothing sane.
  o.layout = YoloLayout::kAnchorsFirst;
  auto explicit_det = MakeOnnxDetector(o);
  ASSERT_TRUE(explicit_det);
  auto e = (*explicit_det)->Detect(0, cv::Mat(64, 128, CV_8UC3));
  ASSERT_TRUE(e);
  ExpectDetections(*e, kAllClasses, DetectionPass::kProduce);
}

TEST(OnnxDetector, KeepClassesThresholdAndNmsOptions) {
  REQUIRE_MODELS();
  OnnxDetectorOptions o = DetectorOptions("detector_v8.onnx");
  o.keep_classes = {0};
  auto det = MakeOnnxDetector(o);
  ASSERT_TRUE(det);
  auto d = (*det)->Detect(0, cv::Mat(64, 128, CV_8UC3));
  ASSERT_TRUE(d);
  ExpectDetections(*d, {kAllClasses[0], kAllClasses[2]}, DetectionPass::kShelf);

  // Threshold 0.65 drops E (0.6); IoU 0.9 keeps B (0.78 overlap with A).
  o.keep_classes.clear();
  o.confidence_threshold = 0.65;
  o.nms_iou = 0.9;
  auto loose = MakeOnnxDetector(o);
  ASSERT_TRUE(loose);
  auto l = (*loose)->Detect(0, cv::Mat(64, 128, CV_8UC3));
  ASSERT_TRUE(l);
  ExpectDetections(
      *l,
      {kAllClasses[0], {cv::Rect2d(26, 24, 16, 16), 0.8}, kAllClasses[1]},
      DetectionPass::kShelf);
}

TEST(OnnxDetector, LetterboxMapsATallFrame) {
  REQUIRE_MODELS();
  auto det = MakeOnnxDetector(DetectorOptions("detector_v8.onnx"));
  ASSERT_TRUE(det);
  // 64 wide × 128 tall: scale 0.5, 16 columns of padding on the left, none
  // on top: frame = ((x − 16) / 0.5, y / 0.5).
  //   A x 12..20 → −8..8, clipped → (0, 56, 8, 16)
  //   B → (0, 56, 10, 16), IoU with A 0.8 → suppressed
  //   D x 44..52 → 56..72, clipped to the 64 px width → (56, 44, 8, 8)
  //   E x −2..6 lies in the left padding → dropped
  //   F (32, 4) → (24, 0, 16, 16), the best score now that it is visible
  auto d = (*det)->Detect(0, cv::Mat(128, 64, CV_8UC3));
  ASSERT_TRUE(d) << d.error().message;
  ExpectDetections(*d,
                   {{cv::Rect2d(24, 0, 16, 16), 0.95},
                    {cv::Rect2d(0, 56, 8, 16), 0.9},
                    {cv::Rect2d(56, 44, 8, 8), 0.7}},
                   DetectionPass::kShelf);
}

TEST(OnnxDetector, ThreadSafe) {
  REQUIRE_MODELS();
  auto det = MakeOnnxDetector(DetectorOptions("detector_v8.onnx"));
  ASSERT_TRUE(det);
  std::vector<int> ok(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 25; ++k) {
        auto d = (*det)->Detect(k, cv::Mat(64, 128, CV_8UC3, cv::Scalar(k)));
        if (d && d->size() == 3 &&
            d->front().box == cv::Rect2d(24, 24, 16, 16)) {
          ++ok[static_cast<size_t>(t)];
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int n : ok) EXPECT_EQ(n, 25);
}

TEST(OnnxModels, MissingFileIsNotFoundNamingIt) {
  OnnxDetectorOptions o;
  o.model = "/nonexistent/yolo.onnx";
  auto d = MakeOnnxDetector(o);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().code, ErrorCode::kNotFound);
  EXPECT_NE(d.error().message.find("/nonexistent/yolo.onnx"), std::string::npos)
      << d.error().message;
  OnnxEmbedderOptions e;
  e.model = "/nonexistent/dino.onnx";
  auto m = MakeOnnxEmbedder(e);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::kNotFound);
  EXPECT_NE(m.error().message.find("/nonexistent/dino.onnx"),
            std::string::npos);
}

TEST(OnnxModels, CorruptFileIsAParseErrorNamingIt) {
  const fs::path bad = fs::temp_directory_path() /
                       ("gist_corrupt_" + std::to_string(::getpid()) + ".onnx");
  {
    std::ofstream out(bad, std::ios::binary);
    out << "this is not a protobuf \x01\x02\x03";
  }
  OnnxDetectorOptions o;
  o.model = bad;
  auto d = MakeOnnxDetector(o);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().code, ErrorCode::kParse);
  EXPECT_NE(d.error().message.find(bad.string()), std::string::npos)
      << d.error().message;
  OnnxEmbedderOptions e;
  e.model = bad;
  auto m = MakeOnnxEmbedder(e);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find(bad.string()), std::string::npos);
  fs::remove(bad);
}

TEST(OnnxModels, AnEmbedderIsNotADetector) {
  REQUIRE_MODELS();
  // Its [1, 3] output has no class rows: the test run at load fails.
  OnnxDetectorOptions o = DetectorOptions("embedder.onnx");
  o.input_size = 16;
  auto d = MakeOnnxDetector(o);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("embedder.onnx"), std::string::npos)
      << d.error().message;
}

TEST(OnnxModels, OptionsValidationNamesTheField) {
  OnnxDetectorOptions d;
  d.model = "x.onnx";
  EXPECT_TRUE(d.Validate());
  d.input_size = 8;
  ASSERT_FALSE(d.Validate());
  EXPECT_NE(d.Validate().error().message.find("onnx_detector.input_size = 8"),
            std::string::npos);
  d.input_size = 640;
  d.nms_iou = 1.5;
  ASSERT_FALSE(d.Validate());
  EXPECT_NE(d.Validate().error().message.find("nms_iou"), std::string::npos);
  OnnxEmbedderOptions e;
  e.model = "x.onnx";
  EXPECT_TRUE(e.Validate());
  e.std = {0.2, 0.0, 0.2};
  ASSERT_FALSE(e.Validate());
  EXPECT_NE(e.Validate().error().message.find("onnx_embedder.std[1]"),
            std::string::npos);
  e.std = {1, 1};
  ASSERT_FALSE(e.Validate());
  EXPECT_NE(e.Validate().error().message.find("onnx_embedder.std"),
            std::string::npos);
}

TEST(OnnxEmbedder, OutputsTheNormalisedChannelMeans) {
  REQUIRE_MODELS();
  OnnxEmbedderOptions o;
  o.model = *Models() / "embedder.onnx";
  o.input_width = 8;
  o.input_height = 8;
  o.mean = {0, 0, 0};
  o.std = {1, 1, 1};
  auto embedder = MakeOnnxEmbedder(o);
  ASSERT_TRUE(embedder) << embedder.error().message;
  EXPECT_EQ((*embedder)->dim(), 3);
  EXPECT_EQ((*embedder)->name(), "onnx:embedder.onnx");
  // BGR (0, 0, 255) is RGB (1, 0, 0).
  auto red =
      (*embedder)->Embed(cv::Mat(30, 50, CV_8UC3, cv::Scalar(0, 0, 255)));
  ASSERT_TRUE(red) << red.error().message;
  ASSERT_EQ(red->size(), 3u);
  EXPECT_NEAR((*red)[0], 1.0, 1e-6);
  EXPECT_NEAR((*red)[1], 0.0, 1e-6);
  EXPECT_NEAR((*red)[2], 0.0, 1e-6);
  // RGB (0.4, 0.3, 0) → (0.8, 0.6, 0) after normalisation. 0.4·255 = 102.
  auto mixed =
      (*embedder)->Embed(cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 76.5, 102)));
  ASSERT_TRUE(mixed);
  // 76.5 rounds to 76 or 77 in 8 bits: tolerance 0.005.
  EXPECT_NEAR((*mixed)[0], 0.8, 5e-3);
  EXPECT_NEAR((*mixed)[1], 0.6, 5e-3);
  EXPECT_NEAR((*mixed)[2], 0.0, 1e-6);
}

TEST(OnnxEmbedder, ImageNetNormalisation) {
  REQUIRE_MODELS();
  OnnxEmbedderOptions o;  // ImageNet mean / std
  o.model = *Models() / "embedder.onnx";
  o.input_width = 8;
  o.input_height = 8;
  auto embedder = MakeOnnxEmbedder(o);
  ASSERT_TRUE(embedder) << embedder.error().message;
  auto e = (*embedder)->Embed(cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 255)));
  ASSERT_TRUE(e);
  const double r = (1 - 0.485) / 0.229, g = -0.456 / 0.224, b = -0.406 / 0.225;
  const double n = std::sqrt(r * r + g * g + b * b);
  EXPECT_NEAR((*e)[0], r / n, 1e-5);
  EXPECT_NEAR((*e)[1], g / n, 1e-5);
  EXPECT_NEAR((*e)[2], b / n, 1e-5);
}

TEST(OnnxEmbedder, ClsTokenOfATokenOutput) {
  REQUIRE_MODELS();
  OnnxEmbedderOptions o;
  o.model = *Models() / "embedder_tokens.onnx";
  o.input_width = 8;
  o.input_height = 8;
  o.mean = {0, 0, 0};
  o.std = {1, 1, 1};
  auto cls = MakeOnnxEmbedder(o);
  ASSERT_TRUE(cls) << cls.error().message;
  EXPECT_EQ((*cls)->dim(), 3);
  const cv::Mat green(8, 8, CV_8UC3, cv::Scalar(0, 255, 0));
  auto e = (*cls)->Embed(green);
  ASSERT_TRUE(e);
  EXPECT_NEAR((*e)[1], 1.0, 1e-6);
  // Without cls_token the whole [1, 2, 3] output: (0, 1, 0, 0, 0, 5) / √26.
  o.cls_token = false;
  auto all = MakeOnnxEmbedder(o);
  ASSERT_TRUE(all);
  EXPECT_EQ((*all)->dim(), 6);
  auto f = (*all)->Embed(green);
  ASSERT_TRUE(f);
  EXPECT_NEAR((*f)[1], 1 / std::sqrt(26.0), 1e-6);
  EXPECT_NEAR((*f)[5], 5 / std::sqrt(26.0), 1e-6);
}

TEST(CombineDetectors, ConcatenatesPassesInOrder) {
  REQUIRE_MODELS();
  std::vector<std::unique_ptr<Detector>> passes;
  OnnxDetectorOptions shelf = DetectorOptions("detector_v8.onnx");
  shelf.keep_classes = {1};
  OnnxDetectorOptions produce = DetectorOptions("detector_v5.onnx");
  produce.pass = DetectionPass::kProduce;
  produce.keep_classes = {0};
  passes.push_back(*MakeOnnxDetector(shelf));
  passes.push_back(*MakeOnnxDetector(produce));
  auto combined = CombineDetectors(std::move(passes));
  EXPECT_EQ(combined->name(), "onnx:detector_v8.onnx+onnx:detector_v5.onnx");
  auto d = combined->Detect(0, cv::Mat(64, 128, CV_8UC3));
  ASSERT_TRUE(d);
  ASSERT_EQ(d->size(), 3u);
  EXPECT_EQ((*d)[0].pass, DetectionPass::kShelf);
  EXPECT_EQ((*d)[0].box, cv::Rect2d(88, 12, 16, 8));
  EXPECT_EQ((*d)[1].pass, DetectionPass::kProduce);
  EXPECT_EQ((*d)[2].pass, DetectionPass::kProduce);
}

TEST(DetectionPassName, Names) {
  EXPECT_EQ(DetectionPassName(DetectionPass::kShelf), "shelf");
  EXPECT_EQ(DetectionPassName(DetectionPass::kProduce), "produce");
}

// ---------------------------------------------------------------------------
// The text encoder: TEXT_VOCAB of make_tiny_onnx.py; the tiny model's token
// t is (id, id², 1) times its mask (D = 3, L = 8), so a pooled vector is
// (Σ id, Σ id², n) over the n real tokens, [CLS] = 2 and [SEP] = 3 included.

const std::vector<std::string> kTextVocab = {"[PAD]",
                                             "[UNK]",
                                             "[CLS]",
                                             "[SEP]",
                                             "tata",
                                             "salt",
                                             "lent",
                                             "##il",
                                             "##s",
                                             ",",
                                             "laxmi",
                                             "##ils"};

TEST(WordPieceTokenizer, BasicTokensLowerCaseAndSplitPunctuation) {
  EXPECT_EQ(
      localize::WordPieceTokenizer::BasicTokens("Tata's  SALT,\tlaxmi\x01!"),
      (std::vector<std::string>{"tata", "'", "s", "salt", ",", "laxmi", "!"}));
  EXPECT_TRUE(localize::WordPieceTokenizer::BasicTokens(" \n ").empty());
}

TEST(WordPieceTokenizer, GreedyLongestMatchFirst) {
  auto t = localize::WordPieceTokenizer::FromTokens(kTextVocab, "vocab");
  ASSERT_TRUE(t) << t.error().message;
  // "lentils": lent + ##ils (longest), not lent + ##il + ##s.
  EXPECT_EQ(t->Pieces("lentils"), (std::vector<std::string>{"lent", "##ils"}));
  EXPECT_EQ(t->Pieces("lentil"), (std::vector<std::string>{"lent", "##il"}));
  // No complete split: the whole word is [UNK].
  EXPECT_EQ(t->Pieces("lentx salt"),
            (std::vector<std::string>{"[UNK]", "salt"}));
  EXPECT_EQ(t->Pieces(std::string(101, 'a')),
            (std::vector<std::string>{"[UNK]"}));
  int real = 0;
  EXPECT_EQ(t->Encode("Tata salt", 6, &real),
            (std::vector<int64_t>{2, 4, 5, 3, 0, 0}));
  EXPECT_EQ(real, 4);
  // Truncation keeps [CLS] ... [SEP] within max_length.
  EXPECT_EQ(t->Encode("tata salt tata salt", 4, &real),
            (std::vector<int64_t>{2, 4, 5, 3}));
}

TEST(WordPieceTokenizer, VocabularyErrorsNameTheFile) {
  auto missing = localize::WordPieceTokenizer::FromTokens(
      {"[PAD]", "[UNK]", "[CLS]"}, "v.txt");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("v.txt: the vocabulary has no [SEP]"),
            std::string::npos);
  auto dup = localize::WordPieceTokenizer::FromTokens(
      {"[PAD]", "[UNK]", "[CLS]", "[SEP]", "a", "a"}, "v.txt");
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().message.find("v.txt:6: duplicate token"),
            std::string::npos);
  EXPECT_FALSE(localize::WordPieceTokenizer::Load("/nonexistent/vocab.txt"));
}

void ExpectUnit(const std::vector<float>& e, std::vector<double> want) {
  double n = 0;
  for (double w : want) n += w * w;
  ASSERT_EQ(e.size(), want.size());
  for (size_t i = 0; i < e.size(); ++i)
    EXPECT_NEAR(e[i], want[i] / std::sqrt(n), 1e-6) << i;
}

TEST(OnnxTextEncoder, MeanPoolsTheLastHiddenStateOverRealTokens) {
  REQUIRE_MODELS();
  for (const char* model : {"text_encoder.onnx", "text_pooled.onnx"}) {
    SCOPED_TRACE(model);
    localize::OnnxTextEncoderOptions o;
    o.model = *Models() / model;
    o.max_length = 8;  // the tiny model's fixed L
    auto enc = localize::MakeOnnxTextEncoder(o);
    ASSERT_TRUE(enc) << enc.error().message;
    EXPECT_EQ((*enc)->dim(), 3);
    EXPECT_NE((*enc)->name().find("-d3-L8"), std::string::npos);
    std::vector<float> e(3);
    // [CLS] tata salt [SEP] = 2 4 5 3.
    (*enc)->Encode("Tata Salt", e);
    ExpectUnit(e, {14, 54, 4});
    // [CLS] lent ##ils , laxmi [SEP] = 2 6 11 9 10 3.
    (*enc)->Encode("lentils, laxmi", e);
    ExpectUnit(e, {41, 351, 6});
    (*enc)->Encode("xyz", e);  // [CLS] [UNK] [SEP] = 2 1 3
    ExpectUnit(e, {6, 14, 3});
    (*enc)->Encode("", e);  // nothing to encode
    EXPECT_EQ(e, std::vector<float>(3, 0.0f));
  }
}

TEST(OnnxTextEncoder, ErrorsNameTheFile) {
  localize::OnnxTextEncoderOptions o;
  o.model = "/nonexistent/model.onnx";
  auto e = localize::MakeOnnxTextEncoder(o);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("/nonexistent/model.onnx"),
            std::string::npos);
  REQUIRE_MODELS();
  o.model = *Models() / "embedder.onnx";  // an image model: wrong inputs
  o.max_length = 8;
  e = localize::MakeOnnxTextEncoder(o);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("embedder.onnx"), std::string::npos);
  o.model = *Models() / "text_encoder.onnx";
  o.vocab = *Models() / "missing_vocab.txt";
  e = localize::MakeOnnxTextEncoder(o);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("missing_vocab.txt"), std::string::npos);
}

}  // namespace
}  // namespace gist::semantic
