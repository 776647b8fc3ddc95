// The ONNX back ends of FrameEmbedder and Detector (OpenCV DNN).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <numeric>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/frame_embedder.h"

namespace gist::semantic {
namespace {

namespace fs = std::filesystem;

std::string ShapeText(const cv::Mat& m) {
  std::string s = "[";
  for (int i = 0; i < m.dims; ++i) {
    if (i) s += ", ";
    s += std::to_string(m.size[i]);
  }
  return s + "]";
}

// Net::forward is not thread-safe, so each concurrent caller borrows its own
// network, parsed from the model bytes read once; networks are returned to
// the pool and reused (at most one per thread that ever ran concurrently).
class NetPool {
 public:
  class Lease {
   public:
    Lease(const NetPool* pool, std::unique_ptr<cv::dnn::Net> net)
        : pool_(pool), net_(std::move(net)) {}
    Lease(Lease&&) = default;
    ~Lease() {
      if (net_) pool_->Return(std::move(net_));
    }
    cv::dnn::Net& net() { return *net_; }

   private:
    const NetPool* pool_;
    std::unique_ptr<cv::dnn::Net> net_;
  };

  static Result<std::unique_ptr<NetPool>> Load(const fs::path& model) {
    std::error_code ec;
    if (!fs::is_regular_file(model, ec)) {
      return NotFound(model.string() + ": ONNX model file not found");
    }
    GIST_ASSIGN_OR_RETURN(
        const std::string data,
        io::ReadFileBounded(model, io::kMaxModelBytes, "an ONNX model"));
    std::vector<uchar> bytes(data.begin(), data.end());
    auto pool = std::unique_ptr<NetPool>(new NetPool(model, std::move(bytes)));
    // Parse once now so that a corrupt file fails here, naming it.
    GIST_ASSIGN_OR_RETURN(std::unique_ptr<cv::dnn::Net> net, pool->Parse());
    pool->Return(std::move(net));
    return pool;
  }

  Result<Lease> Acquire() const {
    {
      std::lock_guard lock(mu_);
      if (!free_.empty()) {
        std::unique_ptr<cv::dnn::Net> net = std::move(free_.back());
        free_.pop_back();
        return Lease(this, std::move(net));
      }
    }
    GIST_ASSIGN_OR_RETURN(std::unique_ptr<cv::dnn::Net> net, Parse());
    return Lease(this, std::move(net));
  }

  // Runs the network on `blob`; OpenCV exceptions become errors naming the
  // model.
  Result<cv::Mat> Run(const cv::Mat& blob) const {
    GIST_ASSIGN_OR_RETURN(Lease lease, Acquire());
    try {
      lease.net().setInput(blob);
      cv::Mat out = lease.net().forward();
      if (out.type() != CV_32F) {
        return FailedPrecondition(StrFormat("%s: output type %d is not float32",
                                            model_.string().c_str(),
                                            out.type()));
      }
      return out.clone();  // the net reuses its output memory
    } catch (const cv::Exception& e) {
      return FailedPrecondition(model_.string() +
                                ": running the ONNX model failed: " + e.what());
    }
  }

  const fs::path& model() const { return model_; }

 private:
  NetPool(fs::path model, std::vector<uchar> bytes)
      : model_(std::move(model)), bytes_(std::move(bytes)) {}

  Result<std::unique_ptr<cv::dnn::Net>> Parse() const {
    try {
      auto net =
          std::make_unique<cv::dnn::Net>(cv::dnn::readNetFromONNX(bytes_));
      if (net->empty()) {
        return ParseError(model_.string() + ": not a loadable ONNX model");
      }
      net->setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
      net->setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
      return net;
    } catch (const cv::Exception& e) {
      return ParseError(model_.string() +
                        ": not a loadable ONNX model: " + e.what());
    }
  }

  void Return(std::unique_ptr<cv::dnn::Net> net) const {
    std::lock_guard lock(mu_);
    free_.push_back(std::move(net));
  }

  fs::path model_;
  std::vector<uchar> bytes_;
  mutable std::mutex mu_;
  mutable std::vector<std::unique_ptr<cv::dnn::Net>> free_;
};

Status CheckImage(const cv::Mat& bgr, std::string_view who) {
  if (bgr.empty()) return InvalidArgument(std::string(who) + ": empty image");
  if (bgr.type() != CV_8UC3) {
    return InvalidArgument(StrFormat("%.*s: image type %d must be CV_8UC3",
                                     static_cast<int>(who.size()),
                                     who.data(),
                                     bgr.type()));
  }
  return Ok();
}

// ---------------------------------------------------------------- embedder

class OnnxEmbedder final : public FrameEmbedder {
 public:
  OnnxEmbedder(const OnnxEmbedderOptions& o, std::unique_ptr<NetPool> pool)
      : o_(o), pool_(std::move(pool)) {}

  std::string name() const override {
    return "onnx:" + o_.model.filename().string();
  }
  int dim() const override { return dim_; }
  void set_dim(int dim) { dim_ = dim; }

  Result<Embedding> Embed(const cv::Mat& bgr) const override {
    try {
      return EmbedImpl(bgr);
    } catch (const cv::Exception& e) {
      return FailedPrecondition(o_.model.string() + ": " + e.what());
    }
  }

 private:
  Result<Embedding> EmbedImpl(const cv::Mat& bgr) const {
    GIST_RETURN_IF_ERROR(CheckImage(bgr, name()));
    cv::Mat resized;
    cv::resize(bgr,
               resized,
               cv::Size(o_.input_width, o_.input_height),
               0,
               0,
               cv::INTER_LINEAR);
    const int sizes[] = {1, 3, o_.input_height, o_.input_width};
    cv::Mat blob(4, sizes, CV_32F);
    for (int c = 0; c < 3; ++c) {
      // Channel c of RGB is channel 2 − c of BGR.
      const float scale = static_cast<float>(1.0 / (255.0 * o_.std[c]));
      const float offset = static_cast<float>(-o_.mean[c] / o_.std[c]);
      float* plane = blob.ptr<float>(0, c);
      for (int y = 0; y < resized.rows; ++y) {
        const cv::Vec3b* row = resized.ptr<cv::Vec3b>(y);
        for (int x = 0; x < resized.cols; ++x) {
          *plane++ = row[x][2 - c] * scale + offset;
        }
      }
    }
    GIST_ASSIGN_OR_RETURN(cv::Mat out, pool_->Run(blob));
    const float* data = out.ptr<float>();
    size_t n = out.total();
    if (o_.cls_token && out.dims == 3 && out.size[0] == 1) {
      n = static_cast<size_t>(out.size[2]);
    }
    if (n == 0) {
      return FailedPrecondition(o_.model.string() + ": empty output " +
                                ShapeText(out));
    }
    if (dim_ > 0 && static_cast<int>(n) != dim_) {
      return FailedPrecondition(StrFormat("%s: output size %zu, expected %d",
                                          o_.model.string().c_str(),
                                          n,
                                          dim_));
    }
    Embedding e(data, data + n);
    double norm2 = 0;
    for (float v : e) norm2 += static_cast<double>(v) * v;
    if (!std::isfinite(norm2)) {
      return FailedPrecondition(o_.model.string() +
                                ": output holds non-finite values");
    }
    if (norm2 > 0) {
      const float inv = static_cast<float>(1.0 / std::sqrt(norm2));
      for (float& v : e) v *= inv;
    }
    return e;
  }

  OnnxEmbedderOptions o_;
  std::unique_ptr<NetPool> pool_;
  int dim_ = 0;
};

// ---------------------------------------------------------------- detector

class OnnxDetector final : public Detector {
 public:
  OnnxDetector(const OnnxDetectorOptions& o, std::unique_ptr<NetPool> pool)
      : o_(o), pool_(std::move(pool)) {}

  std::string name() const override {
    return "onnx:" + o_.model.filename().string();
  }

  Result<std::vector<Detection>> Detect(int /*frame_index*/,
                                        const cv::Mat& bgr) const override {
    try {
      return DetectImpl(bgr);
    } catch (const cv::Exception& e) {
      return FailedPrecondition(o_.model.string() + ": " + e.what());
    }
  }

 private:
  Result<std::vector<Detection>> DetectImpl(const cv::Mat& bgr) const {
    GIST_RETURN_IF_ERROR(CheckImage(bgr, name()));
    const int s = o_.input_size;
    const double r = static_cast<double>(s) / std::max(bgr.cols, bgr.rows);
    const int nw =
        std::clamp(static_cast<int>(std::lround(bgr.cols * r)), 1, s);
    const int nh =
        std::clamp(static_cast<int>(std::lround(bgr.rows * r)), 1, s);
    const int left = (s - nw) / 2, top = (s - nh) / 2;
    cv::Mat boxed(s, s, CV_8UC3, cv::Scalar(114, 114, 114));
    cv::Mat scaled;
    cv::resize(bgr, scaled, cv::Size(nw, nh), 0, 0, cv::INTER_LINEAR);
    scaled.copyTo(boxed(cv::Rect(left, top, nw, nh)));
    const cv::Mat blob = cv::dnn::blobFromImage(
        boxed, 1.0 / 255.0, cv::Size(), cv::Scalar(), /*swapRB=*/true, false);
    GIST_ASSIGN_OR_RETURN(cv::Mat out, pool_->Run(blob));

    // Output layout.
    int a = 0, b = 0;
    if (out.dims == 3 && out.size[0] == 1) {
      a = out.size[1];
      b = out.size[2];
    } else if (out.dims == 2) {
      a = out.size[0];
      b = out.size[1];
    } else {
      return FailedPrecondition(o_.model.string() + ": output shape " +
                                ShapeText(out) +
                                " is neither [1, 4 + C, N] nor [1, N, 5 + C]");
    }
    YoloLayout layout = o_.layout;
    if (layout == YoloLayout::kAuto) {
      layout = a < b ? YoloLayout::kChannelsFirst : YoloLayout::kAnchorsFirst;
    }
    const bool channels_first = layout == YoloLayout::kChannelsFirst;
    const int n = channels_first ? b : a;
    const int width = channels_first ? a : b;
    const int classes = width - (channels_first ? 4 : 5);
    if (classes < 1) {
      return FailedPrecondition(
          o_.model.string() + ": output shape " + ShapeText(out) +
          (channels_first ? " has no class rows after the 4 box rows"
                          : " has no class columns after box + objectness"));
    }
    const float* data = out.ptr<float>();
    auto at = [&](int anchor, int channel) {
      return channels_first
                 ? data[static_cast<size_t>(channel) * n + anchor]
                 : data[static_cast<size_t>(anchor) * width + channel];
    };

    const int first_class = channels_first ? 4 : 5;
    std::vector<cv::Rect2d> boxes;
    std::vector<float> scores;
    const cv::Rect2d frame(0, 0, bgr.cols, bgr.rows);
    const double rx = static_cast<double>(nw) / bgr.cols;
    const double ry = static_cast<double>(nh) / bgr.rows;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      float best_score = at(i, first_class);
      for (int c = 1; c < classes; ++c) {
        const float v = at(i, first_class + c);
        if (v > best_score) {
          best_score = v;
          best = c;
        }
      }
      float score = channels_first ? best_score : best_score * at(i, 4);
      if (!(score >= o_.confidence_threshold)) continue;  // also drops NaN
      if (!o_.keep_classes.empty() &&
          std::find(o_.keep_classes.begin(), o_.keep_classes.end(), best) ==
              o_.keep_classes.end()) {
        continue;
      }
      const double cx = at(i, 0), cy = at(i, 1), w = at(i, 2), h = at(i, 3);
      const cv::Rect2d box(
          (cx - w / 2 - left) / rx, (cy - h / 2 - top) / ry, w / rx, h / ry);
      const cv::Rect2d clipped = box & frame;
      if (!(clipped.width > 0 && clipped.height > 0)) continue;
      boxes.push_back(clipped);
      scores.push_back(std::min(score, 1.0f));
    }
    // NMSBoxes keeps scores > its threshold (which must be >= 0): boxes are
    // already thresholded, and a score of 0 is no detection.
    std::vector<int> keep;
    if (!boxes.empty()) {
      try {
        cv::dnn::NMSBoxes(
            boxes, scores, 0.0f, static_cast<float>(o_.nms_iou), keep);
      } catch (const cv::Exception& e) {
        return FailedPrecondition(o_.model.string() +
                                  ": NMS failed: " + e.what());
      }
    }
    std::sort(keep.begin(), keep.end(), [&](int x, int y) {
      if (scores[x] != scores[y]) return scores[x] > scores[y];
      return x < y;
    });
    std::vector<Detection> detections;
    detections.reserve(keep.size());
    for (int k : keep) {
      detections.push_back(Detection{boxes[k], scores[k], o_.pass});
    }
    return detections;
  }

  OnnxDetectorOptions o_;
  std::unique_ptr<NetPool> pool_;
};

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

Status OnnxEmbedderOptions::Validate() const {
  const auto size_ok = [](int v) { return v >= 1 && v <= 4096; };
  if (model.empty()) {
    return InvalidArgument("onnx_embedder.model: must name an .onnx file");
  }
  if (!size_ok(input_width)) {
    return InvalidArgument(StrFormat(
        "onnx_embedder.input_width = %d: must be in [1, 4096]", input_width));
  }
  if (!size_ok(input_height)) {
    return InvalidArgument(StrFormat(
        "onnx_embedder.input_height = %d: must be in [1, 4096]", input_height));
  }
  if (mean.size() != 3) {
    return InvalidArgument(
        StrFormat("onnx_embedder.mean: has %zu values, must have 3 (R, G, B)",
                  mean.size()));
  }
  if (std.size() != 3) {
    return InvalidArgument(
        StrFormat("onnx_embedder.std: has %zu values, must have 3 (R, G, B)",
                  std.size()));
  }
  for (size_t c = 0; c < 3; ++c) {
    if (!std::isfinite(mean[c])) {
      return InvalidArgument(
          StrFormat("onnx_embedder.mean[%zu]: must be finite", c));
    }
    if (!(std[c] > 0 && std::isfinite(std[c]))) {
      return InvalidArgument(StrFormat(
          "onnx_embedder.std[%zu] = %s: must be > 0", c, Num(std[c]).c_str()));
    }
  }
  return Ok();
}

Status OnnxDetectorOptions::Validate() const {
  if (model.empty()) {
    return InvalidArgument("onnx_detector.model: must name an .onnx file");
  }
  if (input_size < 16 || input_size > 4096) {
    return InvalidArgument(StrFormat(
        "onnx_detector.input_size = %d: must be in [16, 4096]", input_size));
  }
  if (!(confidence_threshold >= 0 && confidence_threshold <= 1)) {
    return InvalidArgument("onnx_detector.confidence_threshold = " +
                           Num(confidence_threshold) + ": must be in [0, 1]");
  }
  if (!(nms_iou >= 0 && nms_iou <= 1)) {
    return InvalidArgument("onnx_detector.nms_iou = " + Num(nms_iou) +
                           ": must be in [0, 1]");
  }
  for (size_t i = 0; i < keep_classes.size(); ++i) {
    if (keep_classes[i] < 0) {
      return InvalidArgument(
          StrFormat("onnx_detector.keep_classes[%zu] = %d: must be >= 0",
                    i,
                    keep_classes[i]));
    }
  }
  return Ok();
}

Result<std::unique_ptr<FrameEmbedder>> MakeOnnxEmbedder(
    const OnnxEmbedderOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_ASSIGN_OR_RETURN(std::unique_ptr<NetPool> pool,
                        NetPool::Load(options.model));
  auto embedder = std::make_unique<OnnxEmbedder>(options, std::move(pool));
  const cv::Mat probe(options.input_height,
                      options.input_width,
                      CV_8UC3,
                      cv::Scalar(128, 128, 128));
  GIST_ASSIGN_OR_RETURN(Embedding e, embedder->Embed(probe));
  embedder->set_dim(static_cast<int>(e.size()));
  return std::unique_ptr<FrameEmbedder>(std::move(embedder));
}

Result<std::unique_ptr<Detector>> MakeOnnxDetector(
    const OnnxDetectorOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  GIST_ASSIGN_OR_RETURN(std::unique_ptr<NetPool> pool,
                        NetPool::Load(options.model));
  auto detector = std::make_unique<OnnxDetector>(options, std::move(pool));
  const cv::Mat probe(options.input_size,
                      options.input_size,
                      CV_8UC3,
                      cv::Scalar(114, 114, 114));
  GIST_RETURN_IF_ERROR(detector->Detect(0, probe));
  return std::unique_ptr<Detector>(std::move(detector));
}

}  // namespace gist::semantic
