#include "gist/semantic/keyframes.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "option_checks.h"

// Calibration of the default KeyframeOptions::similarity_threshold (0.781)
// for the classical descriptor with its default options (frames decoded at
// decode_reduction 4), as keyframes.h
// records: the simulated paper-grocery capture (seed as `gist generate
// paper-grocery` writes it, rendered by `gist render`, 8,700 frames) was
// embedded once and FilterSequential swept over thresholds 0.300 … 0.999;
// 0.781 keeps 661 frames (7.60 %), the paper's 660 / 8,668 (7.61 %). To
// redo it (e.g. after changing the descriptor):
//   GIST_CALIBRATION_CAPTURE=<capture dir> gist_core_tests
//       --gtest_also_run_disabled_tests --gtest_filter='*KeepShareOnCapture'
// prints the share kept per threshold and the closest one.

namespace gist::semantic {
namespace {

using internal::Field;
using internal::OptionalInt;

Status ValidateFields(std::string_view p, const KeyframeOptions& o) {
  if (!(o.similarity_threshold > 0 && o.similarity_threshold <= 1)) {
    std::ostringstream msg;
    msg << Field(p, "similarity_threshold") << " = " << o.similarity_threshold
        << ": must be in (0, 1]";
    return InvalidArgument(msg.str());
  }
  if (o.frame_stride < 1 || o.frame_stride > 1000) {
    return InvalidArgument(StrFormat("%s = %d: must be in [1, 1000]",
                                     Field(p, "frame_stride").c_str(),
                                     o.frame_stride));
  }
  if (o.decode_reduction != 1 && o.decode_reduction != 2 &&
      o.decode_reduction != 4 && o.decode_reduction != 8) {
    return InvalidArgument(StrFormat("%s = %d: must be 1, 2, 4 or 8",
                                     Field(p, "decode_reduction").c_str(),
                                     o.decode_reduction));
  }
  if (o.threads < 0 || o.threads > 256) {
    return InvalidArgument(StrFormat("%s = %d: must be in [0, 256]",
                                     Field(p, "threads").c_str(),
                                     o.threads));
  }
  return Ok();
}

}  // namespace

Status KeyframeOptions::Validate() const {
  return ValidateFields("keyframes", *this);
}

nlohmann::json ToJson(const KeyframeOptions& o) {
  return nlohmann::json{
      {"similarity_threshold", o.similarity_threshold},
      {"frame_stride", o.frame_stride},
      {"decode_reduction", o.decode_reduction},
      {"threads", o.threads},
  };
}

Result<KeyframeOptions> KeyframeOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source) {
  KeyframeOptions o;
  if (!j.is_object()) {
    return InvalidArgument(std::string(source) + ": must be an object");
  }
  JsonReader r(j, std::string(source));
  r.Optional("similarity_threshold", o.similarity_threshold);
  OptionalInt(r, "frame_stride", o.frame_stride, 1, 1000);
  OptionalInt(r, "decode_reduction", o.decode_reduction, 1, 8);
  OptionalInt(r, "threads", o.threads, 0, 256);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

std::vector<int> FilterSequential(const std::vector<Embedding>& embeddings,
                                  double similarity_threshold) {
  std::vector<int> kept;
  if (embeddings.empty()) return kept;
  kept.push_back(0);
  for (size_t i = 1; i < embeddings.size(); ++i) {
    const Embedding& last = embeddings[static_cast<size_t>(kept.back())];
    if (CosineSimilarity(embeddings[i], last) < similarity_threshold) {
      kept.push_back(static_cast<int>(i));
    }
  }
  return kept;
}

Result<KeyframeSelection> SelectKeyframes(const capture::Capture& capture,
                                          const FrameEmbedder& embedder,
                                          const KeyframeOptions& options,
                                          Progress& progress) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (!capture.has_rgb()) {
    return FailedPrecondition(
        StrFormat("%s: the capture has no RGB frames; keyframes need them",
                  capture.dir().string().c_str()));
  }
  std::vector<int> considered;
  for (int i = 0; i < capture.size(); i += options.frame_stride) {
    considered.push_back(i);
  }
  const int n = static_cast<int>(considered.size());
  KeyframeSelection selection;
  selection.frames_considered = n;
  if (n == 0) return selection;

  int threads = options.threads;
  if (threads == 0) {
    threads =
        std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  }
  threads = std::min(threads, n);

  const auto start = std::chrono::steady_clock::now();
  progress.Begin("keyframes", n);
  std::vector<Embedding> embeddings(static_cast<size_t>(n));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  int error_k = std::numeric_limits<int>::max();
  std::optional<Error> error;
  std::atomic<bool> last_missing{false};
  // Frames are claimed in increasing order, so every frame before a failing
  // one has been attempted: the error of the lowest failing frame is the one
  // reported, whatever the timing.
  auto run = [&] {
    while (!failed.load(std::memory_order_relaxed)) {
      const int k = next.fetch_add(1);
      if (k >= n) return;
      Result<Embedding> e = [&]() -> Result<Embedding> {
        GIST_ASSIGN_OR_RETURN(
            cv::Mat bgr,
            capture.LoadRgb(considered[static_cast<size_t>(k)],
                            options.decode_reduction));
        Result<Embedding> out = embedder.Embed(bgr);
        if (!out) {
          return std::unexpected(out.error().WithContext(
              StrFormat("frame %d", considered[static_cast<size_t>(k)])));
        }
        return out;
      }();
      if (!e && e.error().code == ErrorCode::kNotFound &&
          considered[static_cast<size_t>(k)] == capture.size() - 1) {
        // Real captures can be one RGB frame short; that frame is dropped.
        last_missing = true;
        progress.Advance();
        continue;
      }
      if (!e) {
        std::lock_guard lock(mu);
        if (k < error_k) {
          error_k = k;
          error = std::move(e).error();
        }
        failed = true;
        return;
      }
      embeddings[static_cast<size_t>(k)] = std::move(*e);
      progress.Advance();
    }
  };
  if (threads == 1) {
    run();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<size_t>(threads));
    for (int t = 0; t < threads; ++t) pool.emplace_back(run);
    for (std::thread& t : pool) t.join();
  }
  progress.End();
  if (error) return std::unexpected(*error);
  selection.embed_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();

  if (last_missing) {
    embeddings.pop_back();
    considered.pop_back();
    selection.frames_considered = n - 1;
  }
  for (int k : FilterSequential(embeddings, options.similarity_threshold)) {
    selection.keyframes.push_back(considered[static_cast<size_t>(k)]);
  }
  return selection;
}

}  // namespace gist::semantic
