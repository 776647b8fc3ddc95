// Crop selection per keyframe (paper §3.2, Feature-Space Strategy): of a
// frame's detections, keep the sharpest crop (variance of the Laplacian) and
// the crop farthest from it in feature space (maximum cosine distance of
// their embeddings). The produce pass is selected the same way on its own.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/frame_embedder.h"
#include "gist/semantic/tracks.h"

namespace gist::semantic {

// Variance of the 3×3 Laplacian [0 1 0; 1 −4 1; 0 1 0] of the grey image
// (cv::Laplacian, CV_64F, ksize 1, BORDER_REFLECT_101). Higher = sharper. 0
// for an empty image. 1- and 4-channel images are accepted too.
double LaplacianVariance(const cv::Mat& bgr);

// Which detections become crops for the labeller.
enum class CropStrategy {
  // The paper's rule, per keyframe and pass: the sharpest + the most
  // distant in feature space (crops_per_pass of them).
  kPaper,
  // One best view per product track, a second where it is doubtful
  // (tracks.h; beyond the paper, issue 25).
  kTracks,
};
std::string_view CropStrategyName(CropStrategy s);  // "paper", "tracks"

struct CropOptions {
  // "paper" or "tracks" (JSON "strategy"). Default kTracks, beyond the
  // paper: on paper-grocery seed 11 (the tuning seed) it finds 2,464 of
  // 3,055 placements (SKU recall 0.807, every level >= 0.60) with 343
  // labeller calls, where the paper's rule finds 599 (0.196) with 55; "paper"
  // reproduces the paper.
  CropStrategy strategy = CropStrategy::kTracks;
  // Detections whose box is smaller than this on either side are skipped
  // (nothing legible). Pixels of the RGB frame, range [1, 1000].
  double min_box_side_px = 24;
  // Crops per frame and pass: 1 = the sharpest only, 2 = the paper's sharpest
  // + most distant; more adds the next most distant from those kept
  // (farthest-point order). Range [1, 25].
  int crops_per_pass = 2;
  // Box grown by this fraction of its size on each side before cropping.
  // Range [0, 1].
  double padding = 0.05;

  Status Validate() const;
};
nlohmann::json ToJson(const CropOptions& o);
Result<CropOptions> CropOptionsFromJson(const nlohmann::json& j,
                                        std::string_view source);

struct Crop {
  int frame = 0;      // capture frame index
  int detection = 0;  // index into that frame's detections
  DetectionPass pass = DetectionPass::kShelf;
  cv::Rect box;              // the cropped region (padded, clipped), pixels
  cv::Rect2d detection_box;  // the detector's box
  double confidence = 0;
  double sharpness = 0;  // LaplacianVariance of the crop
  cv::Mat image;         // CV_8UC3, owned (a clone)
  int track = -1;        // the product track it views; -1 under kPaper
  int record = -1;       // its DetectionRecord (kTracks); -1 under kPaper
};

// The crop of a record (frame, detection, pass, boxes, confidence,
// sharpness; no image, track or record index).
Crop CropOfRecord(const DetectionRecord& record);

// The paper's order over one frame's records of one pass (tracks.h's
// DetectionRecord, with sharpness and appearance): the sharpest first, then
// farthest-point order in cosine distance of the appearances, up to
// crops_per_pass indices into `records`. Ties go to the lower detection
// index.
std::vector<int> PaperCropOrder(const std::vector<DetectionRecord>& records,
                                int crops_per_pass);

// The crops selected from one frame's detections, sharpest first. The
// embedder gives the feature space (the frame embedder, as the paper uses
// DINOv3 for both). Deterministic: ties go to the lower detection index.
Result<std::vector<Crop>> SelectCrops(int frame,
                                      const cv::Mat& bgr,
                                      const std::vector<Detection>& detections,
                                      const FrameEmbedder& embedder,
                                      const CropOptions& options);

// The records of one frame's detections of `pass` (tracks.h): boxes at least
// min_box_side_px on each side, padded crop box, sharpness, whether the box
// touches the frame border, and the embedder's appearance of the crop (none
// when `embedder` is null). Not located (product_map.h's LocateDetection).
// Errors: the embedder fails (naming frame and detection).
Result<std::vector<DetectionRecord>> RecordDetections(
    int frame,
    const cv::Mat& bgr,
    const std::vector<Detection>& detections,
    DetectionPass pass,
    const CropOptions& options,
    const FrameEmbedder* embedder);

}  // namespace gist::semantic
