#include "gist/semantic/crops.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using internal::Field;
using internal::InRange;

Status ValidateFields(std::string_view p, const CropOptions& o) {
  GIST_RETURN_IF_ERROR(
      InRange(p, "min_box_side_px", o.min_box_side_px, 1, 1000));
  GIST_RETURN_IF_ERROR(InRange(p, "crops_per_pass", o.crops_per_pass, 1, 25));
  GIST_RETURN_IF_ERROR(InRange(p, "padding", o.padding, 0, 1));
  return Ok();
}

// The detection box grown by `padding` of its size on each side, rounded
// outwards to whole pixels and clipped to the image.
cv::Rect PaddedBox(const cv::Rect2d& box,
                   double padding,
                   const cv::Size& size) {
  const double px = box.width * padding, py = box.height * padding;
  const int x0 = static_cast<int>(std::floor(box.x - px));
  const int y0 = static_cast<int>(std::floor(box.y - py));
  const int x1 = static_cast<int>(std::ceil(box.x + box.width + px));
  const int y1 = static_cast<int>(std::ceil(box.y + box.height + py));
  return cv::Rect(x0, y0, x1 - x0, y1 - y0) &
         cv::Rect(0, 0, size.width, size.height);
}

}  // namespace

double LaplacianVariance(const cv::Mat& bgr) {
  if (bgr.empty()) return 0;
  cv::Mat grey;
  if (bgr.channels() == 3) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  } else if (bgr.channels() == 4) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = bgr;
  }
  // ksize 1 is OpenCV's 3×3 kernel [0 1 0; 1 −4 1; 0 1 0], the usual
  // variance-of-Laplacian blur measure (ksize 3 would be the Sobel-based
  // [2 0 2; 0 −8 0; 2 0 2]).
  cv::Mat lap;
  cv::Laplacian(grey, lap, CV_64F, 1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev);
  return stddev[0] * stddev[0];
}

std::string_view CropStrategyName(CropStrategy s) {
  return s == CropStrategy::kPaper ? "paper" : "tracks";
}

Status CropOptions::Validate() const { return ValidateFields("crops", *this); }

nlohmann::json ToJson(const CropOptions& o) {
  return nlohmann::json{
      {"strategy", CropStrategyName(o.strategy)},
      {"min_box_side_px", o.min_box_side_px},
      {"crops_per_pass", o.crops_per_pass},
      {"padding", o.padding},
  };
}

Result<CropOptions> CropOptionsFromJson(const nlohmann::json& j,
                                        std::string_view source) {
  CropOptions o;
  if (!j.is_object()) {
    return InvalidArgument(std::string(source) + ": must be an object");
  }
  JsonReader r(j, std::string(source));
  std::string strategy(CropStrategyName(o.strategy));
  r.Optional("strategy", strategy);
  if (strategy == "paper") {
    o.strategy = CropStrategy::kPaper;
  } else if (strategy == "tracks") {
    o.strategy = CropStrategy::kTracks;
  } else {
    r.Fail("strategy", "must be \"paper\" or \"tracks\"");
  }
  r.Optional("min_box_side_px", o.min_box_side_px);
  int64_t crops_per_pass = o.crops_per_pass;
  r.Optional("crops_per_pass", crops_per_pass);
  r.CheckRange("crops_per_pass", static_cast<double>(crops_per_pass), 1, 25);
  r.Optional("padding", o.padding);
  GIST_RETURN_IF_ERROR(r.Finish());
  o.crops_per_pass = static_cast<int>(crops_per_pass);
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

Crop CropOfRecord(const DetectionRecord& r) {
  Crop c;
  c.frame = r.frame;
  c.detection = r.detection;
  c.pass = r.pass;
  c.box = r.crop_box;
  c.detection_box = r.box;
  c.confidence = r.confidence;
  c.sharpness = r.sharpness;
  return c;
}

std::vector<int> PaperCropOrder(const std::vector<DetectionRecord>& records,
                                int crops_per_pass) {
  std::vector<int> order(records.size());
  std::iota(order.begin(), order.end(), 0);
  // Sharpest first; stable on detection index for ties.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (records[a].sharpness != records[b].sharpness)
      return records[a].sharpness > records[b].sharpness;
    return records[a].detection < records[b].detection;
  });
  const size_t want =
      std::min(order.size(), static_cast<size_t>(std::max(0, crops_per_pass)));
  if (want <= 1) {
    order.resize(want);
    return order;
  }
  // Farthest-point order from the sharpest: each next crop maximises its
  // smallest cosine distance to those kept; ties go to the lower detection
  // index.
  std::vector<int> kept = {order[0]};
  std::vector<double> min_distance(order.size(),
                                   std::numeric_limits<double>::infinity());
  std::vector<bool> taken(order.size(), false);
  taken[0] = true;
  while (kept.size() < want) {
    const Embedding& last = records[kept.back()].appearance;
    size_t best = order.size();
    for (size_t i = 0; i < order.size(); ++i) {
      if (taken[i]) continue;
      const DetectionRecord& r = records[order[i]];
      min_distance[i] =
          std::min(min_distance[i], 1.0 - CosineSimilarity(r.appearance, last));
      if (best == order.size() || min_distance[i] > min_distance[best] ||
          (min_distance[i] == min_distance[best] &&
           r.detection < records[order[best]].detection)) {
        best = i;
      }
    }
    taken[best] = true;
    kept.push_back(order[best]);
  }
  return kept;
}

Result<std::vector<Crop>> SelectCrops(int frame,
                                      const cv::Mat& bgr,
                                      const std::vector<Detection>& detections,
                                      const FrameEmbedder& embedder,
                                      const CropOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    return InvalidArgument(StrFormat(
        "SelectCrops: frame %d: image must be a non-empty CV_8UC3", frame));
  }
  std::vector<Crop> out;
  for (DetectionPass pass : {DetectionPass::kShelf, DetectionPass::kProduce}) {
    GIST_ASSIGN_OR_RETURN(
        std::vector<DetectionRecord> records,
        RecordDetections(frame,
                         bgr,
                         detections,
                         pass,
                         options,
                         options.crops_per_pass > 1 ? &embedder : nullptr));
    for (int i : PaperCropOrder(records, options.crops_per_pass)) {
      Crop c = CropOfRecord(records[i]);
      c.image = bgr(c.box).clone();
      out.push_back(std::move(c));
    }
  }
  return out;
}

Result<std::vector<DetectionRecord>> RecordDetections(
    int frame,
    const cv::Mat& bgr,
    const std::vector<Detection>& detections,
    DetectionPass pass,
    const CropOptions& options,
    const FrameEmbedder* embedder) {
  std::vector<DetectionRecord> out;
  for (size_t d = 0; d < detections.size(); ++d) {
    const Detection& det = detections[d];
    if (det.pass != pass) continue;
    if (!(det.box.width >= options.min_box_side_px &&
          det.box.height >= options.min_box_side_px)) {
      continue;
    }
    const cv::Rect box = PaddedBox(det.box, options.padding, bgr.size());
    if (box.area() <= 0) continue;
    DetectionRecord r;
    r.frame = frame;
    r.detection = static_cast<int>(d);
    r.pass = pass;
    r.box = det.box;
    r.crop_box = box;
    r.confidence = det.confidence;
    const cv::Mat crop = bgr(box).clone();  // filters see no pixels around it
    r.sharpness = LaplacianVariance(crop);
    r.touches_border = det.box.x <= 1 || det.box.y <= 1 ||
                       det.box.x + det.box.width >= bgr.cols - 1 ||
                       det.box.y + det.box.height >= bgr.rows - 1;
    if (embedder != nullptr) {
      Result<Embedding> e = embedder->Embed(crop);
      if (!e) {
        return std::unexpected(e.error().WithContext(
            StrFormat("frame %d, detection %d", frame, r.detection)));
      }
      r.appearance = std::move(*e);
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace gist::semantic
