#include "gist/semantic/mosaic.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using internal::Field;
using internal::InRange;
using internal::OptionalInt;

Status ValidateFields(std::string_view p, const MosaicOptions& o) {
  GIST_RETURN_IF_ERROR(InRange(p, "grid", o.grid, 1, 10));
  GIST_RETURN_IF_ERROR(InRange(p, "cell_px", o.cell_px, 32, 1024));
  GIST_RETURN_IF_ERROR(InRange(p, "border_px", o.border_px, 0, 64));
  return Ok();
}

// Draws `image` scaled to fit `cell` (aspect kept, centred) into `canvas`.
void DrawFitted(const cv::Mat& image, const cv::Rect& cell, cv::Mat& canvas) {
  if (image.empty()) return;
  const double scale = std::min(static_cast<double>(cell.width) / image.cols,
                                static_cast<double>(cell.height) / image.rows);
  const int w = std::clamp(
      static_cast<int>(std::lround(image.cols * scale)), 1, cell.width);
  const int h = std::clamp(
      static_cast<int>(std::lround(image.rows * scale)), 1, cell.height);
  cv::Mat scaled;
  cv::resize(image,
             scaled,
             cv::Size(w, h),
             0,
             0,
             scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (scaled.type() != CV_8UC3) {
    cv::Mat converted;
    if (scaled.channels() == 1) {
      cv::cvtColor(scaled, converted, cv::COLOR_GRAY2BGR);
    } else if (scaled.channels() == 4) {
      cv::cvtColor(scaled, converted, cv::COLOR_BGRA2BGR);
    } else {
      return;
    }
    scaled = converted;
  }
  const cv::Rect target(
      cell.x + (cell.width - w) / 2, cell.y + (cell.height - h) / 2, w, h);
  scaled.copyTo(canvas(target));
}

}  // namespace

Status MosaicOptions::Validate() const {
  return ValidateFields("mosaic", *this);
}

nlohmann::json ToJson(const MosaicOptions& o) {
  return nlohmann::json{
      {"grid", o.grid},
      {"cell_px", o.cell_px},
      {"border_px", o.border_px},
  };
}

Result<MosaicOptions> MosaicOptionsFromJson(const nlohmann::json& j,
                                            std::string_view source) {
  MosaicOptions o;
  if (!j.is_object()) {
    return InvalidArgument(std::string(source) + ": must be an object");
  }
  JsonReader r(j, std::string(source));
  OptionalInt(r, "grid", o.grid, 1, 10);
  OptionalInt(r, "cell_px", o.cell_px, 32, 1024);
  OptionalInt(r, "border_px", o.border_px, 0, 64);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

Result<std::vector<Mosaic>> BuildMosaics(const std::vector<Crop>& crops,
                                         const MosaicOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  const int g = options.grid, cell = options.cell_px,
            border = options.border_px;
  const int per_mosaic = g * g;
  const int side = g * cell + (g + 1) * border;
  std::vector<Mosaic> mosaics;
  for (size_t first = 0; first < crops.size();
       first += static_cast<size_t>(per_mosaic)) {
    Mosaic m;
    m.index = static_cast<int>(mosaics.size());
    m.image = cv::Mat(side, side, CV_8UC3, cv::Scalar(255, 255, 255));
    const size_t end =
        std::min(crops.size(), first + static_cast<size_t>(per_mosaic));
    for (size_t k = first; k < end; ++k) {
      const int slot = static_cast<int>(k - first);
      const int row = slot / g, col = slot % g;
      const cv::Rect rect(border + col * (cell + border),
                          border + row * (cell + border),
                          cell,
                          cell);
      DrawFitted(crops[k].image, rect, m.image);
      m.crops.push_back(static_cast<int>(k));
      m.cells.push_back(rect);
    }
    mosaics.push_back(std::move(m));
  }
  return mosaics;
}

}  // namespace gist::semantic
