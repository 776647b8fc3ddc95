#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/generators/capture_renderer.h"
#include "gist/generators/simulated_sensors.h"
#include "gist/generators/store_generator.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators {
namespace {
namespace fs = std::filesystem;
using semantic::Crop;
using semantic::ProductLabel;

// A 16-frame ci-small capture, rendered once; the test cells are the mask
// boxes of the larger product instances (the ground truth under each known).
struct Fixture {
  fs::path root, capture_dir;
  scenes::Scene scene;
  scenes::Catalogue catalogue;
  std::vector<Crop> products;     // one per large product instance
  std::vector<std::string> skus;  // parallel: the true SKU id
  std::vector<Crop> background;   // boxes without a product pixel
};

const Fixture& Small() {
  static const Fixture r = [] {
    Fixture out;
    out.root = fs::temp_directory_path() /
               ("gist_sim_labeler_test_" + std::to_string(::getpid()));
    fs::remove_all(out.root);
    out.capture_dir = out.root / "capture";
    auto spec = LoadStoreSpec("ci-small");
    GIST_CHECK(spec.has_value(), "preset");
    auto store = GenerateStore(*spec, 3);
    GIST_CHECK(store.has_value(), "generate");
    GIST_CHECK(WriteStore(*store, out.root / "store").has_value(), "write");
    RenderOptions options;
    options.max_frames = 16;
    options.trajectory.frame_every = 40;
    options.trajectory.target_duration_s = 0;
    auto summary =
        RenderCapture(out.root / "store", out.capture_dir, options, 9);
    GIST_CHECK(summary.has_value(),
               summary.has_value() ? "" : summary.error().message);
    out.scene = store->scene;
    out.catalogue = store->catalogue;
    auto j = ReadJsonFile(
        (out.capture_dir / "ground_truth/instances.json").string());
    GIST_CHECK(j.has_value(), "instances.json");
    std::vector<std::string> kinds((*j)["instances"].size());
    for (const auto& e : (*j)["instances"])
      kinds[e["index"].get<size_t>()] = e["kind"].get<std::string>();
    for (int f = 0; f < options.max_frames; ++f) {
      const cv::Mat ids =
          cv::imread((out.capture_dir / "ground_truth/instances" /
                      (capture::FrameId(f) + ".png"))
                         .string(),
                     cv::IMREAD_UNCHANGED);
      GIST_CHECK(ids.type() == CV_16UC1, "instance image");
      std::map<int, cv::Rect> boxes;
      std::map<int, int> counts;
      cv::Mat product(ids.size(), CV_8U, cv::Scalar(0));
      for (int v = 0; v < ids.rows; ++v) {
        for (int u = 0; u < ids.cols; ++u) {
          const int i = ids.at<uint16_t>(v, u);
          if (kinds[static_cast<size_t>(i)] != "product") continue;
          product.at<uint8_t>(v, u) = 1;
          ++counts[i];
          auto [it, fresh] = boxes.try_emplace(i, cv::Rect(u, v, 1, 1));
          if (!fresh) it->second |= cv::Rect(u, v, 1, 1);
        }
      }
      int k = 0;
      for (const auto& [i, box] : boxes) {
        // Mostly covered by its own pixels: the majority is unambiguous.
        if (counts[i] < 3000 || counts[i] < 0.5 * box.area()) continue;
        Crop c;
        c.frame = f;
        c.detection = k++;
        c.box = box;
        c.detection_box = cv::Rect2d(box);
        c.sharpness = 500;
        out.products.push_back(c);
        out.skus.push_back(
            out.scene.placements[static_cast<size_t>(i - 1)].sku_id);
      }
      // 48-pixel windows on a grid with no product pixel at all.
      for (int v = 0; v + 48 <= ids.rows; v += 96) {
        for (int u = 0; u + 48 <= ids.cols; u += 96) {
          const cv::Rect w(u, v, 48, 48);
          if (cv::countNonZero(product(w)) > 0) continue;
          Crop c;
          c.frame = f;
          c.detection = k++;
          c.box = w;
          c.detection_box = cv::Rect2d(w);
          c.sharpness = 500;
          out.background.push_back(c);
        }
      }
    }
    return out;
  }();
  return r;
}

std::string Lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The name without the decorations the labeller may add: " (packaging)" and
// " <size>".
std::string Core(const std::string& name, const scenes::Sku& sku) {
  std::string s = Lower(name);
  if (!s.empty() && s.back() == ')') {
    const size_t open = s.rfind(" (");
    if (open != std::string::npos) s.resize(open);
  }
  std::string size(1, ' ');
  size.append(Lower(sku.size));
  if (s.size() > size.size() && s.ends_with(size))
    s.resize(s.size() - size.size());
  return s;
}

semantic::LabelRequest Request(const std::vector<Crop>& crops,
                               semantic::Mosaic* mosaic) {
  semantic::LabelRequest req;
  mosaic->crops.clear();
  for (size_t i = 0; i < crops.size(); ++i) {
    req.cells.push_back(&crops[i]);
    mosaic->crops.push_back(static_cast<int>(i));
  }
  req.mosaic = mosaic;
  return req;
}

std::unique_ptr<semantic::Labeler> Make(const SimulatedLabelerOptions& o,
                                        uint64_t seed) {
  auto l = MakeSimulatedLabeler(Small().capture_dir, o, seed);
  GIST_CHECK(l.has_value(), l.has_value() ? "" : l.error().message);
  return *std::move(l);
}

std::vector<ProductLabel> LabelAll(semantic::Labeler& labeler,
                                   const std::vector<Crop>& crops) {
  std::vector<ProductLabel> out;
  for (size_t at = 0; at < crops.size(); at += 25) {
    const std::vector<Crop> chunk(
        crops.begin() + static_cast<long>(at),
        crops.begin() + static_cast<long>(std::min(crops.size(), at + 25)));
    semantic::Mosaic mosaic;
    auto labels = labeler.Label(Request(chunk, &mosaic));
    GIST_CHECK(labels.has_value(),
               labels.has_value() ? "" : labels.error().message);
    GIST_CHECK(labels->size() == chunk.size(), "one label per cell");
    out.insert(out.end(), labels->begin(), labels->end());
  }
  return out;
}

TEST(SimulatedLabelerOptions, DefaultsValidateAndRoundTrip) {
  SimulatedLabelerOptions o;
  EXPECT_TRUE(o.Validate().has_value());
  o.accuracy = 0.7;
  auto back = SimulatedLabelerOptionsFromJson(ToJson(o), "labeler");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
}

TEST(SimulatedLabelerOptions, UnknownKeyAndBadRangeNameTheField) {
  auto unknown = SimulatedLabelerOptionsFromJson({{"acuracy", 0.5}}, "labeler");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("acuracy"), std::string::npos);
  auto range = SimulatedLabelerOptionsFromJson({{"accuracy", 1.5}}, "labeler");
  ASSERT_FALSE(range.has_value());
  EXPECT_NE(range.error().message.find("accuracy"), std::string::npos)
      << range.error().message;
}

TEST(SimulatedLabeler, MissingGroundTruthNamesTheFile) {
  const fs::path dir = Small().root / "no_catalogue";
  fs::create_directories(dir / "ground_truth");
  for (const char* f : {"instances.json", "scene.json"})
    fs::copy_file(Small().capture_dir / "ground_truth" / f,
                  dir / "ground_truth" / f,
                  fs::copy_options::overwrite_existing);
  auto l = MakeSimulatedLabeler(dir, {}, 1);
  ASSERT_FALSE(l.has_value());
  EXPECT_EQ(l.error().code, ErrorCode::kNotFound);
  EXPECT_NE(l.error().message.find("catalogue.json"), std::string::npos)
      << l.error().message;
  // A crop of a frame whose instance image is missing names the image.
  auto good = Make({}, 1);
  Crop c = Small().products.front();
  c.frame = 999;
  semantic::LabelRequest req;
  req.cells = {&c};
  auto labels = good->Label(req);
  ASSERT_FALSE(labels.has_value());
  EXPECT_NE(labels.error().message.find("000999.png"), std::string::npos)
      << labels.error().message;
}

TEST(SimulatedLabeler, PerfectAccuracyNamesTheTrueProduct) {
  const Fixture& r = Small();
  ASSERT_GT(r.products.size(), 20u);
  SimulatedLabelerOptions o;
  o.accuracy = 1;
  auto labeler = Make(o, 4);
  const auto labels = LabelAll(*labeler, r.products);
  for (size_t i = 0; i < labels.size(); ++i) {
    const scenes::Sku* sku = r.catalogue.Find(r.skus[i]);
    ASSERT_NE(sku, nullptr);
    EXPECT_TRUE(labels[i].is_product);
    EXPECT_EQ(Core(labels[i].name, *sku), Lower(sku->name)) << labels[i].name;
    EXPECT_EQ(Lower(labels[i].brand), Lower(sku->brand));
    EXPECT_FALSE(labels[i].category.empty());
    EXPECT_FALSE(labels[i].packaging.empty());
  }
  EXPECT_EQ(labeler->calls(), static_cast<int>((r.products.size() + 24) / 25));
}

TEST(SimulatedLabeler, ZeroAccuracyNeverNamesTheTrueProduct) {
  const Fixture& r = Small();
  SimulatedLabelerOptions o;
  o.accuracy = 0;
  auto labeler = Make(o, 4);
  const auto labels = LabelAll(*labeler, r.products);
  int named = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    const scenes::Sku* sku = r.catalogue.Find(r.skus[i]);
    EXPECT_NE(Core(labels[i].name, *sku), Lower(sku->name)) << labels[i].name;
    named += !labels[i].name.empty();
  }
  EXPECT_GT(named, 0);  // look-alikes and brand guesses, not only blanks
}

TEST(SimulatedLabeler, CategoriesComeInSeveralSpellings) {
  const Fixture& r = Small();
  SimulatedLabelerOptions o;
  o.accuracy = 1;
  std::map<std::string, std::set<std::string>> spellings;  // category id → text
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    auto labeler = Make(o, seed);
    const auto labels = LabelAll(*labeler, r.products);
    for (size_t i = 0; i < labels.size(); ++i)
      spellings[r.catalogue.Find(r.skus[i])->category].insert(
          labels[i].category);
  }
  size_t most = 0;
  for (const auto& [id, set] : spellings) most = std::max(most, set.size());
  EXPECT_GE(most, 3u);
  // Never a catalogue id spelled as such when it has an underscore.
  for (const auto& [id, set] : spellings) {
    if (id.find('_') != std::string::npos) {
      EXPECT_EQ(set.count(id), 0u) << id;
    }
  }
}

TEST(SimulatedLabeler, BackgroundCellsAreMostlyNotProducts) {
  const Fixture& r = Small();
  ASSERT_GT(r.background.size(), 10u);
  SimulatedLabelerOptions all_rejected;
  all_rejected.background_rejection = 1;
  for (const ProductLabel& l : LabelAll(*Make(all_rejected, 2), r.background))
    EXPECT_FALSE(l.is_product);
  SimulatedLabelerOptions none_rejected;
  none_rejected.background_rejection = 0;
  for (const ProductLabel& l :
       LabelAll(*Make(none_rejected, 2), r.background)) {
    EXPECT_TRUE(l.is_product);  // hallucinated
    EXPECT_FALSE(l.name.empty());
  }
}

TEST(SimulatedLabeler, BlurFlagFollowsSharpness) {
  const Fixture& r = Small();
  SimulatedLabelerOptions o;
  o.blur_flip_probability = 0;
  o.blur_threshold = 60;
  std::vector<Crop> crops(
      r.products.begin(),
      r.products.begin() + std::min<long>(10, r.products.size()));
  for (size_t i = 0; i < crops.size(); ++i)
    crops[i].sharpness = i % 2 ? 10 : 200;
  const auto labels = LabelAll(*Make(o, 1), crops);
  for (size_t i = 0; i < labels.size(); ++i)
    EXPECT_EQ(labels[i].blurry, i % 2 == 1) << i;
}

TEST(SimulatedLabeler, DeterministicPerCellWhateverTheOrder) {
  const Fixture& r = Small();
  const auto forward = LabelAll(*Make({}, 8), r.products);
  std::vector<Crop> reversed(r.products.rbegin(), r.products.rend());
  const auto backward = LabelAll(*Make({}, 8), reversed);
  ASSERT_EQ(forward.size(), backward.size());
  bool any_difference_to_other_seed = false;
  const auto other = LabelAll(*Make({}, 9), r.products);
  for (size_t i = 0; i < forward.size(); ++i) {
    const ProductLabel& a = forward[i];
    const ProductLabel& b = backward[forward.size() - 1 - i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.brand, b.brand);
    EXPECT_EQ(a.category, b.category);
    EXPECT_EQ(a.packaging, b.packaging);
    EXPECT_EQ(a.blurry, b.blurry);
    any_difference_to_other_seed |= a.category != other[i].category;
  }
  EXPECT_TRUE(any_difference_to_other_seed);
}

TEST(SimulatedLabeler, RejectsAMismatchedRequest) {
  const Fixture& r = Small();
  auto labeler = Make({}, 1);
  semantic::Mosaic mosaic;
  mosaic.crops = {0, 1};
  semantic::LabelRequest req;
  req.mosaic = &mosaic;
  req.cells = {&r.products[0]};
  auto labels = labeler->Label(req);
  ASSERT_FALSE(labels.has_value());
  EXPECT_EQ(labels.error().code, ErrorCode::kInvalidArgument);
  req.cells = {&r.products[0], nullptr};
  EXPECT_FALSE(labeler->Label(req).has_value());
  EXPECT_EQ(labeler->calls(), 0);
}

}  // namespace
}  // namespace gist::generators
