#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

#include "gist/capture/capture.h"
#include "gist/common/json_reader.h"
#include "gist/common/random.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_sensors.h"
#include "simulated_sensors_internal.h"

namespace gist::generators {
namespace {
namespace fs = std::filesystem;
using internal::InstanceKind;
using Options = SimulatedLabelerOptions;

std::string Lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Upper(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

uint64_t BoxKey(const cv::Rect2d& box) {
  // Millipixel resolution: equal boxes from different runs hash alike.
  uint64_t h = 0xcbf29ce484222325ull;
  for (double v : {box.x, box.y, box.width, box.height}) {
    const auto q = static_cast<int64_t>(std::llround(v * 1000.0));
    h = (h ^ static_cast<uint64_t>(q)) * 0x100000001b3ull;
    h ^= h >> 29;
  }
  return h;
}

int ColorDistance(const scenes::Rgb& a, const scenes::Rgb& b) {
  int d = 0;
  for (int i = 0; i < 3; ++i) d += std::abs(int(a[i]) - int(b[i]));
  return d;
}

// What lies under a crop's box (TruthUnder) depends only on the capture's
// instance image and the minimum product fraction, not on the labeller's
// accuracy or seed: labellers made again on the same capture (the scoring's
// labeller-accuracy sensitivity makes three) reuse it instead of decoding
// the instance images again. Values are catalogue indices, −1 for none.
class TruthUnderMemo {
 public:
  // (instance image path, its size and modification time, box, fraction):
  // a capture rendered again in the same place is not mistaken for the old.
  using Key = std::tuple<std::string, uintmax_t, int64_t, uint64_t, double>;
  static bool MakeKey(const fs::path& image,
                      const cv::Rect2d& box,
                      double fraction,
                      Key* key) {
    std::error_code ec;
    const uintmax_t size = fs::file_size(image, ec);
    if (ec) return false;
    const auto mtime = fs::last_write_time(image, ec);
    if (ec) return false;
    *key = {image.string(),
            size,
            static_cast<int64_t>(mtime.time_since_epoch().count()),
            BoxKey(box),
            fraction};
    return true;
  }
  static TruthUnderMemo& Get() {
    static TruthUnderMemo* m = new TruthUnderMemo();
    return *m;
  }
  bool Find(const Key& k, int* value) {
    std::lock_guard lock(mu_);
    auto it = map_.find(k);
    if (it == map_.end()) return false;
    *value = it->second;
    return true;
  }
  void Put(const Key& k, int value) {
    std::lock_guard lock(mu_);
    map_.emplace(k, value);
  }

 private:
  std::mutex mu_;
  std::map<Key, int> map_;
};

class SimulatedLabeler final : public semantic::Labeler {
 public:
  SimulatedLabeler(std::unique_ptr<internal::SensorGroundTruth> truth,
                   Options options,
                   uint64_t seed)
      : truth_(std::move(truth)), options_(options), seed_(seed) {}

  std::string name() const override { return "simulated"; }
  int calls() const override { return calls_; }

  Result<std::vector<semantic::ProductLabel>> Label(
      const semantic::LabelRequest& request) override {
    if (request.mosaic != nullptr &&
        request.cells.size() != request.mosaic->crops.size()) {
      return InvalidArgument(
          StrFormat("simulated labeller: %zu cells for a mosaic of %zu crops",
                    request.cells.size(),
                    request.mosaic->crops.size()));
    }
    std::map<int, cv::Mat> images;
    std::vector<int> counts(truth_->instances.size(), 0);
    std::vector<semantic::ProductLabel> labels;
    labels.reserve(request.cells.size());
    for (size_t c = 0; c < request.cells.size(); ++c) {
      const semantic::Crop* crop = request.cells[c];
      if (crop == nullptr)
        return InvalidArgument(
            StrFormat("simulated labeller: cell %zu has no crop", c));
      TruthUnderMemo::Key key;
      const bool keyed = TruthUnderMemo::MakeKey(
          truth_->image_folder / (capture::FrameId(crop->frame) + ".png"),
          crop->detection_box,
          options_.min_product_fraction,
          &key);
      int index = -1;
      if (!keyed || !TruthUnderMemo::Get().Find(key, &index)) {
        auto it = images.find(crop->frame);
        if (it == images.end()) {
          GIST_ASSIGN_OR_RETURN(
              cv::Mat ids, internal::LoadInstanceImage(*truth_, crop->frame));
          it = images.emplace(crop->frame, std::move(ids)).first;
        }
        const scenes::Sku* under =
            TruthUnder(crop->detection_box, it->second, counts);
        index = under == nullptr
                    ? -1
                    : static_cast<int>(under - truth_->catalogue.skus.data());
        if (keyed) TruthUnderMemo::Get().Put(key, index);
      }
      labels.push_back(LabelCell(
          *crop, index < 0 ? nullptr : &truth_->catalogue.skus[index]));
    }
    ++calls_;
    return labels;
  }

 private:
  // The product placement covering most of the box, or nullptr.
  const scenes::Sku* TruthUnder(const cv::Rect2d& box,
                                const cv::Mat& ids,
                                std::vector<int>& counts) const {
    const int u0 = std::clamp(static_cast<int>(std::floor(box.x)), 0, ids.cols);
    const int v0 = std::clamp(static_cast<int>(std::floor(box.y)), 0, ids.rows);
    const int u1 =
        std::clamp(static_cast<int>(std::ceil(box.x + box.width)), 0, ids.cols);
    const int v1 = std::clamp(
        static_cast<int>(std::ceil(box.y + box.height)), 0, ids.rows);
    const int area = (u1 - u0) * (v1 - v0);
    if (area <= 0) return nullptr;
    std::vector<uint16_t> touched;
    for (int v = v0; v < v1; ++v) {
      const uint16_t* row = ids.ptr<uint16_t>(v);
      for (int u = u0; u < u1; ++u) {
        if (truth_->instances[row[u]].kind != InstanceKind::kProduct) continue;
        if (counts[row[u]]++ == 0) touched.push_back(row[u]);
      }
    }
    uint16_t best = 0;
    int best_count = 0;
    for (uint16_t i : touched) {
      if (counts[i] > best_count || (counts[i] == best_count && i < best)) {
        best = i;
        best_count = counts[i];
      }
      counts[i] = 0;
    }
    if (best_count == 0 || best_count < options_.min_product_fraction * area)
      return nullptr;
    return truth_->instances[best].sku;
  }

  // Another product that looks like `sku` and has another name, or nullptr.
  const scenes::Sku* LookAlike(const scenes::Sku& sku, Rng& rng) const {
    const std::string name = Lower(sku.name);
    std::vector<const scenes::Sku*> family, category;
    std::vector<std::pair<int, const scenes::Sku*>> colour;
    for (const scenes::Sku& s : truth_->catalogue.skus) {
      if (Lower(s.name) == name) continue;
      if (!sku.look_alike_family.empty() &&
          s.look_alike_family == sku.look_alike_family) {
        family.push_back(&s);
      }
      if (s.packaging != sku.packaging) continue;
      if (s.category == sku.category) category.push_back(&s);
      colour.emplace_back(ColorDistance(s.base_color, sku.base_color), &s);
    }
    auto pick = [&](const std::vector<const scenes::Sku*>& v) {
      return v[static_cast<size_t>(
          rng.UniformInt(0, static_cast<int64_t>(v.size()) - 1))];
    };
    if (!family.empty()) return pick(family);
    if (!category.empty()) return pick(category);
    if (colour.empty()) return nullptr;
    // One of the three nearest in colour (stable: catalogue order on ties).
    std::stable_sort(colour.begin(), colour.end(), [](auto& a, auto& b) {
      return a.first < b.first;
    });
    const size_t n = std::min<size_t>(3, colour.size());
    return colour[static_cast<size_t>(
                      rng.UniformInt(0, static_cast<int64_t>(n) - 1))]
        .second;
  }

  semantic::ProductLabel Full(const scenes::Sku& sku, Rng& rng) const {
    semantic::ProductLabel l;
    l.name = sku.name;
    if (rng.Bernoulli(0.1)) l.name = Lower(l.name);
    if (!sku.size.empty() && rng.Bernoulli(options_.name_size_probability))
      l.name += " " + sku.size;
    if (rng.Bernoulli(options_.name_packaging_probability))
      l.name += " (" + internal::SpellPackaging(sku.packaging, rng) + ")";
    l.brand = sku.brand;
    if (rng.Bernoulli(options_.brand_upper_case_probability))
      l.brand = Upper(l.brand);
    l.packaging = internal::SpellPackaging(sku.packaging, rng);
    l.category = internal::SpellCategory(sku.category, rng);
    return l;
  }

  semantic::ProductLabel Partial(const scenes::Sku& sku, Rng& rng) const {
    semantic::ProductLabel l;
    l.packaging = internal::SpellPackaging(sku.packaging, rng);
    l.category = internal::SpellCategory(sku.category, rng);
    if (!sku.brand.empty() && rng.Bernoulli(options_.brand_only_probability)) {
      l.brand = rng.Bernoulli(options_.brand_upper_case_probability)
                    ? Upper(sku.brand)
                    : sku.brand;
      if (rng.Bernoulli(0.5)) {
        l.name =
            sku.brand + " " + internal::GenericProductWord(sku.category, rng);
        if (Lower(l.name) == Lower(sku.name)) l.name.clear();
      }
    }
    return l;
  }

  // `truth`: the product under the crop's box (TruthUnder), or nullptr.
  semantic::ProductLabel LabelCell(const semantic::Crop& crop,
                                   const scenes::Sku* truth) const {
    const Rng cell = Rng(seed_)
                         .Fork(static_cast<uint64_t>(crop.frame))
                         .Fork(BoxKey(crop.detection_box));
    Rng answer = cell.Fork("answer");
    Rng words = cell.Fork("words");
    Rng blur = cell.Fork("blur");
    semantic::ProductLabel label;
    if (truth == nullptr) {
      const auto& skus = truth_->catalogue.skus;
      if (answer.Bernoulli(options_.background_rejection) || skus.empty()) {
        label.is_product = false;
      } else {
        const scenes::Sku& invented = skus[static_cast<size_t>(
            answer.UniformInt(0, static_cast<int64_t>(skus.size()) - 1))];
        label = Full(invented, words);
      }
    } else if (answer.Bernoulli(options_.accuracy)) {
      label = Full(*truth, words);
    } else {
      const scenes::Sku* other =
          answer.Bernoulli(options_.look_alike_probability)
              ? LookAlike(*truth, answer)
              : nullptr;
      label = other != nullptr ? Full(*other, words) : Partial(*truth, words);
    }
    label.blurry = crop.sharpness < options_.blur_threshold;
    if (blur.Bernoulli(options_.blur_flip_probability))
      label.blurry = !label.blurry;
    return label;
  }

  std::unique_ptr<internal::SensorGroundTruth> truth_;
  Options options_;
  uint64_t seed_;
  int calls_ = 0;
};

Status CheckRange(std::string_view field,
                  double v,
                  double lo,
                  double hi,
                  bool open_lo = false) {
  if (std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi) return Ok();
  return InvalidArgument(
      StrFormat("SimulatedLabelerOptions::%.*s = %g: must be in %c%g, %g]",
                static_cast<int>(field.size()),
                field.data(),
                v,
                open_lo ? '(' : '[',
                lo,
                hi));
}

}  // namespace

Status SimulatedLabelerOptions::Validate() const {
  GIST_RETURN_IF_ERROR(CheckRange("accuracy", accuracy, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("look_alike_probability", look_alike_probability, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("brand_only_probability", brand_only_probability, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("background_rejection", background_rejection, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("min_product_fraction", min_product_fraction, 0, 1, true));
  GIST_RETURN_IF_ERROR(CheckRange("blur_threshold", blur_threshold, 0, 1e6));
  GIST_RETURN_IF_ERROR(
      CheckRange("blur_flip_probability", blur_flip_probability, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckRange("name_size_probability", name_size_probability, 0, 1));
  GIST_RETURN_IF_ERROR(CheckRange(
      "name_packaging_probability", name_packaging_probability, 0, 1));
  GIST_RETURN_IF_ERROR(CheckRange(
      "brand_upper_case_probability", brand_upper_case_probability, 0, 1));
  return Ok();
}

nlohmann::json ToJson(const SimulatedLabelerOptions& o) {
  return {{"accuracy", o.accuracy},
          {"look_alike_probability", o.look_alike_probability},
          {"brand_only_probability", o.brand_only_probability},
          {"background_rejection", o.background_rejection},
          {"min_product_fraction", o.min_product_fraction},
          {"blur_threshold", o.blur_threshold},
          {"blur_flip_probability", o.blur_flip_probability},
          {"name_size_probability", o.name_size_probability},
          {"name_packaging_probability", o.name_packaging_probability},
          {"brand_upper_case_probability", o.brand_upper_case_probability}};
}

Result<SimulatedLabelerOptions> SimulatedLabelerOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  SimulatedLabelerOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("accuracy", o.accuracy);
  r.Optional("look_alike_probability", o.look_alike_probability);
  r.Optional("brand_only_probability", o.brand_only_probability);
  r.Optional("background_rejection", o.background_rejection);
  r.Optional("min_product_fraction", o.min_product_fraction);
  r.Optional("blur_threshold", o.blur_threshold);
  r.Optional("blur_flip_probability", o.blur_flip_probability);
  r.Optional("name_size_probability", o.name_size_probability);
  r.Optional("name_packaging_probability", o.name_packaging_probability);
  r.Optional("brand_upper_case_probability", o.brand_upper_case_probability);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return std::unexpected(s.error().WithContext(source));
  return o;
}

Result<std::unique_ptr<semantic::Labeler>> MakeSimulatedLabeler(
    const fs::path& capture_dir,
    const SimulatedLabelerOptions& options,
    uint64_t seed) {
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_ASSIGN_OR_RETURN(auto truth,
                        internal::LoadSensorGroundTruth(capture_dir));
  return std::make_unique<SimulatedLabeler>(std::move(truth), options, seed);
}

}  // namespace gist::generators
