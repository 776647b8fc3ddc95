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
  // Keep a frame when cos(frame, last keyframe) < this. The paper uses 0.85
  // with DINOv3; the classical descriptor's similarities sit higher, so its
  // default is calibrated to give the paper's share on paper-grocery (8,668
  // → 660 frames, 92.4 % reduction); see keyframes.cc for how. Range (0, 1].
  double similarity_threshold = 0.85;
  // Consider every frame_stride-th frame only (1 = all). Range [1, 1000].
  int frame_stride = 1;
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
