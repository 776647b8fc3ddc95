#include "gist/semantic/crops.h"

#include <algorithm>
#include <cmath>
#include <limits>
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

Status CropOptions::Validate() const { return ValidateFields("crops", *this); }

nlohmann::json ToJson(const CropOptions& o) {
  return nlohmann::json{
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
    std::vector<Crop> candidates;
    for (size_t d = 0; d < detections.size(); ++d) {
      const Detection& det = detections[d];
      if (det.pass != pass) continue;
      if (!(det.box.width >= options.min_box_side_px &&
            det.box.height >= options.min_box_side_px)) {
        continue;
      }
      const cv::Rect box = PaddedBox(det.box, options.padding, bgr.size());
      if (box.area() <= 0) continue;
      Crop c;
      c.frame = frame;
      c.detection = static_cast<int>(d);
      c.pass = pass;
      c.box = box;
      c.detection_box = det.box;
      c.confidence = det.confidence;
      c.image = bgr(box).clone();
      c.sharpness = LaplacianVariance(c.image);
      candidates.push_back(std::move(c));
    }
    if (candidates.empty()) continue;
    // Sharpest first; stable on detection index for ties.
    std::stable_sort(
        candidates.begin(), candidates.end(), [](const Crop& a, const Crop& b) {
          return a.sharpness > b.sharpness;
        });
    const size_t want = std::min(candidates.size(),
                                 static_cast<size_t>(options.crops_per_pass));
    if (want == 1) {
      out.push_back(std::move(candidates[0]));
      continue;
    }
    std::vector<Embedding> embeddings;
    embeddings.reserve(candidates.size());
    for (const Crop& c : candidates) {
      Result<Embedding> e = embedder.Embed(c.image);
      if (!e) {
        return std::unexpected(e.error().WithContext(StrFormat(
            "SelectCrops: frame %d, detection %d", frame, c.detection)));
      }
      embeddings.push_back(std::move(*e));
    }
    // Farthest-point order from the sharpest: each next crop maximises its
    // smallest cosine distance to those kept; ties go to the lower detection
    // index.
    std::vector<size_t> kept = {0};
    std::vector<double> min_distance(candidates.size(),
                                     std::numeric_limits<double>::infinity());
    std::vector<bool> taken(candidates.size(), false);
    taken[0] = true;
    while (kept.size() < want) {
      const Embedding& last = embeddings[kept.back()];
      size_t best = candidates.size();
      for (size_t i = 0; i < candidates.size(); ++i) {
        if (taken[i]) continue;
        min_distance[i] = std::min(min_distance[i],
                                   1.0 - CosineSimilarity(embeddings[i], last));
        if (best == candidates.size() || min_distance[i] > min_distance[best] ||
            (min_distance[i] == min_distance[best] &&
             candidates[i].detection < candidates[best].detection)) {
          best = i;
        }
      }
      taken[best] = true;
      kept.push_back(best);
    }
    for (size_t i : kept) out.push_back(std::move(candidates[i]));
  }
  return out;
}

}  // namespace gist::semantic
