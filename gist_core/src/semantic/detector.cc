#include "gist/semantic/detector.h"

#include <utility>

namespace gist::semantic {
namespace {

class CombinedDetector final : public Detector {
 public:
  explicit CombinedDetector(std::vector<std::unique_ptr<Detector>> passes)
      : passes_(std::move(passes)) {}

  std::string name() const override {
    std::string out;
    for (const auto& p : passes_) {
      if (!out.empty()) out += "+";
      out += p->name();
    }
    return out;
  }

  Result<std::vector<Detection>> Detect(int frame_index,
                                        const cv::Mat& bgr) const override {
    std::vector<Detection> out;
    for (const auto& p : passes_) {
      GIST_ASSIGN_OR_RETURN(std::vector<Detection> d,
                            p->Detect(frame_index, bgr));
      out.insert(out.end(), d.begin(), d.end());
    }
    return out;
  }

 private:
  std::vector<std::unique_ptr<Detector>> passes_;
};

}  // namespace

std::string_view DetectionPassName(DetectionPass pass) {
  switch (pass) {
    case DetectionPass::kShelf:
      return "shelf";
    case DetectionPass::kProduce:
      return "produce";
  }
  return "unknown";
}

std::unique_ptr<Detector> CombineDetectors(
    std::vector<std::unique_ptr<Detector>> passes) {
  std::erase(passes, nullptr);
  return std::make_unique<CombinedDetector>(std::move(passes));
}

}  // namespace gist::semantic
