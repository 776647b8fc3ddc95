// One-shot semantic localization (paper §4.3, Algorithm 1): a single RGB
// frame → Detector → Labeler → sorted unique labels → TextEncoder → cosine
// similarity against every pose of the PoseMap → the top-k poses.
//
//   Localizer localizer(pose_map, encoder);
//   GIST_ASSIGN_OR_RETURN(auto labels,
//                         PerceiveFrame(capture, i, detector, labeler, opts));
//   QueryResult q = localizer.Query(labels, 5);
//   if (q.status == QueryStatus::kNoLabels) ...  // nothing to match
//   q.top[0].p_m, q.top[0].heading_rad, q.top[0].score
//
// The scan is brute force over the contiguous poses × dim float matrix: each
// score is a dot product (the rows and the query are unit vectors) with 32
// float partial sums fused-multiply-added in a fixed order (AVX2 + FMA when
// the CPU has them, the same arithmetic in scalar fmaf otherwise, so scores
// are bit-identical either way), rows split over `threads` workers when the
// matrix is large; the top-k keeps (score descending, pose index ascending),
// so the answer does not depend on the thread count.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/localize/pose_map.h"
#include "gist/localize/text_encoder.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/labeler.h"

namespace gist::localize {

struct Hypothesis {
  int pose = -1;  // index into PoseMap::poses
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  double heading_rad = 0;
  float score = 0;  // cosine similarity in [−1, 1]
};

// A domain outcome, not an error: the frame showed nothing to match.
enum class QueryStatus { kOk, kNoLabels };
std::string_view QueryStatusName(QueryStatus s);  // "ok", "no_labels"

struct QueryResult {
  QueryStatus status = QueryStatus::kOk;
  std::string text;              // the query document (LabelDocument)
  std::vector<float> embedding;  // dim floats
  std::vector<Hypothesis> top;   // best first; empty when kNoLabels
};

// Dot products of `query` (dim floats) with each of `rows` rows of `matrix`
// (rows × dim, row-major) into scores[0, rows).
void DotScores(const float* matrix,
               int64_t rows,
               int dim,
               const float* query,
               float* scores);
// The k best rows by dot product with `query`, (score desc, row asc), on
// `threads` workers (0 = hardware concurrency). Streams the matrix once.
std::vector<std::pair<int64_t, float>> TopKRows(const float* matrix,
                                                int64_t rows,
                                                int dim,
                                                const float* query,
                                                int k,
                                                int threads);

class Localizer {
 public:
  // `map` and `encoder` must outlive the localizer; the encoder must be the
  // one the map was built (or loaded) with.
  Localizer(const PoseMap& map, const TextEncoder& encoder);

  // Encodes label texts (LabelText of each answer, LabelDocument) and ranks
  // the poses. k is clamped to the pose count.
  QueryResult Query(const std::vector<semantic::ProductLabel>& labels,
                    int k) const;
  QueryResult QueryText(const std::string& document, int k) const;
  // The ranking alone, for an embedding already computed.
  std::vector<Hypothesis> TopK(std::span<const float> query, int k) const;
  // Every pose's cosine score (the particle filter's likelihood).
  void ScoreAll(std::span<const float> query, std::vector<float>* scores) const;

  const PoseMap& map() const { return map_; }

 private:
  const PoseMap& map_;
  const TextEncoder& encoder_;
};

// The perception half of a query: the detector's boxes on frame `frame`
// (those at least query_min_box_side_px on both sides), cropped like the
// mapping crops (5% padding), tiled into 5 × 5 mosaics and labelled, one
// labeller call per mosaic. Returns the answers that are products (and not
// blurry when query_skip_blurry). Errors: the frame index is out of range,
// the frame fails to load, a back end fails.
Result<std::vector<semantic::ProductLabel>> PerceiveFrame(
    const capture::Capture& capture,
    int frame,
    const semantic::Detector& detector,
    semantic::Labeler& labeler,
    const LocalizerOptions& options);

}  // namespace gist::localize
