// Keyframe selection (paper §3.2): every frame is embedded, and a sequential
// cosine filter keeps a frame when its similarity to the last kept keyframe
// falls below a threshold. The first frame is always kept.
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/semantic/frame_embedder.h"

namespace gist::semantic {

struct KeyframeOptions {
  // Keep a frame when cos(frame, last keyframe) < this. Range (0, 1].
  //
  // The paper uses 0.85 with DINOv3 and keeps 660 of 8,668 frames (7.6 %,
  // a 92.4 % reduction). This default is for the classical descriptor
  // (ClassicalEmbedderOptions defaults, frames decoded at decode_reduction
  // 4), whose similarities between views of a shop sit lower than DINOv3's:
  // calibrated to the paper's share on the simulated paper-grocery walk
  // (`gist generate paper-grocery`, then `gist render`: 8,700 frames of
  // 960×720 JPEG at 10 fps). Every frame was embedded once and
  // FilterSequential run for thresholds 0.300 … 0.999 in steps of 0.001 (the
  // disabled test KeyframesCalibration.DISABLED_KeepShareOnCapture); 0.781
  // keeps 661 of 8,700 frames (7.60 %). Neighbours: 0.700 → 3.89 %, 0.750 →
  // 5.97 %, 0.770 → 7.18 %, 0.775 → 7.53 %, 0.778 → 7.43 %, 0.785 → 7.85 %,
  // 0.790 → 7.98 %, 0.800 → 8.55 %, 0.850 → 12.80 %, 0.900 → 19.46 % (the
  // count is not monotone at the 0.001 scale: a different keyframe early
  // changes the later comparisons). The simulator's odometry drift does not
  // change the RGB, so the drift-free render gives the same counts. With an
  // ONNX DINO embedder set 0.85, the paper's value.
  double similarity_threshold = 0.781;
  // Consider every frame_stride-th frame only (1 = all). Range [1, 1000].
  int frame_stride = 1;
  // Frames are decoded at 1/decode_reduction of their size (JPEG: in the DCT
  // domain, about 4× faster at 4 than a full decode; the descriptor works on
  // 128×96 anyway). 1, 2, 4 or 8.
  int decode_reduction = 4;
  // Worker threads for embedding (0 = hardware concurrency). Range [0, 256].
  int threads = 0;

  Status Validate() const;
};
nlohmann::json ToJson(const KeyframeOptions& o);
Result<KeyframeOptions> KeyframeOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source);

// Indices kept by the sequential filter over `embeddings` (in order).
std::vector<int> FilterSequential(const std::vector<Embedding>& embeddings,
                                  double similarity_threshold);

struct KeyframeSelection {
  std::vector<int> keyframes;  // capture frame indices, increasing
  int frames_considered = 0;
  double embed_seconds = 0;  // wall time of loading + embedding (not in JSON)
  double frames_per_second() const {
    return embed_seconds > 0 ? frames_considered / embed_seconds : 0;
  }
};

// Loads every considered frame's RGB (in parallel, `threads` workers claiming
// frames in order), embeds it, filters. The result does not depend on the
// thread count. The capture's last frame is dropped when its RGB file is
// missing (real captures can be one frame short). Errors: invalid options, a
// capture without RGB, a frame that fails to load (naming the file; the
// lowest failing frame's error). Progress step "keyframes".
Result<KeyframeSelection> SelectKeyframes(const capture::Capture& capture,
                                          const FrameEmbedder& embedder,
                                          const KeyframeOptions& options,
                                          Progress& progress);

}  // namespace gist::semantic
