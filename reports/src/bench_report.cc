#include "gist/reports/bench_report.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>

#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"

namespace gist::reports {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kNone = "—";

// The value at a dotted path, or null.
json At(const json& j, std::string_view dotted) {
  const json* cur = &j;
  size_t start = 0;
  while (start <= dotted.size()) {
    size_t dot = dotted.find('.', start);
    if (dot == std::string_view::npos) dot = dotted.size();
    const std::string key(dotted.substr(start, dot - start));
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &(*cur)[key];
    start = dot + 1;
  }
  return *cur;
}

std::string Num(const json& v, int decimals = 3) {
  if (v.is_number_integer() || v.is_number_unsigned())
    return std::to_string(v.get<long long>());
  if (v.is_number()) return StrFormat("%.*f", decimals, v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_string()) return v.get<std::string>();
  return kNone;
}

std::string Pct(const json& v, int decimals = 1) {
  if (!v.is_number()) return kNone;
  return StrFormat("%.*f %%", decimals, 100.0 * v.get<double>());
}

// 8668 → "8,668".
std::string Thousands(long long n) {
  const std::string digits = std::to_string(n < 0 ? -n : n);
  std::string s = n < 0 ? "-" : "";
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s;
}

std::string Count(const json& v) {
  return v.is_number() ? Thousands(std::llround(v.get<double>())) : kNone;
}

std::string EscapeHtml(std::string_view s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string EscapeMd(std::string_view s) {
  std::string o;
  for (char c : s) {
    if (c == '|')
      o += "\\|";
    else if (c == '\n')
      o += ' ';
    else
      o += c;
  }
  return o;
}

const json& ArrayOr(const json& v) {
  static const json empty = json::array();
  return v.is_array() ? v : empty;
}

// Whether the calibration `id` of results["calibrations"] shaped this run's
// figures in sample (they are then the fit, not a measurement).
bool InSample(const json& r, std::string_view id) {
  const json list = At(r, "calibrations");
  for (const json& c : ArrayOr(list))
    if (c.value("id", std::string()) == id) return c.value("in_sample", false);
  return false;
}

std::optional<ReportTable> Calibrations(const json& r) {
  const json calibrations = At(r, "calibrations");
  const json& list = ArrayOr(calibrations);
  if (list.empty()) return std::nullopt;
  ReportTable t{"calibrations",
                "Calibrated, fitted, engineered and assumed defaults",
                "A figure these shape on the store they were set on is the "
                "fit itself, not a measurement (“in sample: yes”); "
                "results.json “calibrations” lists the figures each shapes.",
                {"What", "Kind", "Value", "Set on", "How", "In sample here"},
                {}};
  for (const json& c : list) {
    t.rows.push_back({Num(c["parameter"]),
                      Num(c["kind"]),
                      c.contains("value") ? Num(c["value"]) : kNone,
                      Num(c["calibrated_on"]),
                      Num(c["how"]),
                      c.value("in_sample", false) ? "yes" : "no"});
  }
  return t;
}

ReportTable Headline(const json& r, const PaperFigures& paper) {
  ReportTable t{"headline",
                "Headline figures",
                "Paper values from the GIST paper where it states one; "
                "“—” where it does not or where we have no value.",
                {"Figure", "Ours", "Paper"},
                {}};
  const json sc = At(r, "scenarios");
  const int scenario_count =
      At(sc, "count").is_number() ? At(sc, "count").get<int>() : 0;
  const bool all_drawn = scenario_count > 0 && At(sc, "drawn").is_number() &&
                         At(sc, "drawn").get<int>() == scenario_count;
  t.rows.push_back(
      {all_drawn ? "Scenarios within tolerance (turns equal, distance ±15 % "
                   "of the store's true route; scenarios drawn at random)"
       : InSample(r, "scenario_fit")
           ? "Scenarios within tolerance (turns equal, distance ±15 %; store "
             "fitted to the paper's table)"
           : "Scenarios within tolerance (turns equal, distance ±15 %)",
       StrFormat("%s of %s",
                 Num(At(sc, "within_tolerance")).c_str(),
                 Num(At(sc, "count")).c_str()),
       scenario_count > 0 && !all_drawn ? "15 scenarios" : kNone});
  t.rows.push_back({"Occupancy IoU (occupied)",
                    Num(At(r, "occupancy.iou_occupied")),
                    kNone});
  t.rows.push_back({"Ground-truth aisle coverage",
                    Pct(At(r, "topology.gt_aisle_coverage")),
                    kNone});
  t.rows.push_back({"Reach, median, virtual nodes (m)",
                    Num(At(r, "reach.virtual_median_m"), 2),
                    "0.1–0.5"});
  t.rows.push_back({"Reach, median, graph nodes only (m)",
                    Num(At(r, "reach.no_virtual_median_m"), 2),
                    kNone});
  // Search: the held-out split first, strict with lenient beside it.
  for (const char* split : {"test", "dev"}) {
    const json sp = At(r, std::string("search.") + split);
    if (!sp.is_object()) continue;
    t.rows.push_back(
        {StrFormat("Search success, %s split (%s queries), strict; lenient",
                   split,
                   Count(At(sp, "queries")).c_str()),
         Pct(At(sp, "success_rate")) + "; " +
             Pct(At(sp, "lenient.success_rate")),
         kNone});
  }
  t.rows.push_back({"SKU recall of the product map",
                    Pct(At(r, "semantic_map.sku_recall")),
                    kNone});
  t.rows.push_back({"Product position error, median (m)",
                    Num(At(r, "semantic_map.position_error_median_m"), 2),
                    kNone});
  t.rows.push_back(
      {InSample(r, "keyframe_threshold")
           ? "Frames → keyframes (threshold calibrated on this store to the "
             "paper's count)"
           : "Frames → keyframes",
       Count(At(r, "keyframes.frames")) + " → " +
           Count(At(r, "keyframes.keyframes")),
       Thousands(paper.frames) + " → " + Thousands(paper.keyframes)});
  t.rows.push_back({"Mosaics",
                    Count(At(r, "keyframes.mosaics")),
                    std::to_string(paper.mosaics)});
  return t;
}

std::optional<ReportTable> Scenarios(const json& r) {
  const json rows = ArrayOr(At(r, "scenarios.rows"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{"scenarios",
                "Navigation scenarios: paper vs ours",
                "Paper: the distance and turns of the paper's scenario table "
                "(“—” for a scenario drawn at random among the stocked "
                "products, d01…). Store: the ground-truth route on the "
                "generated store's aisle graph. Ours: the route A* finds on "
                "the map built from the capture, from the entrance. Within "
                "tolerance: " +
                    Num(At(r, "scenarios.tolerance")) + ".",
                {"Scenario",
                 "Target",
                 "Paper distance (m)",
                 "Paper turns",
                 "Store distance (m)",
                 "Store turns",
                 "Our distance (m)",
                 "Our turns",
                 "Within tolerance"},
                {}};
  for (const json& s : rows) {
    t.rows.push_back(
        {Num(s["id"]),
         Num(s["target"]),
         Num(s["paper_distance_m"], 1),
         Num(s["paper_turns"]),
         Num(s["truth_distance_m"], 1),
         Num(s["truth_turns"]),
         s["distance_m"].is_null() ? Num(s["status"]) : Num(s["distance_m"], 1),
         Num(s["turns"]),
         Num(s["within_tolerance"])});
  }
  return t;
}

ReportTable MapQuality(const json& r) {
  ReportTable t{"map_quality",
                "Occupancy and topology against ground truth",
                "Occupancy scored cell by cell against the generator's raster "
                "(0.05 m/px); coverage is the share of the ground-truth aisle "
                "graph within the coverage tolerance of our graph.",
                {"Measure", "Value"},
                {}};
  auto add = [&](const char* name, std::string v) {
    t.rows.push_back({name, std::move(v)});
  };
  add("Pose refinement",
      At(r, "trajectory.refinement_enabled") == json(true)    ? "on"
      : At(r, "trajectory.refinement_enabled") == json(false) ? "off"
                                                              : kNone);
  add("Trajectory ATE, odometry (m)",
      Num(At(r, "trajectory.ate_odometry_m"), 3));
  add("Trajectory ATE, refined (m)", Num(At(r, "trajectory.ate_refined_m"), 3));
  add("Final position error, odometry → refined (m)",
      Num(At(r, "trajectory.end_error_odometry_m"), 2) + " → " +
          Num(At(r, "trajectory.end_error_refined_m"), 2));
  add("Loop closures accepted / tried",
      Count(At(r, "trajectory.loops_accepted")) + " / " +
          Count(At(r, "trajectory.loops_attempted")));
  add("Loop closures in the final graph, of them wrong (vs true poses)",
      Count(At(r, "trajectory.loops_active")) + ", " +
          Count(At(r, "trajectory.loops_active_wrong")) + " wrong");
  add("Loop closure error, median (m)",
      Num(At(r, "trajectory.loop_error_median_m"), 3));
  add("Occupied IoU", Num(At(r, "occupancy.iou_occupied")));
  add("Occupied IoU, map frame aligned to the truth (gauge removed)",
      Num(At(r, "occupancy.iou_occupied_aligned")) + " (turned " +
          Num(At(r, "occupancy.alignment_yaw_deg"), 2) + "°)");
  add("Occupied precision", Num(At(r, "occupancy.precision_occupied")));
  add("Occupied recall", Num(At(r, "occupancy.recall_occupied")));
  add("Occupied F1 within tolerance",
      Num(At(r, "occupancy.f1_occupied_within_tolerance")));
  add("Free IoU", Num(At(r, "occupancy.iou_free")));
  add("Free precision", Num(At(r, "occupancy.precision_free")));
  add("Free recall", Num(At(r, "occupancy.recall_free")));
  add("Map coverage of the store", Pct(At(r, "occupancy.coverage")));
  add("Frames used", Count(At(r, "occupancy.frames_used")));
  add("Aisle-graph coverage", Pct(At(r, "topology.gt_aisle_coverage")));
  add("Aisle-graph coverage, map frame aligned to the truth",
      Pct(At(r, "topology.gt_aisle_coverage_aligned")));
  add("Coverage tolerance (m)", Num(At(r, "topology.coverage_tolerance_m"), 2));
  add("Graph nodes", Count(At(r, "topology.graph_nodes")));
  add("Graph edges", Count(At(r, "topology.graph_edges")));
  add("Graph length (m)", Num(At(r, "topology.graph_length_m"), 1));
  add("Spurious edges", Count(At(r, "topology.spurious_edges")));
  add("Edges through obstacles",
      Count(At(r, "topology.edges_through_obstacles")));
  add("Edges through obstacles, map frame aligned to the truth",
      Count(At(r, "topology.edges_through_obstacles_aligned")));
  return t;
}

std::optional<ReportTable> Reach(const json& r) {
  const json rows = ArrayOr(At(r, "scenarios.rows"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{"reach",
                "Reach: how close the route ends to the product",
                "With virtual nodes the start and goal are bound to their "
                "nearest edge (paper §4.4); without, the route ends at the "
                "graph node nearest the product.",
                {"Scenario", "With virtual nodes (m)", "Graph nodes only (m)"},
                {}};
  for (const json& s : rows)
    t.rows.push_back({Num(s["id"]) + " " + Num(s["target"]),
                      Num(s["reach_m"], 2),
                      Num(s["reach_no_virtual_m"], 2)});
  t.rows.push_back({"Median",
                    Num(At(r, "reach.virtual_median_m"), 2),
                    Num(At(r, "reach.no_virtual_median_m"), 2)});
  t.rows.push_back({"Mean",
                    Num(At(r, "reach.virtual_mean_m"), 2),
                    Num(At(r, "reach.no_virtual_mean_m"), 2)});
  t.rows.push_back({"Max",
                    Num(At(r, "reach.virtual_max_m"), 2),
                    Num(At(r, "reach.no_virtual_max_m"), 2)});
  return t;
}

std::optional<ReportTable> RecallByLevel(const json& r) {
  const json rows = ArrayOr(At(r, "semantic_map.recall_by_level"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{
      "recall_by_level",
      "Product recall by shelf level",
      "A placement is found when a map entry's observations saw it; "
      "exact when that entry's label names the product. Level 0 is "
      "the bottom shelf.",
      {"Level", "Placements", "Found", "Recall", "Recall, exact label"},
      {}};
  for (const json& l : rows)
    t.rows.push_back({Num(l["level"]),
                      Count(l["placements"]),
                      Count(l["found"]),
                      Pct(l["recall"]),
                      Pct(l["recall_exact"])});
  t.rows.push_back({"All",
                    Count(At(r, "store.placements")),
                    kNone,
                    Pct(At(r, "semantic_map.placement_recall")),
                    kNone});
  return t;
}

std::optional<ReportTable> Labels(const json& r) {
  const json l = At(r, "semantic_map.labels");
  if (!l.is_object()) return std::nullopt;
  ReportTable t{"labels",
                "Labels of the product map",
                "Of the map entries with a true placement; free text compared "
                "after normalisation (exact: the product's name is in the "
                "label).",
                {"Label", "Entries", "Share"},
                {}};
  for (const auto& [name, key] :
       std::vector<std::pair<const char*, const char*>>{
           {"Exact", "exact"},
           {"Brand only", "brand_only"},
           {"Category only", "category_only"},
           {"Wrong", "wrong"}})
    t.rows.push_back(
        {name, Count(l[key]), Pct(l[std::string(key) + "_share"])});
  t.rows.push_back({"SKUs found / stocked",
                    Count(At(r, "semantic_map.distinct_skus_found")) + " / " +
                        Count(At(r, "semantic_map.skus_stocked")),
                    Pct(At(r, "semantic_map.sku_recall"))});
  return t;
}

std::optional<ReportTable> PositionError(const json& r) {
  if (At(r, "semantic_map.position_error_median_m").is_null())
    return std::nullopt;
  ReportTable t{
      "position_error",
      "Product position error, before and after the snap",
      "Distance from a map entry to the true front centre of its "
      "placement; the snap moves it along the Bresenham ray to the "
      "shelf face.",
      {"Position", "Entries", "Median (m)", "90th percentile (m)", "Mean (m)"},
      {}};
  const json n = At(r, "semantic_map.position_error_n");
  t.rows.push_back({"Before snap (unprojected)",
                    Count(n),
                    Num(At(r, "semantic_map.position_error_raw_median_m"), 2),
                    Num(At(r, "semantic_map.position_error_raw_p90_m"), 2),
                    Num(At(r, "semantic_map.position_error_raw_mean_m"), 2)});
  t.rows.push_back({"After snap",
                    Count(n),
                    Num(At(r, "semantic_map.position_error_median_m"), 2),
                    Num(At(r, "semantic_map.position_error_p90_m"), 2),
                    Num(At(r, "semantic_map.position_error_mean_m"), 2)});
  return t;
}

std::optional<ReportTable> Sensitivity(const json& r) {
  const json rows = ArrayOr(At(r, "semantic_map.labeler_sensitivity"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{"labeler_sensitivity",
                "Sensitivity to the labeller's accuracy",
                "The same keyframes, crops and mosaics, labelled again by the "
                "simulated labeller at each accuracy and placed again: how "
                "good the VLM must be.",
                {"Labeller accuracy",
                 "Exact labels",
                 "SKU recall",
                 "Placement recall",
                 "Map entries",
                 "Position error, median (m)"},
                {}};
  for (const json& s : rows)
    t.rows.push_back({Pct(s["labeler_accuracy"], 0),
                      Pct(s["label_exact_share"]),
                      Pct(s["sku_recall"]),
                      Pct(s["placement_recall"]),
                      Count(s["products"]),
                      Num(s["position_error_median_m"], 2)});
  return t;
}

std::optional<ReportTable> CoverageByLevel(const json& r) {
  const json rows = ArrayOr(At(r, "semantic_map.coverage_by_level"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{
      "coverage_by_level",
      "Where placements are lost, by shelf level",
      "From the simulated sensors' ground truth over the keyframes: each "
      "stocked placement in one bin. Found: some map entry saw it. Not "
      "labelled: detected, but in no map entry (the pipeline). Never in "
      "view: under 50 pixels in every keyframe; too oblique: only seen more "
      "than 70 degrees off its face normal; too blurred: Laplacian variance "
      "under 20 wherever frontal enough (the camera path); not detected: "
      "seen well somewhere, never detected (the detector).",
      {"Level",
       "Placements",
       "Found",
       "Not labelled",
       "Never in view",
       "Too oblique",
       "Too blurred",
       "Not detected"},
      {}};
  for (const json& l : rows)
    t.rows.push_back({Num(l["level"]),
                      Count(l["placements"]),
                      Count(l["found"]),
                      Count(l["not_labelled"]),
                      Count(l["never_in_view"]),
                      Count(l["too_oblique"]),
                      Count(l["too_blurred"]),
                      Count(l["not_detected"])});
  return t;
}

std::optional<ReportTable> RecallAgainstCalls(const json& r) {
  const json rows = ArrayOr(At(r, "semantic_map.recall_vs_calls"));
  if (rows.empty()) return std::nullopt;
  ReportTable t{
      "recall_vs_calls",
      "SKU recall against labeller calls, both crop strategies",
      "The same keyframes and detections, selected by the paper's rule (1-4 "
      "crops per keyframe and pass) and by the product tracks (labeller-call "
      "budgets; 0 = none), labelled by a fresh default simulated labeller "
      "and placed like the map (the figure above; recall_vs_calls.png in the "
      "map "
      "bundle). The map itself ran the strategy in the keyframes table.",
      {"Strategy",
       "Setting",
       "Labeller calls",
       "SKU recall",
       "Exact labels",
       "Position error, median (m)"},
      {}};
  for (const json& p : rows) {
    const bool paper = p.value("strategy", "") == "paper";
    t.rows.push_back({p.value("strategy", ""),
                      paper ? Num(p["crops_per_pass"]) + " per keyframe"
                            : (p.value("max_labeler_calls", 0) == 0
                                   ? std::string("no budget")
                                   : "budget " + Num(p["max_labeler_calls"])),
                      Count(p["labeler_calls"]),
                      Pct(p["sku_recall"]),
                      Pct(p["label_exact_share"]),
                      Num(p["position_error_median_m"], 2)});
  }
  return t;
}

std::optional<ReportTable> Zones(const json& r) {
  const json z = At(r, "zones");
  if (!z.is_object() || !At(z, "pixel_accuracy").is_number())
    return std::nullopt;
  ReportTable t{"zones",
                "Zones against ground truth",
                "Every free cell votes its k = 5 nearest sharp products "
                "(paper §4.1); scored on the ground-truth zone raster's "
                "cells. Organic: the mixed region of organic products of "
                "every category.",
                {"Measure", "Value"},
                {}};
  t.rows.push_back({"Pixel accuracy", Pct(At(z, "pixel_accuracy"))});
  t.rows.push_back({"Coverage", Pct(At(z, "coverage"))});
  t.rows.push_back({"Macro-F1", Num(At(z, "macro_f1"), 2)});
  t.rows.push_back({"Organic recall", Num(At(z, "organic_recall"), 2)});
  t.rows.push_back({"Organic precision", Num(At(z, "organic_precision"), 2)});
  return t;
}

std::optional<ReportTable> Search(const json& r) {
  const json s = At(r, "search");
  if (!s.is_object() || !At(s, "success_rate").is_number()) return std::nullopt;
  ReportTable t{"search",
                "Search by query type, both splits",
                "Every query of the dev and test splits. Strict (the "
                "headline): an exact hit is a product target whose "
                "label names a correct product within a 1.5 m walk of a "
                "ground-truth instance on the store's free space (the far "
                "side of a gondola is a walk around it); a fallback is a zone "
                "target inside a correct zone when the map lacks the product. "
                "Lenient (the earlier reading): any product target within 2 m "
                "straight-line of an instance, whatever its label, or any "
                "target in a correct zone. A dish succeeds when every "
                "ingredient does. Unmapped: queries some target of which the "
                "map lacks.",
                {"Type",
                 "Queries",
                 "Success",
                 "Exact hit",
                 "Fallback correct",
                 "Success, lenient",
                 "Exact hit, lenient",
                 "Unmapped",
                 "Failures (strict)"},
                {}};
  auto failures = [](const json& f) {
    std::string o;
    if (!f.is_object()) return o;
    for (const auto& [k, v] : f.items()) {
      if (!o.empty()) o += ", ";
      o += k + " " + Num(v);
    }
    return o;
  };
  const json by_type = ArrayOr(At(s, "by_type"));
  for (const json& ty : by_type) {
    t.rows.push_back({Num(ty["type"]),
                      Count(ty["queries"]),
                      Pct(ty["success_rate"]),
                      Pct(ty["exact_hit_rate"]),
                      Pct(ty["fallback_correct_rate"]),
                      Pct(At(ty, "lenient.success_rate")),
                      Pct(At(ty, "lenient.exact_hit_rate")),
                      Count(ty["unmapped"]),
                      failures(ty["failures"])});
  }
  t.rows.push_back({"All",
                    Count(At(s, "queries")),
                    Pct(At(s, "success_rate")),
                    Pct(At(s, "exact_hit_rate")),
                    Pct(At(s, "fallback_correct_rate")),
                    Pct(At(s, "lenient.success_rate")),
                    Pct(At(s, "lenient.exact_hit_rate")),
                    Count(At(s, "unmapped_queries")),
                    failures(At(s, "failures"))});
  t.note += StrFormat(
      " Targets met (ingredients counted one by one): %s; unmapped queries "
      "answered: %s; mean route from the entrance: %s m; query latency "
      "median %s ms, p99 %s ms.",
      Pct(At(s, "target_success_rate")).c_str(),
      Pct(At(s, "unmapped_success_rate")).c_str(),
      Num(At(s, "mean_route_m"), 1).c_str(),
      Num(At(s, "query_median_ms"), 3).c_str(),
      Num(At(s, "query_p99_ms"), 3).c_str());
  return t;
}

// Dev and test side by side: search changes may cite dev only; test is held
// out (scenes/queries.h). Rows: each type, then the splits' totals.
std::optional<ReportTable> SearchSplits(const json& r) {
  const json s = At(r, "search");
  const json dev = At(s, "dev"), test = At(s, "test");
  if (!dev.is_object() && !test.is_object()) return std::nullopt;
  ReportTable t{
      "search_splits",
      "Search on the dev and test splits",
      "Each cell is dev / test. Dev: the queries search changes may be "
      "tuned on and cite; test: held out, among them the shopper queries "
      "written from the catalogue, not from the method's ontology (all but "
      "10 dev examples). Strict and lenient as in the table below; the "
      "overall figures there count every query of both splits.",
      {"Type",
       "Queries",
       "Success, strict",
       "Success, lenient",
       "Exact hit, strict",
       "Exact hit, lenient",
       "Unmapped"},
      {}};
  auto pair = [](const json& a, const json& b, auto format) {
    return format(a) + " / " + format(b);
  };
  auto pct = [](const json& v) { return Pct(v); };
  auto count = [](const json& v) { return Count(v); };
  auto row = [&](const std::string& name, const json& d, const json& x) {
    t.rows.push_back(
        {name,
         pair(At(d, "queries"), At(x, "queries"), count),
         pair(At(d, "success_rate"), At(x, "success_rate"), pct),
         pair(
             At(d, "lenient.success_rate"), At(x, "lenient.success_rate"), pct),
         pair(At(d, "exact_hit_rate"), At(x, "exact_hit_rate"), pct),
         pair(At(d, "lenient.exact_hit_rate"),
              At(x, "lenient.exact_hit_rate"),
              pct),
         pair(At(d, "unmapped"), At(x, "unmapped"), count)});
  };
  // Types in the overall table's order; a type one split lacks shows "—".
  // (At returns a copy: bind it before ArrayOr takes a reference.)
  auto of_type = [](const json& split, const json& type) {
    const json types = At(split, "by_type");
    for (const json& ty : ArrayOr(types))
      if (ty.value("type", json()) == type) return ty;
    return json();
  };
  const json types = At(s, "by_type");
  for (const json& ty : ArrayOr(types))
    row(Num(ty["type"]), of_type(dev, ty["type"]), of_type(test, ty["type"]));
  row("All", dev, test);
  return t;
}

// "1.23 ± 0.45" from an ErrorStats block {mean, sd}.
std::string MeanSd(const json& stats, int decimals = 2) {
  if (!At(stats, "mean").is_number()) return kNone;
  if (!At(stats, "sd").is_number()) return Num(At(stats, "mean"), decimals);
  return Num(At(stats, "mean"), decimals) + " ± " +
         Num(At(stats, "sd"), decimals);
}

// The out-of-sample headline: the second walk's shelf-facing frames,
// labelled with their own sensor seed, R@k within r with 95 % intervals.
std::optional<ReportTable> LocalizationHeadline(const json& r) {
  const json h = At(r, "localization.headline");
  if (!h.is_object() || !At(h, "frames").is_number()) return std::nullopt;
  ReportTable t{"localization_headline",
                "Localization headline: a second walk, out of sample",
                Num(At(h, "protocol")) +
                    ". The paper's protocol (20 frames of the mapping walk, "
                    "whose labels built the map) is the reproduction in the "
                    "next table.",
                {"Measure", "Top-1", "Top-5"},
                {}};
  auto rate = [&](const std::string& key) {
    const json v = At(h, "recall." + key);
    const json ci = At(v, "ci95");
    if (!At(v, "rate").is_number()) return std::string(kNone);
    return Pct(At(v, "rate")) +
           (ci.is_array() && ci.size() == 2
                ? " [" + Pct(ci[0]) + ", " + Pct(ci[1]) + "]"
                : std::string());
  };
  for (const char* radius : {"1m", "2m", "5m"}) {
    t.rows.push_back({StrFormat("Within %c m (95 %% interval)", radius[0]),
                      rate(std::string("top1_within_") + radius),
                      rate(std::string("top5_within_") + radius)});
  }
  t.rows.push_back(
      {"Mean error (m)", Num(At(h, "top1_m"), 2), Num(At(h, "top5_m"), 2)});
  t.rows.push_back({"Frames", Count(At(h, "frames")), Count(At(h, "frames"))});
  return t;
}

std::optional<ReportTable> Localization(const json& r) {
  const json l = At(r, "localization");
  if (!l.is_object() || !At(l, "top1_m").is_number()) return std::nullopt;
  ReportTable t{"localization",
                "One-shot semantic localization (paper Table: translation "
                "error)",
                "Translation error of the best of the top-k poses, mean ± sd "
                "(m). The paper's protocol queries 20 shelf-facing frames of "
                "the mapping walk itself; the drift walk is a second walk "
                "rendered after inventory drift, localized against the first "
                "walk's map. Correct zone: frames whose top-1 pose lies in "
                "the true zone. Mirrored: top-1 errors that face the mirror "
                "image of the true view across the aisle.",
                {"Measure",
                 "Paper",
                 "Ours: 20 frames",
                 "Ours: 200 frames",
                 "Ours: drift walk"},
                {}};
  const json a = At(l, "paper_frames");
  const json b = At(l, "frames_200");
  const json c = At(l, "drift_walk.one_shot");
  const json p = At(l, "paper");
  auto row = [&](const char* name, const char* paper_key, const char* stats) {
    t.rows.push_back({name,
                      Num(At(p, paper_key), 2),
                      MeanSd(At(a, stats)),
                      MeanSd(At(b, stats)),
                      MeanSd(At(c, stats))});
  };
  row("Top-1 error (m)", "top1_m", "all.top1");
  row("Top-3 error (m)", "top3_m", "all.top3");
  row("Top-5 error (m)", "top5_m", "all.top5");
  row("Top-1 error, correct zone (m)", "-", "correct_zone.top1");
  row("Top-5 error, correct zone (m)",
      "top5_correct_zone_m",
      "correct_zone.top5");
  t.rows.push_back({"Zone accuracy",
                    Pct(At(p, "zone_accuracy")),
                    Pct(At(a, "zone_accuracy")),
                    Pct(At(b, "zone_accuracy")),
                    Pct(At(c, "zone_accuracy"))});
  t.rows.push_back({"Heading error (°)",
                    kNone,
                    MeanSd(At(a, "heading_error_deg"), 1),
                    MeanSd(At(b, "heading_error_deg"), 1),
                    MeanSd(At(c, "heading_error_deg"), 1)});
  t.rows.push_back({"Mirrored share of top-1 errors",
                    kNone,
                    Pct(At(a, "aliasing.mirrored_share")),
                    Pct(At(b, "aliasing.mirrored_share")),
                    Pct(At(c, "aliasing.mirrored_share"))});
  t.rows.push_back({"Frames",
                    kNone,
                    Count(At(a, "frames")),
                    Count(At(b, "frames")),
                    Count(At(c, "frames"))});
  return t;
}

std::optional<ReportTable> ParticleFilter(const json& r) {
  const json f = At(r, "localization.particle_filter");
  if (!f.is_object() || !At(f, "frames").is_number()) return std::nullopt;
  ReportTable t{"particle_filter",
                "Semantic particle filter on the drift walk",
                "The one-shot likelihood fused with odometry over the second "
                "walk (the paper's future work), against the one-shot top-1 "
                "on the same frames.",
                {"Measure", "Particle filter", "One-shot top-1"},
                {}};
  t.rows.push_back({"Frames", Count(At(f, "frames")), Count(At(f, "frames"))});
  t.rows.push_back({"Error, all frames (m)",
                    MeanSd(At(f, "filter_error")),
                    MeanSd(At(f, "one_shot_top1_error"))});
  t.rows.push_back({"Error after convergence (m)",
                    MeanSd(At(f, "filter_error_after_convergence")),
                    MeanSd(At(f, "one_shot_error_after_convergence"))});
  t.rows.push_back({"Frames within 1 m",
                    Pct(At(f, "filter_within_1m")),
                    Pct(At(f, "one_shot_within_1m"))});
  t.rows.push_back({"Converged below 1 m", Num(At(f, "converged")), kNone});
  t.rows.push_back(
      {"Time to converge (s)", Num(At(f, "time_to_converge_s"), 1), kNone});
  t.rows.push_back({"Final error (m)", Num(At(f, "final_error_m"), 2), kNone});
  return t;
}

constexpr const char* kCriteriaKeys[] = {
    "ego", "landmark", "cognitive", "safety", "universal", "avg"};

std::optional<ReportTable> Criteria(const json& r) {
  const json in = At(r, "instructions");
  if (!in.is_object() || !At(in, "gist.avg").is_number()) return std::nullopt;
  ReportTable t{"criteria",
                "Instruction quality by method (paper: multi-criteria figure)",
                "Rubric judge, 1-5 per criterion, mean over the scenarios; "
                "the simulated follower's success (stopped within 1.5 m in "
                "the right aisle) with its bootstrap 95 % interval over "
                "routes and trials, SPL and nDTW over its Monte-Carlo "
                "trials. Paper rows: the values the paper prints (— where it "
                "prints none); the paper's ablations vary the VLM's visual "
                "input, ours the template's content (not the same "
                "ablations).",
                {"Method",
                 "Ego",
                 "Landmark",
                 "Cognitive",
                 "Safety",
                 "Universal",
                 "Avg",
                 "Follower success",
                 "SPL",
                 "nDTW"},
                {}};
  auto add = [&](const std::string& name, const json& m, bool follower) {
    std::vector<std::string> row = {name};
    for (const char* k : kCriteriaKeys) row.push_back(Num(At(m, k), 2));
    std::string success = follower ? Pct(At(m, "follower_success")) : kNone;
    const json ci = At(m, "follower_success_ci95");
    if (follower && ci.is_array() && ci.size() == 2 && ci[0].is_number() &&
        ci[1].is_number())
      success += " [" + Pct(ci[0], 0) + ", " + Pct(ci[1], 0) + "]";
    row.push_back(success);
    row.push_back(follower ? Num(At(m, "spl"), 2) : kNone);
    row.push_back(follower ? Num(At(m, "ndtw"), 2) : kNone);
    t.rows.push_back(std::move(row));
  };
  for (const char* m : {"gist", "navcomposer", "naive"})
    add(m, At(in, m), true);
  for (const char* m : {"gist", "navcomposer"})
    add(std::string("paper: ") + m, At(in, std::string("paper.") + m), false);
  const json abl = At(in, "ablations");
  if (abl.is_object())
    for (const auto& [k, v] : abl.items()) add("ablation: " + k, v, true);
  const json pabl = At(in, "paper.ablations");
  if (pabl.is_object())
    for (const auto& [k, v] : pabl.items())
      add("paper visual ablation: " + k, v, false);
  return t;
}

std::optional<ReportTable> Difficulty(const json& r) {
  const json d = At(r, "instructions.by_difficulty");
  if (!d.is_object() || d.empty()) return std::nullopt;
  ReportTable t{"difficulty",
                "Average criteria score by route difficulty (paper Table: "
                "difficulty)",
                "Short < 5 m, medium < 10 m, long > 10 m of ground-truth "
                "route; the number of scenarios in each class in brackets.",
                {"Difficulty",
                 "GIST",
                 "Paper GIST",
                 "NavComposer",
                 "Paper NavComposer",
                 "Naive",
                 "Paper Naive"},
                {}};
  for (const char* c : {"short", "medium", "long"}) {
    const json row = At(d, c);
    if (!row.is_object()) continue;
    std::vector<std::string> cells = {std::string(c) + " (" +
                                      Count(At(row, "gist.scenarios")) + ")"};
    for (const char* m : {"gist", "navcomposer", "naive"}) {
      cells.push_back(Num(At(row, std::string(m) + ".avg"), 2));
      cells.push_back(Num(
          At(r, StrFormat("instructions.paper.by_difficulty.%s.%s", c, m)), 2));
    }
    t.rows.push_back(std::move(cells));
  }
  return t;
}

std::optional<ReportTable> Probe(const json& r) {
  const json p = At(r, "instructions.probe");
  if (!p.is_object() || !At(p, "targets").is_number() ||
      At(p, "targets").get<double>() <= 0)
    return std::nullopt;
  ReportTable t{"probe",
                "Probe targets followed with GIST instructions (paper §6.4)",
                "A target succeeds when at least half of the follower's trials "
                "stop within 1.5 m in the right aisle. The paper's in-situ "
                "probe failed on Ragi and Gud (bottom shelf); ours stocks "
                "those two on the bottom shelf on purpose (see the "
                "calibrations), so the last row, 20 placements drawn at "
                "random, is the probe without its fit.",
                {"Target", "Bottom shelf", "Follower success", "Success"},
                {}};
  const json rows = ArrayOr(At(p, "rows"));
  for (const json& row : rows)
    t.rows.push_back({Num(row["target"]),
                      Num(row["bottom_shelf"]),
                      Pct(row["follower_success"]),
                      Num(row["success"])});
  t.rows.push_back({"All (ours)",
                    kNone,
                    Pct(At(p, "mean_follower_success")),
                    Count(At(p, "success")) + " / " + Count(At(p, "targets"))});
  t.rows.push_back({"All (paper)",
                    kNone,
                    kNone,
                    Count(At(r, "instructions.paper.probe.success")) + " / " +
                        Count(At(r, "instructions.paper.probe.targets"))});
  // Targets drawn at random, nothing placed: the probe without its fit.
  const json rnd = At(r, "instructions.random_probes");
  if (At(rnd, "targets").is_number() && At(rnd, "targets").get<double>() > 0) {
    t.rows.push_back(
        {"All, random placements (ours; any shelf level)",
         kNone,
         Pct(At(rnd, "mean_follower_success")),
         Count(At(rnd, "success")) + " / " + Count(At(rnd, "targets"))});
  }
  return t;
}

std::optional<ReportTable> Personas(const json& r) {
  const json p = At(r, "instructions.personas");
  if (!p.is_object() || p.empty()) return std::nullopt;
  ReportTable t{"personas",
                "Follower success by persona (research note §5.5)",
                "The same instructions followed by other simulated people: a "
                "poor sense of direction (σ_d 0.30, heading known 20 %, "
                "left/right slips 4 %), low vision (recognition within 1 m) "
                "and a blind cane user (recognition 30 % within 1 m, openings "
                "92 %). sighted_typical is the criteria table's follower.",
                {"Persona", "GIST", "NavComposer", "Naive"},
                {}};
  auto row = [&](const std::string& name, const json& m) {
    std::vector<std::string> cells = {name};
    for (const char* k : {"gist", "navcomposer", "naive"})
      cells.push_back(Pct(At(m, std::string(k) + ".follower_success")));
    t.rows.push_back(std::move(cells));
  };
  row("sighted_typical", At(r, "instructions"));
  for (const auto& [name, m] : p.items()) row(name, m);
  return t;
}

std::optional<ReportTable> Examples(const json& r) {
  const json ex = At(r, "instructions.examples");
  if (!ex.is_object() || ex.empty()) return std::nullopt;
  ReportTable t{"instruction_examples",
                "The paper's two example scenarios, by method",
                "The instruction each method gives from the entrance.",
                {"Target", "Method", "Instruction"},
                {}};
  for (const auto& [target, by] : ex.items())
    for (const char* m : {"gist", "navcomposer", "naive"})
      t.rows.push_back({target, m, Num(At(by, m))});
  return t;
}

ReportTable Keyframes(const json& r, const PaperFigures& paper) {
  ReportTable t{"keyframes",
                "Keyframes, crops and mosaics",
                "Paper: the store walk of the GIST paper (8,668 frames → 660 "
                "keyframes, 39 mosaics).",
                {"Quantity", "Paper", "Ours"},
                {}};
  const json k = At(r, "keyframes");
  t.rows.push_back({"Frames", Thousands(paper.frames), Count(At(k, "frames"))});
  t.rows.push_back(
      {"Keyframes", Thousands(paper.keyframes), Count(At(k, "keyframes"))});
  t.rows.push_back({InSample(r, "keyframe_threshold")
                        ? "Reduction (calibrated here: the fit, not a result)"
                        : "Reduction",
                    Pct(json(1.0 - double(paper.keyframes) / paper.frames)),
                    Pct(At(k, "reduction"))});
  t.rows.push_back(
      {"Shelf detections", kNone, Count(At(k, "detections_shelf"))});
  const json strategy = At(k, "crop_strategy");
  t.rows.push_back({"Crop strategy",
                    "paper",
                    strategy.is_string() ? strategy.get<std::string>()
                                         : std::string(kNone)});
  if (strategy == "tracks") {
    t.rows.push_back({"Product tracks", kNone, Count(At(k, "tracks"))});
    t.rows.push_back(
        {"Tracks given a second view", kNone, Count(At(k, "tracks_doubtful"))});
    t.rows.push_back({"Tracks seen, unlabelled (blurred / budget)",
                      kNone,
                      Count(At(k, "tracks_unlabelled_blurred")) + " / " +
                          Count(At(k, "tracks_unlabelled_budget"))});
  }
  t.rows.push_back({"Crops", kNone, Count(At(k, "crops"))});
  t.rows.push_back(
      {"Mosaics", std::to_string(paper.mosaics), Count(At(k, "mosaics"))});
  t.rows.push_back({"Labeller calls", kNone, Count(At(k, "labeler_calls"))});
  t.rows.push_back(
      {"Map entries", kNone, Count(At(r, "semantic_map.products"))});
  return t;
}

ReportTable Timings(const json& r) {
  ReportTable t{"timings",
                "Timings",
                "Seconds each stage took when it was computed; a cached stage "
                "shows the time of the run that computed it. Total is the "
                "sum of the stages (the uncached end-to-end cost); wall is "
                "this run.",
                {"Stage", "Seconds", "This run"},
                {}};
  const json ts = At(r, "timings_s");
  const json cached = At(r, "run.cached");
  auto status = [&](const char* stage) -> std::string {
    if (!cached.is_object() || !cached.contains(stage)) return kNone;
    return cached[stage].get<bool>() ? "cached" : "computed";
  };
  for (const char* s : {"generate", "render", "map", "evaluate", "report"})
    t.rows.push_back({s, Num(At(ts, s), 1), status(s)});
  const json ms = At(ts, "map_stages");
  if (ms.is_object()) {
    for (auto it = ms.begin(); it != ms.end(); ++it)
      t.rows.push_back({"map: " + it.key(), Num(it.value(), 1), status("map")});
  }
  const json es = At(ts, "evaluate_parts");
  if (es.is_object()) {
    for (auto it = es.begin(); it != es.end(); ++it)
      t.rows.push_back(
          {"evaluate: " + it.key(), Num(it.value(), 1), status("map")});
  }
  t.rows.push_back({"Total", Num(At(ts, "total"), 1), kNone});
  t.rows.push_back({"Wall, this run", Num(At(r, "run.wall_s"), 1), kNone});
  if (At(r, "run.render_frames_per_s").is_number())
    t.rows.push_back({"Render throughput (frames/s)",
                      Num(At(r, "run.render_frames_per_s"), 1),
                      status("render")});
  if (At(r, "run.peak_rss_mb").is_number())
    t.rows.push_back({"Peak memory, this run (MB)",
                      Num(At(r, "run.peak_rss_mb"), 0),
                      kNone});
  return t;
}

std::optional<ReportTable> Pending(const json& r) {
  const json p = ArrayOr(At(r, "pending"));
  if (p.empty()) return std::nullopt;
  ReportTable t{"pending",
                "Pending",
                "Capabilities not built yet: their keys are in results.json "
                "as null.",
                {"Key", "Status"},
                {}};
  for (const json& k : p) t.rows.push_back({k.get<std::string>(), "pending"});
  return t;
}

std::string MdTable(const ReportTable& t) {
  std::string o = "| ";
  for (const auto& c : t.columns) o += EscapeMd(c) + " | ";
  o.pop_back();
  o += "\n|";
  for (size_t i = 0; i < t.columns.size(); ++i)
    o += i == 0 ? " --- |" : " ---: |";
  o += "\n";
  for (const auto& row : t.rows) {
    o += "| ";
    for (const auto& c : row) o += EscapeMd(c) + " | ";
    o.pop_back();
    o += "\n";
  }
  return o;
}

std::string HtmlTable(const ReportTable& t) {
  std::string o = "<table id=\"t-" + t.id + "\">\n<caption>" +
                  EscapeHtml(t.title) + "</caption>\n<thead><tr>";
  for (const auto& c : t.columns)
    o += "<th scope=\"col\">" + EscapeHtml(c) + "</th>";
  o += "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    o += "<tr>";
    for (size_t i = 0; i < row.size(); ++i) {
      if (i == 0) {
        o += "<th scope=\"row\">" + EscapeHtml(row[i]) + "</th>";
      } else {
        // Numbers right-aligned (tabular), text left-aligned.
        const char c = row[i].empty() ? ' ' : row[i][0];
        const bool numeric = std::isdigit(static_cast<unsigned char>(c)) ||
                             c == '-' || c == '+' || row[i] == kNone;
        o += numeric ? "<td>" : "<td class=\"text\">";
        o += EscapeHtml(row[i]) + "</td>";
      }
    }
    o += "</tr>\n";
  }
  o += "</tbody>\n</table>\n";
  return o;
}

// Report sections: a heading, tables and figures by id, in order.
struct Section {
  std::string heading;
  std::vector<std::string> items;  // "t:<table id>" or "f:<figure id>"
};

const std::vector<Section>& Sections() {
  static const std::vector<Section> s = {
      {"Summary", {"t:headline", "t:calibrations", "f:store"}},
      {"Scenarios", {"t:scenarios", "f:routes"}},
      {"Geometric map", {"t:map_quality", "f:occupancy", "f:topology"}},
      {"Reach", {"t:reach"}},
      {"Product map",
       {"f:products",
        "f:recall_vs_calls",
        "t:recall_by_level",
        "t:labels",
        "t:position_error",
        "t:labeler_sensitivity",
        "t:coverage_by_level",
        "t:recall_vs_calls",
        "t:keyframes"}},
      {"Zones and search",
       {"f:zones", "t:zones", "t:search_splits", "t:search"}},
      {"Localization",
       {"t:localization_headline",
        "t:localization",
        "f:localization",
        "t:particle_filter"}},
      {"Route instructions",
       {"t:criteria",
        "t:difficulty",
        "t:probe",
        "t:personas",
        "t:instruction_examples"}},
      {"Timings", {"t:timings"}},
      {"Pending", {"t:pending"}},
  };
  return s;
}

std::string Title(const json& r) {
  return StrFormat("GIST bench: %s, seed %s",
                   Num(At(r, "preset")).c_str(),
                   Num(At(r, "seed")).c_str());
}

std::string ProvenanceLine(const json& r, bool markdown) {
  const json p = At(r, "provenance");
  std::string commit = Num(At(p, "commit"));
  if (commit.size() > 12) commit = commit.substr(0, 12);
  return StrFormat(markdown ? "%s · commit %s · %s (%s cores, %s) · `%s`"
                            : "%s · commit %s · %s (%s cores, %s) · %s",
                   Num(At(p, "date_utc")).c_str(),
                   commit.c_str(),
                   Num(At(p, "machine.hostname")).c_str(),
                   Num(At(p, "machine.nproc")).c_str(),
                   Num(At(p, "machine.cpu_model")).c_str(),
                   Num(At(p, "command")).c_str());
}

template <typename T>
const T* FindById(const std::vector<T>& v, std::string_view id) {
  for (const T& x : v)
    if (x.id == id) return &x;
  return nullptr;
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return !p.empty() && fs::is_regular_file(p, ec);
}

std::vector<ReportTable> BenchTablesOrThrow(const nlohmann::json& r);

}  // namespace

Result<std::vector<ReportTable>> BenchTables(const nlohmann::json& r) {
  try {
    return BenchTablesOrThrow(r);
  } catch (const nlohmann::json::exception& e) {
    return ParseError(std::string("results: unexpected shape: ") + e.what());
  }
}

namespace {
std::vector<ReportTable> BenchTablesOrThrow(const nlohmann::json& r) {
  const PaperFigures paper;
  std::vector<ReportTable> t;
  t.push_back(Headline(r, paper));
  if (auto x = Calibrations(r)) t.push_back(*std::move(x));
  if (auto x = Scenarios(r)) t.push_back(*std::move(x));
  t.push_back(MapQuality(r));
  if (auto x = Reach(r)) t.push_back(*std::move(x));
  if (auto x = RecallByLevel(r)) t.push_back(*std::move(x));
  if (auto x = Labels(r)) t.push_back(*std::move(x));
  if (auto x = PositionError(r)) t.push_back(*std::move(x));
  if (auto x = Sensitivity(r)) t.push_back(*std::move(x));
  if (auto x = CoverageByLevel(r)) t.push_back(*std::move(x));
  if (auto x = RecallAgainstCalls(r)) t.push_back(*std::move(x));
  t.push_back(Keyframes(r, paper));
  if (auto x = Zones(r)) t.push_back(*std::move(x));
  if (auto x = SearchSplits(r)) t.push_back(*std::move(x));
  if (auto x = Search(r)) t.push_back(*std::move(x));
  if (auto x = LocalizationHeadline(r)) t.push_back(*std::move(x));
  if (auto x = Localization(r)) t.push_back(*std::move(x));
  if (auto x = ParticleFilter(r)) t.push_back(*std::move(x));
  if (auto x = Criteria(r)) t.push_back(*std::move(x));
  if (auto x = Difficulty(r)) t.push_back(*std::move(x));
  if (auto x = Probe(r)) t.push_back(*std::move(x));
  if (auto x = Personas(r)) t.push_back(*std::move(x));
  if (auto x = Examples(r)) t.push_back(*std::move(x));
  t.push_back(Timings(r));
  if (auto x = Pending(r)) t.push_back(*std::move(x));
  return t;
}
}  // namespace

std::string TableCsv(const ReportTable& t) {
  auto cell = [](std::string s) {
    if (s == kNone) return std::string();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  std::string o;
  auto line = [&](const std::vector<std::string>& row) {
    for (size_t i = 0; i < row.size(); ++i) {
      if (i > 0) o += ',';
      o += cell(row[i]);
    }
    o += "\n";
  };
  line(t.columns);
  for (const auto& row : t.rows) line(row);
  return o;
}

std::string TableMarkdown(const ReportTable& table) { return MdTable(table); }

std::string BenchReportMarkdown(const nlohmann::json& r,
                                const std::vector<ReportTable>& tables,
                                const std::vector<ReportFigure>& figures) {
  std::string o = "# " + Title(r) + "\n\n" + ProvenanceLine(r, true) + "\n\n";
  o += "Every table is also a CSV in `tables/`; every number is in "
       "`results.json`, whose `config` is the effective configuration.\n";
  for (const Section& s : Sections()) {
    std::string body;
    for (const std::string& item : s.items) {
      const std::string id = item.substr(2);
      if (item[0] == 't') {
        const ReportTable* t = FindById(tables, id);
        if (t == nullptr) continue;
        body += "\n### " + t->title + "\n\n" + MdTable(*t) + "\n" + t->note +
                " (`tables/" + t->id + ".csv`)\n";
      } else {
        const ReportFigure* f = FindById(figures, id);
        if (f == nullptr || !Exists(f->png)) continue;
        body += "\n![" + EscapeMd(f->alt) + "](" + f->relative + ")\n\n*" +
                EscapeMd(f->title) + "*\n";
      }
    }
    if (!body.empty()) o += "\n## " + s.heading + "\n" + body;
  }
  return o;
}

Result<std::string> BenchReportHtml(const nlohmann::json& r,
                                    const std::vector<ReportTable>& tables,
                                    const std::vector<ReportFigure>& figures) {
  const std::string title = Title(r);
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, "
      "initial-scale=1\">\n"
      "<title>" +
      EscapeHtml(title) +
      "</title>\n<style>\n"
      "body{font-family:system-ui,-apple-system,\"Segoe UI\",Roboto,sans-serif;"
      "color:#1a1a1a;background:#fff;max-width:1100px;margin:0 auto;"
      "padding:1.5rem;line-height:1.45}\n"
      "h1{font-size:1.7rem;margin-bottom:.3rem}h2{font-size:1.35rem;"
      "border-bottom:2px solid "
      "#1f4e79;padding-bottom:.2rem;margin-top:2.2rem}\n"
      "p.meta{color:#3b3b3b;font-size:.9rem}code{font-size:.85rem}\n"
      "table{border-collapse:collapse;margin:1.2rem 0 .3rem;font-size:.92rem;"
      "min-width:32rem}\n"
      "caption{text-align:left;font-weight:600;font-size:1.05rem;"
      "padding-bottom:.35rem;color:#1a1a1a}\n"
      "th,td{border:1px solid #9aa5b1;padding:.3rem .6rem;vertical-align:top}\n"
      "thead th{background:#1f4e79;color:#fff;text-align:left}\n"
      "tbody th{text-align:left;font-weight:500;background:#f2f5f8}\n"
      "td{text-align:right;font-variant-numeric:tabular-nums}td.text{text-"
      "align:left}\n"
      "tbody tr:nth-child(even) td{background:#f7f9fb}\n"
      "p.note{font-size:.88rem;color:#333;margin-top:.2rem;max-width:60rem}\n"
      "figure{margin:1.5rem 0}img{max-width:100%;height:auto;"
      "border:1px solid #c9d1d9}\nfigcaption{font-size:.9rem;color:#333}\n"
      "a{color:#0b4f9c}\n</style>\n</head>\n<body>\n<main>\n"
      "<h1>" +
      EscapeHtml(title) + "</h1>\n<p class=\"meta\">" +
      EscapeHtml(ProvenanceLine(r, false)) +
      "</p>\n"
      "<p>Every table is also a CSV in <code>tables/</code>; every number is "
      "in <code>results.json</code>, whose <code>config</code> is the "
      "effective configuration.</p>\n";
  for (const Section& s : Sections()) {
    std::string body;
    for (const std::string& item : s.items) {
      const std::string id = item.substr(2);
      if (item[0] == 't') {
        const ReportTable* t = FindById(tables, id);
        if (t == nullptr) continue;
        body += HtmlTable(*t) + "<p class=\"note\">" + EscapeHtml(t->note) +
                " <a href=\"tables/" + t->id + ".csv\">CSV</a></p>\n";
      } else {
        const ReportFigure* f = FindById(figures, id);
        if (f == nullptr || !Exists(f->png)) continue;
        GIST_ASSIGN_OR_RETURN(
            const std::string png,
            io::ReadFileBounded(f->png, 256 << 20, "a report figure"));
        body += "<figure>\n<img src=\"data:image/png;base64," + Base64(png) +
                "\" alt=\"" + EscapeHtml(f->alt) + "\">\n<figcaption>" +
                EscapeHtml(f->title) + "</figcaption>\n</figure>\n";
      }
    }
    if (!body.empty())
      o += "<section>\n<h2>" + EscapeHtml(s.heading) + "</h2>\n" + body +
           "</section>\n";
  }
  o += "</main>\n</body>\n</html>\n";
  return o;
}

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) |
                       (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    o += kAlphabet[v >> 18];
    o += kAlphabet[(v >> 12) & 63];
    o += kAlphabet[(v >> 6) & 63];
    o += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint8_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= uint8_t(bytes[i + 1]) << 8;
    o += kAlphabet[v >> 18];
    o += kAlphabet[(v >> 12) & 63];
    o += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    o += '=';
  }
  return o;
}

}  // namespace gist::reports
