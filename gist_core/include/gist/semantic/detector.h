// Product detection on keyframes (paper §3.2: YOLOv9 fine-tuned on SKU-110K
// for shelf products, conf ≥ 0.25; a second YOLOv9-COCO pass for loose
// produce). A Detector returns both passes' boxes, tagged by pass.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"

namespace gist::semantic {

enum class DetectionPass { kShelf, kProduce };
std::string_view DetectionPassName(DetectionPass pass);  // "shelf", "produce"

struct Detection {
  cv::Rect2d box;         // pixels of the RGB frame, clipped to it
  double confidence = 0;  // in [0, 1]
  DetectionPass pass = DetectionPass::kShelf;
};

class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::string name() const = 0;  // "simulated", "onnx:<file>"
  // Boxes in frame `frame_index` of the capture, whose RGB is `bgr`
  // (CV_8UC3). Const and thread-safe. Detections below the back end's
  // confidence threshold are not returned.
  virtual Result<std::vector<Detection>> Detect(int frame_index,
                                                const cv::Mat& bgr) const = 0;
};

// A YOLO-family ONNX model through OpenCV DNN: input 1×3×S×S RGB in [0, 1]
// (letterboxed), output [1, 4 + C, N] (YOLOv8/v9 export) or [1, N, 5 + C]
// (YOLOv5: with objectness); boxes as centre x, y, width, height in input
// pixels; class-wise max score, confidence threshold, then NMS.
//
// Letterbox: the frame is scaled by r = input_size / max(width, height) and
// centred on a grey (114) square; a box maps back as (x − pad_x) / r and is
// clipped to the frame. A box's class is the arg-max over all C classes; it
// is dropped when that class is not in keep_classes, or its score (v5:
// objectness × class score) is below confidence_threshold. NMS is
// class-agnostic (one product, one box). Output order: confidence
// descending, ties by anchor index.
enum class YoloLayout {
  kAuto,           // [1, A, B]: A < B → kChannelsFirst, else kAnchorsFirst
  kChannelsFirst,  // [1, 4 + C, N] (YOLOv8/v9)
  kAnchorsFirst,   // [1, N, 5 + C] (YOLOv5)
};
struct OnnxDetectorOptions {
  std::filesystem::path model;         // .onnx file
  int input_size = 640;                // pixels, range [16, 4096]
  double confidence_threshold = 0.25;  // paper; range [0, 1]
  double nms_iou = 0.45;               // range [0, 1]
  DetectionPass pass = DetectionPass::kShelf;
  // For a COCO model used as the produce pass: the class ids kept (COCO
  // banana 46, apple 47, orange 49, broccoli 50, carrot 51); empty = all.
  std::vector<int> keep_classes;
  YoloLayout layout = YoloLayout::kAuto;

  // InvalidArgument naming the field ("onnx_detector.input_size = 0: ...").
  Status Validate() const;
};
// Loads and test-runs the model once (a wrong file fails here, naming it).
Result<std::unique_ptr<Detector>> MakeOnnxDetector(
    const OnnxDetectorOptions& options);

// Runs several detectors on each frame and concatenates their boxes in the
// order of `passes` (the shelf pass and the produce pass); the first error
// wins. name() joins the passes' names with "+".
std::unique_ptr<Detector> CombineDetectors(
    std::vector<std::unique_ptr<Detector>> passes);

}  // namespace gist::semantic
