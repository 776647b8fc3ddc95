// What another system hands in to `gist score`: its answers to the tasks of
// a task pack (tasks/task_pack.h), in formats this field already reads where
// one exists. Every file is optional; a task whose files are absent is listed
// as missing, never scored as zero. Coordinates are metres on the floor in
// the map frame: x = capture world x, y = −(capture world z), the frame of
// the capture's own poses (ARKit's world frame, y up), as `gist map` writes
// its maps.
//
//   DIR/submission.json   {"format_version": 1, "name": "My system",
//                          "description": "..."}            (required)
//   DIR/occupancy.yaml    ROS map_server map (+ the PGM it names)
//   DIR/graph.geojson     nav2 Route Server graph (topology::GraphFromGeoJson)
//   DIR/products.json     {"format_version": 1, "products": [{"label",
//                          "position_m": [x, y], "brand"?, "category"?,
//                          "sharp"?}]}
//   DIR/search.json       {"format_version": 1, "answers": [{"query": id,
//                          "targets": [{"kind": "product"|"zone", "label",
//                          "position_m": [x, y], "brand"?, "category"?}],
//                          "route_m"?}]}
//   DIR/localization.csv  frame,rank,x_m,y_m,yaw_deg (rank 1 = best; the
//                          frames of the pack's second walk)
//   DIR/instructions.json {"format_version": 1, "instructions": [
//                          {"scenario": id, "text": "..."}]}
//
// Reading is strict: unknown keys, NaN or infinite numbers, a query,
// frame or scenario the pack does not ask for, a repeated one, a rank gap —
// each is an error naming the file, the line or entry and the field.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"
#include "gist/topology/graph.h"

namespace gist::harness::tasks {

inline constexpr int kSubmissionFormatVersion = 1;

struct SubmittedProduct {
  std::string label;  // the product's name as the system read it
  std::string brand;
  std::string category;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  // false: the system's own flag for an unreliable entry (GIST's blurred
  // entries); search's "mapped" reads only sharp ones.
  bool sharp = true;
};

enum class TargetKind { kProduct, kZone };

struct SubmittedTarget {
  TargetKind kind = TargetKind::kProduct;
  std::string label;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  std::string brand, category;  // a product target's, optional
};

struct SubmittedAnswer {
  std::string query;                     // the pack's query id
  std::vector<SubmittedTarget> targets;  // best first (dishes: one per need)
  std::optional<double> route_m;         // the walk from the start, if known
};

struct SubmittedPose {
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;  // heading in the floor plane, counter-clockwise
};

// What the pack asks, for validating a submission against it.
struct TaskIds {
  std::vector<std::string> queries;    // search query ids
  int walk_frames = 0;                 // localization frames 0..n-1
  std::vector<std::string> scenarios;  // instruction scenario ids
};

struct Submission {
  std::string name;
  std::string description;
  std::optional<map::OccupancyGrid> occupancy;
  std::optional<topology::Graph> graph;
  std::optional<std::vector<SubmittedProduct>> products;
  std::optional<std::vector<SubmittedAnswer>> search;  // in the pack's order
  // frame → hypotheses, best first.
  std::optional<std::map<int, std::vector<SubmittedPose>>> localization;
  std::optional<std::map<std::string, std::string>> instructions;
};

// Reads DIR (see above), checking every id against `ids`.
Result<Submission> ReadSubmission(const std::filesystem::path& dir,
                                  const TaskIds& ids);

// Writes the parts `s` has into `dir` (an existing folder), each file
// atomically, in the formats ReadSubmission reads (numbers round-trip
// exactly).
Status WriteSubmission(const Submission& s, const std::filesystem::path& dir);

}  // namespace gist::harness::tasks
