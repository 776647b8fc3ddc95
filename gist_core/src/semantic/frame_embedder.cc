#include "gist/semantic/frame_embedder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using internal::Field;
using internal::InRange;
using internal::OptionalInt;

Status ValidateFields(std::string_view p, const ClassicalEmbedderOptions& o) {
  GIST_RETURN_IF_ERROR(InRange(p, "work_width", o.work_width, 16, 1024));
  GIST_RETURN_IF_ERROR(InRange(p, "work_height", o.work_height, 16, 1024));
  GIST_RETURN_IF_ERROR(InRange(p, "colour_grid", o.colour_grid, 1, 8));
  GIST_RETURN_IF_ERROR(InRange(p, "hue_bins", o.hue_bins, 2, 32));
  GIST_RETURN_IF_ERROR(InRange(p, "saturation_bins", o.saturation_bins, 1, 16));
  GIST_RETURN_IF_ERROR(InRange(p, "value_bins", o.value_bins, 1, 16));
  GIST_RETURN_IF_ERROR(InRange(p, "gradient_grid", o.gradient_grid, 1, 16));
  GIST_RETURN_IF_ERROR(
      InRange(p, "orientation_bins", o.orientation_bins, 2, 36));
  return Ok();
}

// Square root of the L1-normalised histogram (Hellinger kernel: the dot
// product of two such blocks is the Bhattacharyya coefficient), scaled by
// `weight`. An empty histogram stays zero.
void HellingerBlock(float* h, int n, float weight) {
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += h[i];
  if (sum <= 0) return;
  const double inv = 1.0 / sum;
  for (int i = 0; i < n; ++i) {
    h[i] = weight * static_cast<float>(std::sqrt(h[i] * inv));
  }
}

class ClassicalEmbedder final : public FrameEmbedder {
 public:
  explicit ClassicalEmbedder(const ClassicalEmbedderOptions& o) : o_(o) {
    colour_bins_ = o.hue_bins * o.saturation_bins * o.value_bins;
    colour_dim_ = o.colour_grid * o.colour_grid * colour_bins_;
    gradient_dim_ = o.gradient_grid * o.gradient_grid * o.orientation_bins;
    // OpenCV 8-bit HSV: H in [0, 180), S and V in [0, 256).
    for (int i = 0; i < 256; ++i) {
      const int h = std::min(i, 179) * o.hue_bins / 180;
      const int s = i * o.saturation_bins / 256;
      const int v = i * o.value_bins / 256;
      hue_lut_[i] = static_cast<uint16_t>(h * o.saturation_bins * o.value_bins);
      saturation_lut_[i] = static_cast<uint16_t>(s * o.value_bins);
      value_lut_[i] = static_cast<uint16_t>(v);
    }
    colour_cell_x_.resize(o.work_width);
    gradient_cell_x_.resize(o.work_width);
    for (int x = 0; x < o.work_width; ++x) {
      colour_cell_x_[x] = x * o.colour_grid / o.work_width;
      gradient_cell_x_[x] = x * o.gradient_grid / o.work_width;
    }
  }

  std::string name() const override { return "classical"; }
  int dim() const override { return colour_dim_ + gradient_dim_; }

  Result<Embedding> Embed(const cv::Mat& bgr) const override {
    if (bgr.empty()) return InvalidArgument("classical embedder: empty image");
    if (bgr.type() != CV_8UC3) {
      return InvalidArgument(StrFormat(
          "classical embedder: image type %d must be CV_8UC3", bgr.type()));
    }
    const int w = o_.work_width, h = o_.work_height;
    cv::Mat small;
    if (bgr.cols == w && bgr.rows == h) {
      small = bgr;
    } else {
      cv::resize(bgr, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    }
    cv::Mat hsv, grey;
    cv::cvtColor(small, hsv, cv::COLOR_BGR2HSV);
    cv::cvtColor(small, grey, cv::COLOR_BGR2GRAY);

    Embedding e(static_cast<size_t>(dim()), 0.0f);
    float* colour = e.data();
    float* gradient = e.data() + colour_dim_;

    // (a) Joint HSV histograms per cell.
    for (int y = 0; y < h; ++y) {
      const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(y);
      const int cy = y * o_.colour_grid / h;
      float* cell_row = colour + cy * o_.colour_grid * colour_bins_;
      for (int x = 0; x < w; ++x) {
        const int bin = hue_lut_[row[x][0]] + saturation_lut_[row[x][1]] +
                        value_lut_[row[x][2]];
        cell_row[colour_cell_x_[x] * colour_bins_ + bin] += 1.0f;
      }
    }

    // (b) Gradient orientation histograms (unsigned, over 180°), central
    // differences with replicated borders, magnitude-weighted and linearly
    // split between the two nearest bins so that a small rotation moves
    // mass smoothly.
    const int bins = o_.orientation_bins;
    const float bins_per_deg = static_cast<float>(bins) / 180.0f;
    for (int y = 0; y < h; ++y) {
      const uint8_t* up = grey.ptr<uint8_t>(std::max(y - 1, 0));
      const uint8_t* mid = grey.ptr<uint8_t>(y);
      const uint8_t* down = grey.ptr<uint8_t>(std::min(y + 1, h - 1));
      const int cy = y * o_.gradient_grid / h;
      float* cell_row = gradient + cy * o_.gradient_grid * bins;
      for (int x = 0; x < w; ++x) {
        const float dx = static_cast<float>(mid[std::min(x + 1, w - 1)]) -
                         static_cast<float>(mid[std::max(x - 1, 0)]);
        const float dy =
            static_cast<float>(down[x]) - static_cast<float>(up[x]);
        const float mag = std::sqrt(dx * dx + dy * dy);
        if (mag <= 0) continue;
        float deg = cv::fastAtan2(dy, dx);  // [0, 360)
        if (deg >= 180.0f) deg -= 180.0f;
        // Bin centres at (k + ½)·180/bins.
        const float pos = deg * bins_per_deg - 0.5f;
        const float lo = std::floor(pos);
        const float frac = pos - lo;
        int b0 = static_cast<int>(lo);
        int b1 = b0 + 1;
        if (b0 < 0) b0 += bins;
        if (b1 >= bins) b1 -= bins;
        float* cell = cell_row + gradient_cell_x_[x] * bins;
        cell[b0] += mag * (1.0f - frac);
        cell[b1] += mag * frac;
      }
    }

    // Each cell block has unit norm after Hellinger; weights give the colour
    // and gradient parts equal norm whatever their cell counts.
    const int colour_cells = o_.colour_grid * o_.colour_grid;
    const int gradient_cells = o_.gradient_grid * o_.gradient_grid;
    const float colour_weight =
        1.0f / std::sqrt(static_cast<float>(colour_cells));
    const float gradient_weight =
        1.0f / std::sqrt(static_cast<float>(gradient_cells));
    for (int c = 0; c < colour_cells; ++c) {
      HellingerBlock(colour + c * colour_bins_, colour_bins_, colour_weight);
    }
    for (int c = 0; c < gradient_cells; ++c) {
      HellingerBlock(gradient + c * bins, bins, gradient_weight);
    }
    double norm2 = 0;
    for (float v : e) norm2 += static_cast<double>(v) * v;
    if (norm2 > 0) {
      const float inv = static_cast<float>(1.0 / std::sqrt(norm2));
      for (float& v : e) v *= inv;
    }
    return e;
  }

 private:
  ClassicalEmbedderOptions o_;
  int colour_bins_ = 0, colour_dim_ = 0, gradient_dim_ = 0;
  std::array<uint16_t, 256> hue_lut_{}, saturation_lut_{}, value_lut_{};
  std::vector<int> colour_cell_x_, gradient_cell_x_;
};

// What MakeClassicalEmbedder returns for invalid options: every Embed()
// reports the validation error (the factory itself cannot fail).
class InvalidEmbedder final : public FrameEmbedder {
 public:
  explicit InvalidEmbedder(Error error) : error_(std::move(error)) {}
  std::string name() const override { return "classical"; }
  int dim() const override { return 0; }
  Result<Embedding> Embed(const cv::Mat&) const override {
    return std::unexpected(error_);
  }

 private:
  Error error_;
};

}  // namespace

double CosineSimilarity(const Embedding& a, const Embedding& b) {
  GIST_CHECK(a.size() == b.size(), "CosineSimilarity of unequal sizes");
  double dot = 0, na = 0, nb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    dot += static_cast<double>(a[i]) * b[i];
    na += static_cast<double>(a[i]) * a[i];
    nb += static_cast<double>(b[i]) * b[i];
  }
  if (na <= 0 || nb <= 0) return 0;
  return dot / std::sqrt(na * nb);
}

Status ClassicalEmbedderOptions::Validate() const {
  return ValidateFields("classical_embedder", *this);
}

nlohmann::json ToJson(const ClassicalEmbedderOptions& o) {
  return nlohmann::json{
      {"work_width", o.work_width},
      {"work_height", o.work_height},
      {"colour_grid", o.colour_grid},
      {"hue_bins", o.hue_bins},
      {"saturation_bins", o.saturation_bins},
      {"value_bins", o.value_bins},
      {"gradient_grid", o.gradient_grid},
      {"orientation_bins", o.orientation_bins},
  };
}

Result<ClassicalEmbedderOptions> ClassicalEmbedderOptionsFromJson(
    const nlohmann::json& j, std::string_view source) {
  ClassicalEmbedderOptions o;
  if (!j.is_object()) {
    return InvalidArgument(std::string(source) + ": must be an object");
  }
  JsonReader r(j, std::string(source));
  OptionalInt(r, "work_width", o.work_width, 16, 1024);
  OptionalInt(r, "work_height", o.work_height, 16, 1024);
  OptionalInt(r, "colour_grid", o.colour_grid, 1, 8);
  OptionalInt(r, "hue_bins", o.hue_bins, 2, 32);
  OptionalInt(r, "saturation_bins", o.saturation_bins, 1, 16);
  OptionalInt(r, "value_bins", o.value_bins, 1, 16);
  OptionalInt(r, "gradient_grid", o.gradient_grid, 1, 16);
  OptionalInt(r, "orientation_bins", o.orientation_bins, 2, 36);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

std::unique_ptr<FrameEmbedder> MakeClassicalEmbedder(
    const ClassicalEmbedderOptions& options) {
  if (Status s = options.Validate(); !s) {
    return std::make_unique<InvalidEmbedder>(std::move(s).error());
  }
  return std::make_unique<ClassicalEmbedder>(options);
}

}  // namespace gist::semantic
