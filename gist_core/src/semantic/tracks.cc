#include "gist/semantic/tracks.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "gist/common/json_reader.h"
#include "gist/common/kd_tree_2d.h"
#include "gist/semantic/labeler.h"
#include "option_checks.h"

namespace gist::semantic {
namespace {

using Eigen::Vector2d;
using internal::InRange;
using internal::Median;

Status ValidateFields(std::string_view p, const TrackOptions& o) {
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "link_radius_m", o.link_radius_m, 0, 5, true));
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "max_height_gap_m", o.max_height_gap_m, 0, 2, true));
  GIST_RETURN_IF_ERROR(InRange(p, "min_overlap", o.min_overlap, 0, 1));
  GIST_RETURN_IF_ERROR(InRange(
      p, "min_appearance_similarity", o.min_appearance_similarity, 0, 1));
  GIST_RETURN_IF_ERROR(
      CheckOptionRange(p, "sharpness_scale", o.sharpness_scale, 0, 1e6, true));
  GIST_RETURN_IF_ERROR(
      InRange(p, "min_view_sharpness", o.min_view_sharpness, 0, 1e6));
  GIST_RETURN_IF_ERROR(
      InRange(p, "doubtful_sharpness", o.doubtful_sharpness, 0, 1e6));
  GIST_RETURN_IF_ERROR(
      InRange(p, "doubtful_frontality", o.doubtful_frontality, 0, 1));
  GIST_RETURN_IF_ERROR(
      InRange(p, "doubtful_completeness", o.doubtful_completeness, 0, 1));
  GIST_RETURN_IF_ERROR(
      InRange(p, "max_labeler_calls", o.max_labeler_calls, 0, 1e6));
  return Ok();
}

// Overlap of the two face segments along the longer one's direction, as a
// fraction of the shorter's length (1 when the shorter is a point).
double SegmentOverlap(const DetectionRecord& a, const DetectionRecord& b) {
  const double la = (a.right_m - a.left_m).norm();
  const double lb = (b.right_m - b.left_m).norm();
  const DetectionRecord& longer = la >= lb ? a : b;
  const double l = std::max(la, lb);
  if (l < 1e-6) return 1.0;
  const Vector2d u = (longer.right_m - longer.left_m) / l;
  auto interval = [&](const DetectionRecord& r) {
    const double s0 = u.dot(r.left_m - longer.left_m);
    const double s1 = u.dot(r.right_m - longer.left_m);
    return std::pair(std::min(s0, s1), std::max(s0, s1));
  };
  const auto [a0, a1] = interval(a);
  const auto [b0, b1] = interval(b);
  const double shorter = std::min(a1 - a0, b1 - b0);
  if (shorter < 1e-6) return 1.0;
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0)) / shorter;
}

bool SameProduct(const DetectionRecord& a,
                 const DetectionRecord& b,
                 const TrackOptions& o) {
  if (a.frame == b.frame || a.pass != b.pass) return false;
  if (std::abs(a.height_m - b.height_m) > o.max_height_gap_m) return false;
  if (SegmentOverlap(a, b) < o.min_overlap) return false;
  if (o.min_appearance_similarity > 0 && !a.appearance.empty() &&
      a.appearance.size() == b.appearance.size() &&
      CosineSimilarity(a.appearance, b.appearance) <
          o.min_appearance_similarity) {
    return false;
  }
  return true;
}

// The track's view of highest ViewScore among those sharper than
// min_view_sharpness and not from a frame in `used_frames` (ties: the lower
// record); -1 when there is none. `score` receives its score.
int BestView(const std::vector<DetectionRecord>& records,
             const ProductTrack& t,
             const TrackOptions& options,
             const std::vector<int>& used_frames,
             double* score) {
  double largest = 0;
  for (int v : t.views) largest = std::max(largest, records[v].box.area());
  int best = -1;
  *score = -1;
  for (int v : t.views) {
    const DetectionRecord& r = records[v];
    if (r.sharpness < options.min_view_sharpness ||
        std::find(used_frames.begin(), used_frames.end(), r.frame) !=
            used_frames.end()) {
      continue;
    }
    const double s = ViewScore(r, largest, options);
    if (s > *score) {
      best = v;
      *score = s;
    }
  }
  return best;
}

}  // namespace

Status TrackOptions::Validate() const {
  return ValidateFields("tracks", *this);
}

nlohmann::json ToJson(const TrackOptions& o) {
  return {{"link_radius_m", o.link_radius_m},
          {"max_height_gap_m", o.max_height_gap_m},
          {"min_overlap", o.min_overlap},
          {"min_appearance_similarity", o.min_appearance_similarity},
          {"sharpness_scale", o.sharpness_scale},
          {"min_view_sharpness", o.min_view_sharpness},
          {"doubtful_sharpness", o.doubtful_sharpness},
          {"doubtful_frontality", o.doubtful_frontality},
          {"doubtful_completeness", o.doubtful_completeness},
          {"max_labeler_calls", o.max_labeler_calls},
          {"relabel_doubtful_answers", o.relabel_doubtful_answers}};
}

Result<TrackOptions> TrackOptionsFromJson(const nlohmann::json& j,
                                          std::string_view source) {
  TrackOptions o;
  if (!j.is_object()) {
    return InvalidArgument(std::string(source) + ": must be an object");
  }
  JsonReader r(j, std::string(source));
  r.Optional("link_radius_m", o.link_radius_m);
  r.Optional("max_height_gap_m", o.max_height_gap_m);
  r.Optional("min_overlap", o.min_overlap);
  r.Optional("min_appearance_similarity", o.min_appearance_similarity);
  r.Optional("sharpness_scale", o.sharpness_scale);
  r.Optional("min_view_sharpness", o.min_view_sharpness);
  r.Optional("doubtful_sharpness", o.doubtful_sharpness);
  r.Optional("doubtful_frontality", o.doubtful_frontality);
  r.Optional("doubtful_completeness", o.doubtful_completeness);
  internal::OptionalInt(
      r, "max_labeler_calls", o.max_labeler_calls, 0, 1000000);
  r.Optional("relabel_doubtful_answers", o.relabel_doubtful_answers);
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_RETURN_IF_ERROR(ValidateFields(source, o));
  return o;
}

Result<TrackSet> BuildTracks(const std::vector<DetectionRecord>& records,
                             const TrackOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  TrackSet out;
  std::vector<int> located;
  std::vector<Vector2d> points;
  for (size_t i = 0; i < records.size(); ++i) {
    if (!records[i].located) {
      ++out.unlocated;
      continue;
    }
    located.push_back(static_cast<int>(i));
    points.push_back(records[i].centre_m);
  }
  const KdTree2d tree(points);
  std::vector<int> parent(located.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const double r2 = options.link_radius_m * options.link_radius_m;
  std::vector<int> near;
  for (size_t i = 0; i < located.size(); ++i) {
    near.clear();
    tree.Radius(points[i], r2, &near);
    for (int k : near) {
      if (k <= static_cast<int>(i)) continue;
      if (!SameProduct(records[located[i]], records[located[k]], options))
        continue;
      const int a = find(static_cast<int>(i)), b = find(k);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  // Roots are the smallest member, so ascending roots = first detection.
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < located.size(); ++i)
    groups[find(static_cast<int>(i))].push_back(located[i]);
  for (auto& [root, views] : groups) {
    ProductTrack t;
    t.id = static_cast<int>(out.tracks.size());
    t.pass = records[views.front()].pass;
    std::vector<double> xs, ys, hs;
    for (int v : views) {
      xs.push_back(records[v].centre_m.x());
      ys.push_back(records[v].centre_m.y());
      hs.push_back(records[v].height_m);
    }
    t.position_m = {Median(xs), Median(ys)};
    t.height_m = Median(hs);
    t.views = std::move(views);
    out.tracks.push_back(std::move(t));
  }
  return out;
}

double ViewScore(const DetectionRecord& r,
                 double largest_area_px,
                 const TrackOptions& options) {
  const double s = r.sharpness / (r.sharpness + options.sharpness_scale);
  double a = largest_area_px > 0 ? r.box.area() / largest_area_px : 1.0;
  if (r.touches_border) a *= 0.5;
  return s * r.frontality * std::min(1.0, a);
}

std::string_view UnlabelledReasonName(UnlabelledReason r) {
  return r == UnlabelledReason::kBlurred ? "blurred" : "budget";
}

TrackSelection SelectTrackViews(const std::vector<DetectionRecord>& records,
                                const TrackSet& tracks,
                                const TrackOptions& options,
                                int cells_per_call) {
  struct Candidate {
    TrackView view;
    double score = 0;
  };
  std::vector<Candidate> first, second;
  TrackSelection out;
  std::vector<bool> blurred(tracks.tracks.size(), false);
  for (const ProductTrack& t : tracks.tracks) {
    double largest = 0, sharpest = 0;
    for (int v : t.views) {
      largest = std::max(largest, records[v].box.area());
      sharpest = std::max(sharpest, records[v].sharpness);
    }
    if (sharpest < options.min_view_sharpness) {
      blurred[t.id] = true;
      continue;
    }
    double best_score = 0;
    const int best = BestView(records, t, options, {}, &best_score);
    first.push_back({{t.id, best, false}, best_score});
    const DetectionRecord& b = records[best];
    double completeness = largest > 0 ? b.box.area() / largest : 1.0;
    if (b.touches_border) completeness *= 0.5;
    const bool doubtful = b.sharpness < options.doubtful_sharpness ||
                          b.frontality < options.doubtful_frontality ||
                          completeness < options.doubtful_completeness;
    if (!doubtful) continue;
    double next_score = 0;
    const int next = BestView(records, t, options, {b.frame}, &next_score);
    if (next >= 0) second.push_back({{t.id, next, true}, next_score});
  }
  const auto by_score = [](const Candidate& a, const Candidate& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.view.track < b.view.track;
  };
  std::sort(first.begin(), first.end(), by_score);
  std::sort(second.begin(), second.end(), by_score);
  size_t cells = first.size() + second.size();
  if (options.max_labeler_calls > 0) {
    cells = std::min(cells,
                     static_cast<size_t>(options.max_labeler_calls) *
                         static_cast<size_t>(std::max(1, cells_per_call)));
  }
  std::vector<bool> labelled(tracks.tracks.size(), false);
  for (const Candidate& c : first) {
    if (out.views.size() >= cells) break;
    out.views.push_back(c.view);
    labelled[c.view.track] = true;
  }
  for (const Candidate& c : second) {
    if (out.views.size() >= cells) break;
    out.views.push_back(c.view);
    ++out.doubtful;
  }
  for (const ProductTrack& t : tracks.tracks) {
    if (blurred[t.id]) {
      out.unlabelled.push_back({t.id, UnlabelledReason::kBlurred});
    } else if (!labelled[t.id]) {
      out.unlabelled.push_back({t.id, UnlabelledReason::kBudget});
    }
  }
  return out;
}

bool DoubtfulAnswer(const ProductLabel& label) {
  return label.is_product &&
         (label.name.empty() || label.brand.empty() || label.blurry);
}

std::vector<TrackView> DoubtfulAnswerViews(
    const std::vector<DetectionRecord>& records,
    const TrackSet& tracks,
    const std::vector<TrackView>& labelled,
    const std::vector<ProductLabel>& labels,
    const TrackOptions& options,
    size_t max_views) {
  GIST_CHECK(labelled.size() == labels.size(), "views and labels differ");
  // Per track: answered at all, any sure answer, the frames used.
  std::vector<int> answered(tracks.tracks.size(), 0);
  std::vector<bool> sure(tracks.tracks.size(), false);
  std::vector<std::vector<int>> frames(tracks.tracks.size());
  for (size_t i = 0; i < labelled.size(); ++i) {
    const int t = labelled[i].track;
    GIST_CHECK(t >= 0 && t < static_cast<int>(tracks.tracks.size()),
               "view of a missing track");
    frames[t].push_back(records[labelled[i].record].frame);
    if (!labels[i].is_product) continue;
    ++answered[t];
    if (!DoubtfulAnswer(labels[i])) sure[t] = true;
  }
  struct Candidate {
    TrackView view;
    double score = 0;
  };
  std::vector<Candidate> candidates;
  for (const ProductTrack& t : tracks.tracks) {
    if (answered[t.id] == 0 || sure[t.id]) continue;
    double best_score = 0;
    const int best = BestView(records, t, options, frames[t.id], &best_score);
    if (best >= 0) candidates.push_back({{t.id, best, true}, best_score});
  }
  std::sort(candidates.begin(),
            candidates.end(),
            [](const Candidate& a, const Candidate& b) {
              if (a.score != b.score) return a.score > b.score;
              return a.view.track < b.view.track;
            });
  std::vector<TrackView> out;
  for (const Candidate& c : candidates) {
    if (out.size() >= max_views) break;
    out.push_back(c.view);
  }
  return out;
}

}  // namespace gist::semantic
