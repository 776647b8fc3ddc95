#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/generators/store_generator.h"
#include "gist/scenes/scene.h"

namespace gist::generators {
namespace {
namespace fs = std::filesystem;
using semantic::Detection;
using semantic::DetectionPass;

// A 24-frame ci-small capture spread over the walk, rendered once.
struct Rendered {
  fs::path root, capture_dir;
  std::vector<cv::Mat> rgb;  // per frame
  int frames = 0;
};

const Rendered& Small() {
  static const Rendered r = [] {
    Rendered out;
    out.root = fs::temp_directory_path() /
               ("gist_sim_detector_test_" + std::to_string(::getpid()));
    fs::remove_all(out.root);
    out.capture_dir = out.root / "capture";
    auto spec = LoadStoreSpec("ci-small");
    GIST_CHECK(spec.has_value(), "preset");
    auto store = GenerateStore(*spec, 2);
    GIST_CHECK(store.has_value(), "generate");
    GIST_CHECK(WriteStore(*store, out.root / "store").has_value(), "write");
    RenderOptions options;
    options.max_frames = 24;
    options.trajectory.frame_every = 30;
    options.trajectory.target_duration_s = 0;
    auto summary =
        RenderCapture(out.root / "store", out.capture_dir, options, 7);
    GIST_CHECK(summary.has_value(),
               summary.has_value() ? "" : summary.error().message);
    auto capture = capture::Capture::Open(out.capture_dir);
    GIST_CHECK(capture.has_value(), "open");
    out.frames = capture->size();
    for (int i = 0; i < out.frames; ++i) {
      auto rgb = capture->LoadRgb(i);
      GIST_CHECK(rgb.has_value(), "rgb");
      out.rgb.push_back(*rgb);
    }
    return out;
  }();
  return r;
}

// Ground truth of one frame, read by the test itself: per product instance,
// its visible pixels and mask bounding box.
struct TruthBox {
  int index = 0;
  int pixels = 0;
  cv::Rect2d box;
};

std::vector<std::string> Kinds(const fs::path& capture_dir) {
  auto j = ReadJsonFile((capture_dir / "ground_truth/instances.json").string());
  GIST_CHECK(j.has_value(), "instances.json");
  std::vector<std::string> kinds((*j)["instances"].size());
  for (const auto& e : (*j)["instances"])
    kinds[e["index"].get<size_t>()] = e["kind"].get<std::string>();
  return kinds;
}

std::vector<TruthBox> ProductsInFrame(const fs::path& capture_dir, int frame) {
  static const std::vector<std::string> kinds = Kinds(capture_dir);
  const cv::Mat ids = cv::imread((capture_dir / "ground_truth/instances" /
                                  (capture::FrameId(frame) + ".png"))
                                     .string(),
                                 cv::IMREAD_UNCHANGED);
  GIST_CHECK(ids.type() == CV_16UC1, "instance image");
  std::map<int, std::array<int, 5>> ext;  // count, u0, v0, u1, v1
  for (int v = 0; v < ids.rows; ++v) {
    for (int u = 0; u < ids.cols; ++u) {
      const int i = ids.at<uint16_t>(v, u);
      if (kinds[static_cast<size_t>(i)] != "product") continue;
      auto [it, fresh] = ext.try_emplace(i, std::array<int, 5>{0, u, v, u, v});
      auto& e = it->second;
      ++e[0];
      e[1] = std::min(e[1], u);
      e[2] = std::min(e[2], v);
      e[3] = std::max(e[3], u);
      e[4] = std::max(e[4], v);
    }
  }
  std::vector<TruthBox> out;
  for (const auto& [i, e] : ext) {
    out.push_back(
        {i, e[0], cv::Rect2d(e[1], e[2], e[3] - e[1] + 1, e[4] - e[2] + 1)});
  }
  return out;
}

double IoU(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0;
}

std::unique_ptr<semantic::Detector> Make(const SimulatedDetectorOptions& o,
                                         uint64_t seed,
                                         const fs::path& dir = {}) {
  auto d =
      MakeSimulatedDetector(dir.empty() ? Small().capture_dir : dir, o, seed);
  GIST_CHECK(d.has_value(), d.has_value() ? "" : d.error().message);
  return *std::move(d);
}

SimulatedDetectorOptions NoFalsePositives() {
  SimulatedDetectorOptions o;
  o.shelf.false_positives_per_frame = 0;
  o.produce.false_positives_per_frame = 0;
  return o;
}

bool Same(const std::vector<Detection>& a, const std::vector<Detection>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].box != b[i].box || a[i].confidence != b[i].confidence ||
        a[i].pass != b[i].pass)
      return false;
  }
  return true;
}

TEST(SimulatedDetectorOptions, DefaultsValidate) {
  EXPECT_TRUE(SimulatedDetectorOptions{}.Validate().has_value());
}

TEST(SimulatedDetectorOptions, JsonRoundTrip) {
  SimulatedDetectorOptions o;
  o.shelf.size_midpoint_px = 321;
  o.produce.max_strength = 0.5;
  o.box_jitter = 0.1;
  auto back = SimulatedDetectorOptionsFromJson(ToJson(o), "det");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto defaults =
      SimulatedDetectorOptionsFromJson(nlohmann::json::object(), "det");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(SimulatedDetectorOptions{}));
}

TEST(SimulatedDetectorOptions, UnknownKeysAreRejectedByName) {
  auto top = SimulatedDetectorOptionsFromJson({{"box_jiter", 0.1}}, "det");
  ASSERT_FALSE(top.has_value());
  EXPECT_NE(top.error().message.find("box_jiter"), std::string::npos)
      << top.error().message;
  auto nested = SimulatedDetectorOptionsFromJson(
      {{"shelf", {{"max_strenght", 0.5}}}}, "det");
  ASSERT_FALSE(nested.has_value());
  EXPECT_NE(nested.error().message.find("shelf.max_strenght"),
            std::string::npos)
      << nested.error().message;
}

TEST(SimulatedDetectorOptions, ValidateNamesTheField) {
  SimulatedDetectorOptions o;
  o.produce.size_scale_px = 0;
  auto s = o.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("produce.size_scale_px"), std::string::npos)
      << s.error().message;
  o = {};
  o.false_positive_max_side_px = 10;  // below the min side
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_NE(o.Validate().error().message.find("false_positive_max_side_px"),
            std::string::npos);
}

TEST(SimulatedDetector, MissingGroundTruthNamesTheFile) {
  const fs::path empty = Small().root / "empty";
  fs::create_directories(empty);
  auto d = MakeSimulatedDetector(empty, {}, 1);
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().code, ErrorCode::kNotFound);
  EXPECT_NE(d.error().message.find("poses.csv"), std::string::npos)
      << d.error().message;

  const fs::path partial = Small().root / "no_instances";
  fs::create_directories(partial / "ground_truth");
  fs::copy_file(Small().capture_dir / "ground_truth/poses.csv",
                partial / "ground_truth/poses.csv");
  d = MakeSimulatedDetector(partial, {}, 1);
  ASSERT_FALSE(d.has_value());
  EXPECT_NE(d.error().message.find("instances.json"), std::string::npos)
      << d.error().message;
}

TEST(SimulatedDetector, RejectsAWrongImageOrFrame) {
  auto d = Make({}, 1);
  auto small = d->Detect(0, cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(0)));
  ASSERT_FALSE(small.has_value());
  EXPECT_EQ(small.error().code, ErrorCode::kInvalidArgument);
  auto out_of_range = d->Detect(Small().frames, Small().rgb[0]);
  ASSERT_FALSE(out_of_range.has_value());
  EXPECT_NE(out_of_range.error().message.find("frame"), std::string::npos);
}

// Over 8 seeds × 24 frames: big instances (≥ 4000 visible pixels) are found
// far more often than tiny ones (≤ 150 px; the size midpoint is 500 px).
TEST(SimulatedDetector, RecallFallsWithVisibleArea) {
  const Rendered& r = Small();
  int big = 0, big_hit = 0, tiny = 0, tiny_hit = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    auto d = Make(NoFalsePositives(), seed);
    for (int f = 0; f < r.frames; ++f) {
      auto dets = d->Detect(f, r.rgb[static_cast<size_t>(f)]);
      ASSERT_TRUE(dets.has_value()) << dets.error().message;
      for (const TruthBox& t : ProductsInFrame(r.capture_dir, f)) {
        const bool hit =
            std::any_of(dets->begin(), dets->end(), [&](const Detection& x) {
              return IoU(x.box, t.box) >= 0.5;
            });
        if (t.pixels >= 4000) {
          ++big;
          big_hit += hit;
        } else if (t.pixels <= 150) {
          ++tiny;
          tiny_hit += hit;
        }
      }
    }
  }
  ASSERT_GT(big, 20);
  ASSERT_GT(tiny, 20);
  const double big_recall = double(big_hit) / big;
  const double tiny_recall = double(tiny_hit) / tiny;
  std::printf("recall: big %.3f (%d), tiny %.3f (%d)\n",
              big_recall,
              big,
              tiny_recall,
              tiny);
  EXPECT_GT(big_recall, 0.5);
  EXPECT_LT(tiny_recall, 0.1);
  EXPECT_GT(big_recall, tiny_recall + 0.4);
}

TEST(SimulatedDetector, ReturnsOnlyConfidencesAtOrAboveTheThreshold) {
  const Rendered& r = Small();
  SimulatedDetectorOptions low, high;
  high.confidence_threshold = 0.7;
  auto d_low = Make(low, 3), d_high = Make(high, 3);
  size_t n_low = 0, n_high = 0;
  for (int f = 0; f < r.frames; ++f) {
    auto a = d_low->Detect(f, r.rgb[static_cast<size_t>(f)]);
    auto b = d_high->Detect(f, r.rgb[static_cast<size_t>(f)]);
    ASSERT_TRUE(a.has_value() && b.has_value());
    for (const Detection& x : *a) {
      EXPECT_GE(x.confidence, 0.25);
      EXPECT_LE(x.confidence, 1.0);
      EXPECT_GE(x.box.x, 0);
      EXPECT_LE(x.box.x + x.box.width, r.rgb[0].cols);
    }
    for (const Detection& x : *b) EXPECT_GE(x.confidence, 0.7);
    n_low += a->size();
    n_high += b->size();
  }
  EXPECT_GT(n_low, 0u);
  EXPECT_LT(n_high, n_low);
}

TEST(SimulatedDetector, SameSeedSameBoxesInAnyOrderOrThread) {
  const Rendered& r = Small();
  auto d = Make({}, 11);
  std::vector<std::vector<Detection>> forward(static_cast<size_t>(r.frames));
  for (int f = 0; f < r.frames; ++f) {
    auto x = d->Detect(f, r.rgb[static_cast<size_t>(f)]);
    ASSERT_TRUE(x.has_value());
    forward[static_cast<size_t>(f)] = *x;
  }
  // Another detector with the same seed, frames in reverse over 4 threads.
  auto d2 = Make({}, 11);
  std::vector<std::vector<Detection>> threaded(static_cast<size_t>(r.frames));
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t) {
    pool.emplace_back([&, t] {
      for (int f = r.frames - 1 - t; f >= 0; f -= 4) {
        auto x = d2->Detect(f, r.rgb[static_cast<size_t>(f)]);
        if (x) threaded[static_cast<size_t>(f)] = *x;
      }
    });
  }
  for (auto& t : pool) t.join();
  size_t total = 0;
  for (int f = 0; f < r.frames; ++f) {
    EXPECT_TRUE(
        Same(forward[static_cast<size_t>(f)], threaded[static_cast<size_t>(f)]))
        << "frame " << f;
    total += forward[static_cast<size_t>(f)].size();
  }
  EXPECT_GT(total, 0u);
  // Another seed moves the boxes somewhere.
  auto d3 = Make({}, 12);
  bool differs = false;
  for (int f = 0; f < r.frames && !differs; ++f) {
    differs = !Same(forward[static_cast<size_t>(f)],
                    *d3->Detect(f, r.rgb[static_cast<size_t>(f)]));
  }
  EXPECT_TRUE(differs);
}

TEST(SimulatedDetector, FalsePositivesAtTheirRateAndNoneAtZero) {
  const Rendered& r = Small();
  // No true detections (strength 0) so every box is a false positive.
  SimulatedDetectorOptions o;
  o.shelf.max_strength = 0;
  o.produce.max_strength = 0;
  o.shelf.false_positives_per_frame = 3;
  o.produce.false_positives_per_frame = 0;
  o.false_positive_confidence = 0.5;
  auto d = Make(o, 5);
  o.shelf.false_positives_per_frame = 0;
  auto none = Make(o, 5);
  size_t n = 0;
  for (int f = 0; f < r.frames; ++f) {
    auto a = d->Detect(f, r.rgb[static_cast<size_t>(f)]);
    auto b = none->Detect(f, r.rgb[static_cast<size_t>(f)]);
    ASSERT_TRUE(a.has_value() && b.has_value());
    EXPECT_TRUE(b->empty()) << "frame " << f;
    for (const Detection& x : *a) {
      EXPECT_EQ(x.pass, DetectionPass::kShelf);
      EXPECT_GE(x.box.width, 1);
      EXPECT_LE(x.box.width, 160 * 1.27 + 1);  // max side × sqrt(1.6)
    }
    n += a->size();
  }
  // Expected ≈ 24 × 3 × P(score ≥ 0.25) ≈ 24 × 3 × 0.97; allow wide slack.
  EXPECT_GT(n, 30u);
  EXPECT_LT(n, 120u);
}

// ci-small stocks almost no loose produce, so a copy of the capture declares
// every SKU of the most stocked categories loose: those instances must then
// come only from the produce pass, and everything else only from the shelf.
TEST(SimulatedDetector, LooseProduceOnlyInTheProducePass) {
  const Rendered& r = Small();
  const fs::path copy = r.root / "loose_copy";
  fs::remove_all(copy);
  fs::create_directories(copy);
  fs::copy(r.capture_dir, copy, fs::copy_options::recursive);
  const fs::path cat_path = copy / "ground_truth/catalogue.json";
  auto cat = ReadJsonFile(cat_path.string());
  ASSERT_TRUE(cat.has_value());
  std::set<std::string> loose_skus;
  for (auto& sku : (*cat)["skus"]) {
    const std::string c = sku["category"];
    if (c == "spice_mixes" || c == "ground_spices" || c == "namkeen") {
      sku["packaging"] = "loose";
      loose_skus.insert(sku["id"].get<std::string>());
    }
  }
  std::ofstream(cat_path) << cat->dump(1);
  auto scene = scenes::ReadScene(copy / "ground_truth/scene.json");
  ASSERT_TRUE(scene.has_value());
  const std::vector<std::string> kinds = Kinds(copy);

  SimulatedDetectorOptions o = NoFalsePositives();
  o.produce = o.shelf;  // same recall, so both passes fire as often
  o.produce.false_positives_per_frame = 0;
  auto made = MakeSimulatedDetector(copy, o, 2);
  ASSERT_TRUE(made.has_value()) << made.error().message;
  int produce = 0, shelf = 0;
  for (int f = 0; f < r.frames; ++f) {
    auto dets = (*made)->Detect(f, r.rgb[static_cast<size_t>(f)]);
    ASSERT_TRUE(dets.has_value()) << dets.error().message;
    const auto truth = ProductsInFrame(r.capture_dir, f);
    for (const Detection& x : *dets) {
      // The instance whose mask box matches best.
      const TruthBox* best = nullptr;
      for (const TruthBox& t : truth) {
        if (best == nullptr || IoU(x.box, t.box) > IoU(x.box, best->box))
          best = &t;
      }
      ASSERT_NE(best, nullptr);
      if (IoU(x.box, best->box) < 0.5) continue;  // ambiguous jitter
      const auto& p = scene->placements[static_cast<size_t>(best->index - 1)];
      const bool loose = loose_skus.count(p.sku_id) > 0;
      EXPECT_EQ(x.pass, loose ? DetectionPass::kProduce : DetectionPass::kShelf)
          << "frame " << f << " " << p.sku_id;
      (x.pass == DetectionPass::kProduce ? produce : shelf)++;
    }
  }
  EXPECT_GT(produce, 0);
  EXPECT_GT(shelf, 0);
}

}  // namespace
}  // namespace gist::generators
