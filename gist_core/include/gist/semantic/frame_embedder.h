// Whole-frame embeddings for keyframe selection and crop diversity (paper
// §3.2: DINOv3 vitb16, 768-d). The offline default is a classical global
// descriptor that needs no weights; an ONNX model runs through OpenCV DNN
// when the user gives one.
//
//   auto embedder = MakeClassicalEmbedder({});
//   GIST_ASSIGN_OR_RETURN(Embedding e, embedder->Embed(bgr));
//   double s = CosineSimilarity(e, previous);
//
// Embed() is const and thread-safe for both back ends (the ONNX one keeps a
// network per calling thread).
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"

namespace gist::semantic {

// L2-normalised feature vector.
using Embedding = std::vector<float>;

// Cosine similarity of two embeddings of equal length (their dot product when
// both are normalised); 0 when either is all zeros. GIST_CHECKs equal sizes.
double CosineSimilarity(const Embedding& a, const Embedding& b);

class FrameEmbedder {
 public:
  virtual ~FrameEmbedder() = default;
  // "classical" or "onnx:<file name>", recorded in map.json.
  virtual std::string name() const = 0;
  virtual int dim() const = 0;
  // `bgr`: CV_8UC3 of any size (a frame or a crop). Errors: empty or
  // wrong-typed image, a model that fails to run.
  virtual Result<Embedding> Embed(const cv::Mat& bgr) const = 0;
};

// The classical descriptor: the image is resized to work_width × work_height;
// the descriptor concatenates (a) a joint HSV colour histogram per cell of a
// colour_grid × colour_grid layout, (b) a histogram of gradient orientations
// weighted by magnitude per cell of a gradient_grid × gradient_grid layout,
// each block square-rooted (Hellinger) and the whole L2-normalised.
struct ClassicalEmbedderOptions {
  int work_width = 128;      // pixels, range [16, 1024]
  int work_height = 96;      // pixels, range [16, 1024]
  int colour_grid = 2;       // cells per side for colour histograms, [1, 8]
  int hue_bins = 8;          // [2, 32]
  int saturation_bins = 3;   // [1, 16]
  int value_bins = 3;        // [1, 16]
  int gradient_grid = 4;     // cells per side for gradient histograms, [1, 16]
  int orientation_bins = 8;  // unsigned orientations over 180°, [2, 36]

  Status Validate() const;
};
nlohmann::json ToJson(const ClassicalEmbedderOptions& o);
Result<ClassicalEmbedderOptions> ClassicalEmbedderOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

// Invalid options give an embedder whose Embed() returns the validation
// error (dim() 0). Cost: one INTER_AREA resize to the work size plus
// O(work pixels); ~1 ms for a 960×720 frame.
std::unique_ptr<FrameEmbedder> MakeClassicalEmbedder(
    const ClassicalEmbedderOptions& options);

// An ONNX image model (e.g. an exported DINO/ViT): input 1×3×H×W float RGB
// (the image resized to input_width × input_height, bilinear), the
// output flattened (a [1, D] or [1, tokens, D] output is taken as is, or its
// first token when cls_token is set) and L2-normalised.
struct OnnxEmbedderOptions {
  std::filesystem::path model;  // .onnx file
  int input_width = 224;
  int input_height = 224;
  // Per-channel normalisation of RGB in [0, 1]: (x − mean) / std (ImageNet).
  std::vector<double> mean = {0.485, 0.456, 0.406};
  std::vector<double> std = {0.229, 0.224, 0.225};
  bool cls_token = true;  // for [1, tokens, D] outputs: use token 0

  // InvalidArgument naming the field: sizes in [1, 4096], 3 means, 3
  // positive stds.
  Status Validate() const;
};
// Loads and test-runs the model once (so a wrong file fails here, naming it).
Result<std::unique_ptr<FrameEmbedder>> MakeOnnxEmbedder(
    const OnnxEmbedderOptions& options);

}  // namespace gist::semantic
