#include "gist/metrics/search_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <unordered_map>

#include "gist/common/strings.h"
#include "gist/metrics/product_metrics.h"

namespace gist::metrics {
namespace {

// What a map label must get right for an entry to count as the answer.
enum class Need { kExact, kBrand, kAny };

Need NeedOf(const scenes::SkuPredicate& p) {
  if (p.product_type) return Need::kExact;
  if (p.brand) return Need::kBrand;
  return Need::kAny;
}

bool Satisfies(LabelMatch m, Need need) {
  switch (need) {
    case Need::kExact:
      return m == LabelMatch::kExact;
    case Need::kBrand:
      return m == LabelMatch::kExact || m == LabelMatch::kBrandOnly;
    case Need::kAny:
      return m != LabelMatch::kWrong;
  }
  return false;
}

struct Instance {
  Eigen::Vector2d p_m;
  const scenes::Sku* sku;
  Need need;
};

// Ground-truth zone id at p (or the nearest zone cell within search_m).
std::string ZoneAt(const SearchTruth& t, const Eigen::Vector2d& p) {
  const cv::Mat& raster = *t.zone_raster;
  const map::OccupancyGrid& grid = *t.grid;
  auto value = [&](int c, int r) -> int {
    if (!grid.Contains(c, r) || r >= raster.rows || c >= raster.cols) return 0;
    return raster.depth() == CV_8U ? raster.at<uint8_t>(r, c)
                                   : raster.at<uint16_t>(r, c);
  };
  const Eigen::Vector2i cell = grid.CellOf(p);
  const int reach =
      static_cast<int>(std::ceil(t.zone_search_m / grid.resolution_m()));
  int best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int dr = -reach; dr <= reach; ++dr) {
    for (int dc = -reach; dc <= reach; ++dc) {
      const double d2 = double(dr) * dr + double(dc) * dc;
      if (d2 > double(reach) * reach || d2 >= best_d2) continue;
      const int v = value(cell.x() + dc, cell.y() + dr);
      if (v == 0) continue;
      best = v;
      best_d2 = d2;
    }
  }
  if (best == 0 || best > static_cast<int>(t.scene->zones.size())) return "";
  return t.scene->zones[best - 1].id;
}

struct Candidate {
  semantic::TargetKind kind;
  Eigen::Vector2d p_m;
  std::optional<semantic::ProductLabel> label;  // a product target's
};

// The free cell of `g` nearest p within max_m (ties: the first in row-major
// order), if any.
std::optional<Eigen::Vector2i> NearestFree(const map::OccupancyGrid& g,
                                           const Eigen::Vector2d& p,
                                           double max_m) {
  const Eigen::Vector2i c = g.CellOf(p);
  const int reach = static_cast<int>(std::ceil(max_m / g.resolution_m()));
  std::optional<Eigen::Vector2i> best;
  int best_d2 = reach * reach + 1;
  for (int dr = -reach; dr <= reach; ++dr) {
    for (int dc = -reach; dc <= reach; ++dc) {
      const int d2 = dr * dr + dc * dc;
      if (d2 >= best_d2) continue;
      const int col = c.x() + dc, row = c.y() + dr;
      if (!g.Contains(col, row) || g.at(col, row) != map::Cell::kFree) continue;
      best = Eigen::Vector2i(col, row);
      best_d2 = d2;
    }
  }
  return best;
}

// Walking distances (m) from `start` over the free cells of `g`,
// 8-connected (diagonals √2 cells), out to limit_m; key row * width + col.
std::unordered_map<int, double> WalkFrom(const map::OccupancyGrid& g,
                                         const Eigen::Vector2i& start,
                                         double limit_m) {
  const double res = g.resolution_m();
  std::unordered_map<int, double> dist;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const int w = g.width();
  const int s = start.y() * w + start.x();
  dist[s] = 0.0;
  open.push({0.0, s});
  while (!open.empty()) {
    const auto [d, k] = open.top();
    open.pop();
    if (d > dist[k]) continue;
    const int col = k % w, row = k / w;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int c2 = col + dc, r2 = row + dr;
        if (!g.Contains(c2, r2) || g.at(c2, r2) != map::Cell::kFree) continue;
        const double nd = d + res * ((dr != 0 && dc != 0) ? M_SQRT2 : 1.0);
        if (nd > limit_m) continue;
        const int k2 = r2 * w + c2;
        const auto it = dist.find(k2);
        if (it != dist.end() && it->second <= nd) continue;
        dist[k2] = nd;
        open.push({nd, k2});
      }
    }
  }
  return dist;
}

// The strict reading of one candidate (see search_metrics.h); `walk_m` gets
// the walk to the nearest instance its label names (NaN: none in reach).
std::string StrictOutcome(
    const Candidate& c,
    const std::vector<Instance>& instances,
    const std::vector<std::optional<Eigen::Vector2i>>& access,
    bool mapped,
    bool zone_ok,
    const SearchTruth& t,
    double* walk_m) {
  *walk_m = std::numeric_limits<double>::quiet_NaN();
  if (c.kind == semantic::TargetKind::kZone) {
    if (!mapped && zone_ok) return "fallback_correct";
    return mapped ? "missed_mapped" : "wrong_zone";
  }
  const std::optional<Eigen::Vector2i> start =
      c.label ? NearestFree(*t.grid, c.p_m, t.access_search_m) : std::nullopt;
  if (start) {
    const auto dist = WalkFrom(*t.grid, *start, t.strict_walk_m);
    for (size_t i = 0; i < instances.size(); ++i) {
      if (!access[i]) continue;
      if (!Satisfies(MatchLabel(*c.label, *instances[i].sku, *t.scene),
                     instances[i].need))
        continue;
      const auto it =
          dist.find(access[i]->y() * t.grid->width() + access[i]->x());
      if (it == dist.end()) continue;
      if (!std::isfinite(*walk_m) || it->second < *walk_m) *walk_m = it->second;
    }
  }
  return std::isfinite(*walk_m) ? "exact_hit" : "wrong_product";
}

TargetScore ScoreTarget(const scenes::QueryTarget& target,
                        const std::vector<Candidate>& candidates,
                        const SearchTruth& t,
                        const std::vector<std::vector<int>>& placements_of) {
  TargetScore s;
  s.label = target.label;
  s.instance_distance_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<Instance> instances;
  std::set<std::string> zones(target.zones.begin(), target.zones.end());
  for (size_t k = 0; k < t.catalogue->skus.size(); ++k) {
    const scenes::Sku& sku = t.catalogue->skus[k];
    if (placements_of[k].empty()) continue;
    std::optional<Need> need;
    for (const auto& a : target.answers) {
      if (!a.Matches(sku)) continue;
      const Need n = NeedOf(a);
      if (!need || static_cast<int>(n) > static_cast<int>(*need)) need = n;
    }
    if (!need) continue;
    ++s.correct_skus;
    zones.insert(sku.zone);
    for (int pi : placements_of[k]) {
      const auto& pl = t.scene->placements[pi];
      instances.push_back({pl.position_m.head<2>(), &sku, *need});
    }
  }
  const double r2 = t.radius_m * t.radius_m;
  for (const auto& p : *t.products) {
    if (!p.sharp || !p.label.is_product) continue;
    for (const auto& in : instances) {
      if ((p.position_m - in.p_m).squaredNorm() > r2) continue;
      if (Satisfies(MatchLabel(p.label, *in.sku, *t.scene), in.need)) {
        s.mapped = true;
        break;
      }
    }
    if (s.mapped) break;
  }
  if (candidates.empty()) {
    s.outcome = s.strict_outcome = "no_target";
    s.strict_walk_m = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  std::vector<std::optional<Eigen::Vector2i>> access;
  for (const auto& in : instances)
    access.push_back(NearestFree(*t.grid, in.p_m, t.access_search_m));
  // The best candidate: a hit, else a zone-correct one (when unmapped), else
  // the first.
  std::string outcome;
  s.strict_walk_m = std::numeric_limits<double>::quiet_NaN();
  for (const Candidate& c : candidates) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& in : instances) d = std::min(d, (c.p_m - in.p_m).norm());
    const std::string zone = ZoneAt(t, c.p_m);
    const bool zone_ok = !zone.empty() && zones.count(zone) > 0;
    std::string o;
    if (c.kind == semantic::TargetKind::kProduct && d <= t.radius_m) {
      o = "exact_hit";
    } else if (!s.mapped && zone_ok) {
      o = "fallback_correct";
    } else if (c.kind == semantic::TargetKind::kZone) {
      o = s.mapped ? "missed_mapped" : "wrong_zone";
    } else {
      o = "wrong_product";
    }
    auto rank = [](const std::string& x) {
      return x == "exact_hit" ? 0 : x == "fallback_correct" ? 1 : 2;
    };
    if (outcome.empty() || rank(o) < rank(outcome)) {
      outcome = o;
      s.instance_distance_m =
          std::isfinite(d) ? d : std::numeric_limits<double>::quiet_NaN();
      s.target_zone = zone;
    }
    double walk = 0;
    const std::string so =
        StrictOutcome(c, instances, access, s.mapped, zone_ok, t, &walk);
    if (s.strict_outcome.empty() || rank(so) < rank(s.strict_outcome)) {
      s.strict_outcome = so;
      s.strict_walk_m = walk;
    }
  }
  s.outcome = outcome;
  return s;
}

bool Met(const std::string& outcome) {
  return outcome == "exact_hit" || outcome == "fallback_correct";
}

void Count(std::vector<std::pair<std::string, int>>& v, const std::string& k) {
  for (auto& [name, n] : v) {
    if (name == k) {
      ++n;
      return;
    }
  }
  v.emplace_back(k, 1);
}

// Adds one scored query to a summary, lenient and strict.
void Tally(TypeSummary& t, const QueryScore& row, bool any_unmapped) {
  ++t.queries;
  if (any_unmapped) ++t.unmapped;
  if (any_unmapped && row.success) ++t.unmapped_success;
  if (row.strict_success) {
    ++t.strict.success;
    if (any_unmapped) ++t.strict.unmapped_success;
    if (row.strict_outcome == "exact_hit") {
      ++t.strict.exact_hit;
    } else {
      ++t.strict.fallback_correct;
    }
  } else {
    Count(t.strict.failures, row.strict_outcome);
  }
  if (row.success) {
    ++t.success;
    if (row.outcome == "exact_hit") {
      ++t.exact_hit;
    } else {
      ++t.fallback_correct;
    }
  } else {
    Count(t.failures, row.outcome);
  }
}

TypeSummary* FindType(std::vector<TypeSummary>& v, const std::string& type) {
  for (auto& t : v)
    if (t.type == type) return &t;
  return nullptr;
}

}  // namespace

SearchScore ScoreSearch(const std::vector<QueryRun>& runs,
                        const SearchTruth& truth) {
  SearchScore score;
  score.radius_m = truth.radius_m;
  score.strict_walk_m = truth.strict_walk_m;
  std::map<std::string, int> sku_index;
  for (size_t k = 0; k < truth.catalogue->skus.size(); ++k)
    sku_index[truth.catalogue->skus[k].id] = static_cast<int>(k);
  std::vector<std::vector<int>> placements_of(truth.catalogue->skus.size());
  for (size_t i = 0; i < truth.scene->placements.size(); ++i) {
    auto it = sku_index.find(truth.scene->placements[i].sku_id);
    if (it != sku_index.end())
      placements_of[it->second].push_back(static_cast<int>(i));
  }
  for (const auto& type : scenes::QueryTypes())
    score.by_type.push_back({.type = type});
  for (const auto& split : scenes::QuerySplits()) {
    SplitSummary sp{.split = split, .total = {.type = "all"}};
    for (const auto& type : scenes::QueryTypes())
      sp.by_type.push_back({.type = type});
    score.by_split.push_back(std::move(sp));
  }
  double route_sum = 0;
  TypeSummary all{.type = "all"};
  for (const QueryRun& run : runs) {
    const scenes::SearchQuery& q = *run.query;
    QueryScore row;
    row.id = q.id;
    row.type = q.type;
    row.split = q.split;
    row.text = q.text;
    row.status = std::string(semantic::SearchStatusName(run.answer.status));
    row.route_m = run.route_m;
    std::vector<Candidate> candidates;
    const size_t n_candidates =
        q.type == "dish" ? run.answer.targets.size()
                         : std::min<size_t>(1, run.answer.targets.size());
    for (size_t i = 0; i < n_candidates; ++i) {
      const auto& c = run.answer.targets[i];
      if (c.kind == semantic::TargetKind::kNone) continue;
      Candidate cand{c.kind, c.position_m, std::nullopt};
      if (c.kind == semantic::TargetKind::kProduct && c.hit >= 0 &&
          c.hit < static_cast<int>(run.answer.hits.size())) {
        const semantic::SearchHit& h = run.answer.hits[c.hit];
        cand.label = semantic::ProductLabel{
            .name = h.name, .brand = h.brand, .category = h.category};
      }
      candidates.push_back(std::move(cand));
    }
    bool any_unmapped = false, all_exact = true, strict_all_exact = true;
    std::string first_failure, strict_first_failure;
    for (const auto& target : q.targets) {
      TargetScore ts = ScoreTarget(target, candidates, truth, placements_of);
      any_unmapped = any_unmapped || !ts.mapped;
      ++score.targets;
      if (Met(ts.outcome)) {
        ++row.targets_met;
        ++score.targets_met;
      } else if (first_failure.empty()) {
        first_failure = ts.outcome;
      }
      all_exact = all_exact && ts.outcome == "exact_hit";
      if (Met(ts.strict_outcome)) {
        ++row.strict_targets_met;
        ++score.strict.targets_met;
      } else if (strict_first_failure.empty()) {
        strict_first_failure = ts.strict_outcome;
      }
      strict_all_exact = strict_all_exact && ts.strict_outcome == "exact_hit";
      row.targets.push_back(std::move(ts));
    }
    row.success = row.targets_met == static_cast<int>(q.targets.size());
    row.outcome = !row.success ? first_failure
                  : all_exact  ? "exact_hit"
                               : "fallback_correct";
    row.strict_success =
        row.strict_targets_met == static_cast<int>(q.targets.size());
    row.strict_outcome = !row.strict_success ? strict_first_failure
                         : strict_all_exact  ? "exact_hit"
                                             : "fallback_correct";
    Tally(all, row, any_unmapped);
    Tally(*FindType(score.by_type, q.type), row, any_unmapped);
    for (SplitSummary& sp : score.by_split) {
      if (sp.split != q.split) continue;
      Tally(sp.total, row, any_unmapped);
      Tally(*FindType(sp.by_type, q.type), row, any_unmapped);
    }
    if (run.route_m) {
      ++score.routed;
      route_sum += *run.route_m;
    }
    score.rows.push_back(std::move(row));
  }
  score.queries = all.queries;
  score.success = all.success;
  score.exact_hit = all.exact_hit;
  score.fallback_correct = all.fallback_correct;
  score.unmapped = all.unmapped;
  score.unmapped_success = all.unmapped_success;
  score.failures = std::move(all.failures);
  score.strict.success = all.strict.success;
  score.strict.exact_hit = all.strict.exact_hit;
  score.strict.fallback_correct = all.strict.fallback_correct;
  score.strict.unmapped_success = all.strict.unmapped_success;
  score.strict.failures = std::move(all.strict.failures);
  if (score.routed > 0) score.mean_route_m = route_sum / score.routed;
  auto empty = [](const TypeSummary& t) { return t.queries == 0; };
  std::erase_if(score.by_type, empty);
  for (SplitSummary& sp : score.by_split) std::erase_if(sp.by_type, empty);
  std::erase_if(score.by_split,
                [](const SplitSummary& sp) { return sp.total.queries == 0; });
  return score;
}

nlohmann::json ToJson(const SearchScore& s) {
  auto rate = [](int n, int d) { return d > 0 ? double(n) / d : 0.0; };
  auto counts = [](const std::vector<std::pair<std::string, int>>& v) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, n] : v) j[k] = n;
    return j;
  };
  auto summary = [&](const TypeSummary& t) {
    return nlohmann::json{
        {"type", t.type},
        {"queries", t.queries},
        {"success_rate", rate(t.strict.success, t.queries)},
        {"exact_hit_rate", rate(t.strict.exact_hit, t.queries)},
        {"fallback_correct_rate", rate(t.strict.fallback_correct, t.queries)},
        {"unmapped", t.unmapped},
        {"failures", counts(t.strict.failures)},
        {"lenient",
         {{"success_rate", rate(t.success, t.queries)},
          {"exact_hit_rate", rate(t.exact_hit, t.queries)},
          {"fallback_correct_rate", rate(t.fallback_correct, t.queries)},
          {"failures", counts(t.failures)}}}};
  };
  auto summaries = [&](const std::vector<TypeSummary>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& t : v) a.push_back(summary(t));
    return a;
  };
  nlohmann::json by_type = summaries(s.by_type);
  auto metres = [](double v) {
    return std::isfinite(v) ? nlohmann::json(std::round(v * 1000) / 1000)
                            : nlohmann::json();
  };
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : s.rows) {
    nlohmann::json targets = nlohmann::json::array();
    for (const auto& t : r.targets) {
      targets.push_back({{"label", t.label},
                         {"correct_skus", t.correct_skus},
                         {"mapped", t.mapped},
                         {"outcome", t.strict_outcome},
                         {"walk_m", metres(t.strict_walk_m)},
                         {"lenient_outcome", t.outcome},
                         {"instance_distance_m", metres(t.instance_distance_m)},
                         {"target_zone", t.target_zone}});
    }
    rows.push_back(
        {{"id", r.id},
         {"type", r.type},
         {"split", r.split},
         {"text", r.text},
         {"status", r.status},
         {"success", r.strict_success},
         {"outcome", r.strict_outcome},
         {"targets_met", r.strict_targets_met},
         {"lenient_success", r.success},
         {"lenient_outcome", r.outcome},
         {"route_m", r.route_m ? nlohmann::json(*r.route_m) : nlohmann::json()},
         {"targets", std::move(targets)}});
  }
  nlohmann::json out = {
      {"scoring",
       StrFormat("strict: an exact hit is a product target whose label "
                 "names a correct product, within a %.1f m walk of an "
                 "instance on the store's free space; a fallback is a "
                 "zone target in a correct zone when the map lacks the "
                 "product. lenient: any product target within %.1f m "
                 "straight-line of an instance, or any target in a "
                 "correct zone",
                 s.strict_walk_m,
                 s.radius_m)},
      {"queries", s.queries},
      {"success_rate", rate(s.strict.success, s.queries)},
      {"exact_hit_rate", rate(s.strict.exact_hit, s.queries)},
      {"fallback_correct_rate", rate(s.strict.fallback_correct, s.queries)},
      {"targets", s.targets},
      {"target_success_rate", rate(s.strict.targets_met, s.targets)},
      {"unmapped_queries", s.unmapped},
      {"unmapped_success_rate", rate(s.strict.unmapped_success, s.unmapped)},
      {"routed", s.routed},
      {"mean_route_m", s.mean_route_m},
      {"failures", counts(s.strict.failures)},
      {"lenient",
       {{"success_rate", rate(s.success, s.queries)},
        {"exact_hit_rate", rate(s.exact_hit, s.queries)},
        {"fallback_correct_rate", rate(s.fallback_correct, s.queries)},
        {"target_success_rate", rate(s.targets_met, s.targets)},
        {"unmapped_success_rate", rate(s.unmapped_success, s.unmapped)},
        {"failures", counts(s.failures)}}},
      {"by_type", std::move(by_type)},
      {"rows", std::move(rows)}};
  nlohmann::json splits = nlohmann::json::array();
  for (const SplitSummary& sp : s.by_split) {
    nlohmann::json j = summary(sp.total);
    j.erase("type");
    j["by_type"] = summaries(sp.by_type);
    out[sp.split] = std::move(j);
    splits.push_back(sp.split);
  }
  out["splits"] = std::move(splits);
  return out;
}

}  // namespace gist::metrics
