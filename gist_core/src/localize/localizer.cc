#include "gist/localize/localizer.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "gist/common/strings.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/mosaic.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define GIST_LOCALIZE_X86 1
#endif

namespace gist::localize {
namespace {

constexpr int kLanes = 32;

// The lanes' fixed reduction tree (both code paths end here).
inline float ReduceLanes(float* acc) {
  for (int s = kLanes / 2; s > 0; s /= 2)
    for (int j = 0; j < s; ++j) acc[j] += acc[j + s];
  return acc[0];
}

// Lane j accumulates the products of elements i ≡ j (mod 32), in order.
float DotScalar(const float* a, const float* b, int dim) {
  float acc[kLanes] = {};
  for (int i = 0; i < dim; ++i)
    acc[i % kLanes] = std::fmaf(a[i], b[i], acc[i % kLanes]);
  return ReduceLanes(acc);
}

void DotScoresScalar(
    const float* m, int64_t rows, int dim, const float* q, float* out) {
  for (int64_t r = 0; r < rows; ++r)
    out[r] = DotScalar(m + r * static_cast<int64_t>(dim), q, dim);
}

#ifdef GIST_LOCALIZE_X86
__attribute__((target("avx2,fma"))) void DotScoresAvx2(
    const float* m, int64_t rows, int dim, const float* q, float* out) {
  const int body = dim / kLanes * kLanes;
  for (int64_t r = 0; r < rows; ++r) {
    const float* a = m + r * static_cast<int64_t>(dim);
    __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps(),
           s2 = _mm256_setzero_ps(), s3 = _mm256_setzero_ps();
    for (int i = 0; i < body; i += kLanes) {
      s0 = _mm256_fmadd_ps(_mm256_loadu_ps(a + i), _mm256_loadu_ps(q + i), s0);
      s1 = _mm256_fmadd_ps(
          _mm256_loadu_ps(a + i + 8), _mm256_loadu_ps(q + i + 8), s1);
      s2 = _mm256_fmadd_ps(
          _mm256_loadu_ps(a + i + 16), _mm256_loadu_ps(q + i + 16), s2);
      s3 = _mm256_fmadd_ps(
          _mm256_loadu_ps(a + i + 24), _mm256_loadu_ps(q + i + 24), s3);
    }
    alignas(32) float acc[kLanes];
    _mm256_store_ps(acc, s0);
    _mm256_store_ps(acc + 8, s1);
    _mm256_store_ps(acc + 16, s2);
    _mm256_store_ps(acc + 24, s3);
    for (int i = body; i < dim; ++i)
      acc[i - body] = std::fmaf(a[i], q[i], acc[i - body]);
    out[r] = ReduceLanes(acc);
  }
}

bool HasAvx2() {
  static const bool has =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

struct Best {
  int64_t row;
  float score;
};
inline bool Better(const Best& a, const Best& b) {
  return a.score != b.score ? a.score > b.score : a.row < b.row;
}

// Keeps the k best of rows [begin, end) in `best` (sorted best first).
void ScanRange(const float* m,
               int64_t begin,
               int64_t end,
               int dim,
               const float* q,
               int k,
               std::vector<Best>* best) {
  constexpr int64_t kBlock = 256;
  float scores[kBlock];
  best->clear();
  for (int64_t b = begin; b < end; b += kBlock) {
    const int64_t n = std::min(kBlock, end - b);
    DotScores(m + b * static_cast<int64_t>(dim), n, dim, q, scores);
    for (int64_t i = 0; i < n; ++i) {
      const Best c{b + i, scores[i]};
      if (static_cast<int>(best->size()) == k && !Better(c, best->back()))
        continue;
      auto it = std::upper_bound(best->begin(), best->end(), c, Better);
      best->insert(it, c);
      if (static_cast<int>(best->size()) > k) best->pop_back();
    }
  }
}

}  // namespace

std::string_view QueryStatusName(QueryStatus s) {
  return s == QueryStatus::kOk ? "ok" : "no_labels";
}

void DotScores(const float* matrix,
               int64_t rows,
               int dim,
               const float* query,
               float* scores) {
#ifdef GIST_LOCALIZE_X86
  if (HasAvx2()) {
    DotScoresAvx2(matrix, rows, dim, query, scores);
    return;
  }
#endif
  DotScoresScalar(matrix, rows, dim, query, scores);
}

std::vector<std::pair<int64_t, float>> TopKRows(const float* matrix,
                                                int64_t rows,
                                                int dim,
                                                const float* query,
                                                int k,
                                                int threads) {
  std::vector<std::pair<int64_t, float>> out;
  if (rows <= 0 || k <= 0) return out;
  k = static_cast<int>(std::min<int64_t>(k, rows));
  if (threads <= 0)
    threads =
        std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // Below ~1M floats a thread costs more than it saves.
  if (rows * static_cast<int64_t>(dim) < (int64_t{1} << 20)) threads = 1;
  threads = static_cast<int>(std::min<int64_t>(threads, rows));
  std::vector<std::vector<Best>> parts(threads);
  if (threads == 1) {
    ScanRange(matrix, 0, rows, dim, query, k, &parts[0]);
  } else {
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
      const int64_t b = rows * t / threads, e = rows * (t + 1) / threads;
      workers.emplace_back(
          [&, t, b, e] { ScanRange(matrix, b, e, dim, query, k, &parts[t]); });
    }
    for (auto& w : workers) w.join();
  }
  std::vector<Best> all;
  for (const auto& p : parts) all.insert(all.end(), p.begin(), p.end());
  std::sort(all.begin(), all.end(), Better);
  all.resize(std::min<size_t>(all.size(), k));
  for (const Best& b : all) out.push_back({b.row, b.score});
  return out;
}

Localizer::Localizer(const PoseMap& map, const TextEncoder& encoder)
    : map_(map), encoder_(encoder) {
  GIST_CHECK(encoder.dim() == map.dim,
             "Localizer: the encoder's dim differs from the pose map's");
}

std::vector<Hypothesis> Localizer::TopK(std::span<const float> query,
                                        int k) const {
  GIST_CHECK(static_cast<int>(query.size()) == map_.dim,
             "Localizer::TopK: query size differs from the map's dim");
  std::vector<Hypothesis> top;
  for (const auto& [row, score] : TopKRows(map_.embeddings.data(),
                                           map_.size(),
                                           map_.dim,
                                           query.data(),
                                           k,
                                           map_.options.threads)) {
    const Pose& p = map_.poses[row];
    top.push_back({static_cast<int>(row), p.p_m, p.heading_rad, score});
  }
  return top;
}

void Localizer::ScoreAll(std::span<const float> query,
                         std::vector<float>* scores) const {
  GIST_CHECK(static_cast<int>(query.size()) == map_.dim,
             "Localizer::ScoreAll: query size differs from the map's dim");
  scores->resize(map_.size());
  DotScores(map_.embeddings.data(),
            map_.size(),
            map_.dim,
            query.data(),
            scores->data());
}

QueryResult Localizer::QueryText(const std::string& document, int k) const {
  QueryResult q;
  q.text = document;
  q.embedding.assign(map_.dim, 0.0f);
  encoder_.Encode(document, q.embedding);
  bool any = false;
  for (float v : q.embedding) any = any || v != 0.0f;
  if (!any || map_.size() == 0) {
    q.status = QueryStatus::kNoLabels;
    return q;
  }
  q.top = TopK(q.embedding, k);
  return q;
}

QueryResult Localizer::Query(const std::vector<semantic::ProductLabel>& labels,
                             int k) const {
  std::vector<std::string> texts;
  for (const auto& l : labels) texts.push_back(LabelText(l, map_.options));
  return QueryText(LabelDocument(std::move(texts)), k);
}

Result<std::vector<semantic::ProductLabel>> PerceiveFrame(
    const capture::Capture& capture,
    int frame,
    const semantic::Detector& detector,
    semantic::Labeler& labeler,
    const LocalizerOptions& options) {
  if (frame < 0 || frame >= capture.size()) {
    return InvalidArgument(StrFormat("%s: frame %d is out of range [0, %d)",
                                     capture.dir().string().c_str(),
                                     frame,
                                     capture.size()));
  }
  GIST_ASSIGN_OR_RETURN(cv::Mat bgr, capture.LoadRgb(frame));
  GIST_ASSIGN_OR_RETURN(auto detections, detector.Detect(frame, bgr));
  std::vector<semantic::Crop> crops;
  for (size_t i = 0; i < detections.size(); ++i) {
    const semantic::Detection& d = detections[i];
    if (d.box.width < options.query_min_box_side_px ||
        d.box.height < options.query_min_box_side_px)
      continue;
    constexpr double kPadding = 0.05;  // as the mapping crops
    const double px = d.box.width * kPadding, py = d.box.height * kPadding;
    const cv::Rect box =
        cv::Rect(cv::Point(static_cast<int>(std::floor(d.box.x - px)),
                           static_cast<int>(std::floor(d.box.y - py))),
                 cv::Point(static_cast<int>(std::ceil(d.box.br().x + px)),
                           static_cast<int>(std::ceil(d.box.br().y + py)))) &
        cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (box.empty()) continue;
    semantic::Crop c;
    c.frame = frame;
    c.detection = static_cast<int>(i);
    c.pass = d.pass;
    c.box = box;
    c.detection_box = d.box;
    c.confidence = d.confidence;
    c.image = bgr(box).clone();
    c.sharpness = semantic::LaplacianVariance(c.image);
    crops.push_back(std::move(c));
  }
  std::vector<semantic::ProductLabel> out;
  if (crops.empty()) return out;
  GIST_ASSIGN_OR_RETURN(
      auto mosaics, semantic::BuildMosaics(crops, semantic::MosaicOptions{}));
  for (const semantic::Mosaic& m : mosaics) {
    semantic::LabelRequest req;
    req.mosaic = &m;
    for (int ci : m.crops) req.cells.push_back(&crops[ci]);
    GIST_ASSIGN_OR_RETURN(auto labels, labeler.Label(req));
    if (labels.size() != req.cells.size()) {
      return FailedPrecondition(StrFormat(
          "labeller %s answered %zu cells for a mosaic of %zu (frame %d)",
          labeler.name().c_str(),
          labels.size(),
          req.cells.size(),
          frame));
    }
    for (auto& l : labels) {
      if (!l.is_product) continue;
      if (options.query_skip_blurry && l.blurry) continue;
      out.push_back(std::move(l));
    }
  }
  return out;
}

}  // namespace gist::localize
