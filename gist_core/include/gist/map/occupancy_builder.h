// The 2-D occupancy grid of a capture (paper §3.1): a height slice of the
// depth point cloud marks obstacles, depth rays carve free space, everything
// never observed stays unknown. Runs on any capture, a real phone scan with
// only depth, confidence and poses included (RGB is never read).
//
//   GIST_ASSIGN_OR_RETURN(auto capture, capture::Capture::Open("scan/"));
//   GIST_ASSIGN_OR_RETURN(OccupancyBuild build,
//                         BuildOccupancy(capture, OccupancyOptions{}));
//   GIST_RETURN_IF_ERROR(WriteRosMap(build.grid, "MAP/", "occupancy"));
//
// Map frame. Map (x, y) = (world x, −world z); height = world y (world +y up,
// gravity along −y, as the Stray Scanner app writes odometry.csv). For the
// simulator this is exactly the plan frame of the scene (world = (x, z, −y) of
// plan), so ground-truth rasters line up with no transform. For a real scan it
// is an arbitrary but fixed floor frame: x and y on the floor, anchored where
// ARKit started tracking.
//
// Algorithm, per used frame and per sampled depth pixel with a return, enough
// confidence and a range within max_range_m:
//   1. unproject p_world = world_T_camera · z·K⁻¹(u + ½, v + ½, 1), the depth
//      intrinsics K being the capture's (per-frame K when odometry.csv has it)
//      scaled to the depth image;
//   2. classify by h = p_world.y − floor height: floor (|h| <
//      slice_min_height_m), obstacle (slice_min ≤ h ≤ slice_max), above the
//      slice (ceilings, tops of high walls) or below the floor (noise,
//      reflections; dropped);
//   3. obstacle points vote a "hit" for their cell in the height band of
//      their height (bands of band_height_m over the slice);
//   4. the ray camera → point, projected on the floor and clipped to the part
//      whose height is ≤ slice_max_height_m, is walked cell by cell (2-D
//      Bresenham); every cell passed votes a "miss" in the band the ray has
//      there, unless the frame hit that band of that cell. A floor point's
//      own cell is passed too; an obstacle point's is not.
// Votes count frames (a frame votes at most once per band of a cell), so
// pixel density does not weigh in; bands keep a ray passing over a low
// obstacle (a table, a counter) from erasing the hits on its top. A cell is
// occupied when some band has ≥ occupied_min_frames hit frames making ≥
// occupied_min_hit_fraction of that band's hit + miss frames; else free when
// rays of ≥ free_min_frames frames crossed it; else unknown.
//
// The floor height is the lowest strong mode of a histogram of the heights of
// points sampled over the walk, 0.3–3 m below the median camera height; per
// segment of floor_segment_frames frames likewise, interpolated between
// segments, so that h follows vertical odometry drift. The grid is cropped to
// the known cells plus margin_m, its origin a multiple of resolution_m.
//
// Cost: per frame, decoding its depth and confidence PNGs, O(pixels /
// stride²) for the points and O(cells it sees × bands) for the carving (rays
// are carved from their far end and stop where another ray of the frame has
// been). Frames are split over `threads` workers, each with its own integer
// evidence grids, summed afterwards: the result is byte-identical for any
// thread count. Memory: 12 bytes per (band, cell) per thread.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "gist/capture/capture.h"
#include "gist/common/progress.h"
#include "gist/common/status.h"
#include "gist/map/occupancy_grid.h"

namespace gist::map {

struct OccupancyOptions {
  // Cell size of the grid. Paper: 0.05 m/px. Range [0.01, 1].
  double resolution_m = 0.05;

  // Depth pixels with an ARKit confidence below this are ignored (0 low, 1
  // medium, 2 high; captures without confidence maps count as 2). 1 keeps the
  // medium returns, which carry the aisle floor beyond 3 m. Range [0, 2].
  int min_confidence = 1;

  // Returns farther than this (range along the ray, metres) are ignored: phone
  // LiDAR is unreliable near its ~5 m limit. Range (0, 20].
  double max_range_m = 4.0;

  // Every pixel_stride-th depth pixel in u and v is used (2 → 128×96 rays of a
  // 256×192 frame). At 4 m a stride of 2 still samples every ~3 cm, finer than
  // a cell. Range [1, 16].
  int pixel_stride = 2;

  // Every frame_stride-th frame of the capture is used (1 = all). Range [1,
  // 1000].
  int frame_stride = 1;

  // The obstacle slice, heights above the estimated floor. Points below
  // slice_min_height_m (and above −slice_min_height_m) are floor; points in
  // [slice_min, slice_max] are obstacles. 0.10 m clears floor noise and a few
  // cm of vertical odometry drift; 2.0 m is above a person and below ceilings
  // (≥ 2.4 m), while shelving (1.9–2.2 m) is caught by its lower part. Ranges:
  // min in [0.02, 1], max in (min, 5].
  double slice_min_height_m = 0.10;
  double slice_max_height_m = 2.0;

  // Height of the bands the slice is divided into for evidence (the last
  // band may be shorter). A ray passing over a low obstacle only contradicts
  // hits at the heights it passed, so a table top seen from above stays an
  // obstacle. 0.25 m: 8 bands in the default slice. Range [0.05, 5].
  double band_height_m = 0.25;

  // A cell is occupied when, in some height band, at least
  // occupied_min_frames frames had an obstacle point there and they make at
  // least occupied_min_hit_fraction of the frames that observed that band of
  // the cell (hit or crossed by a ray). Rays of a frame cross a real
  // obstacle's cell at the heights it occupies only through noise, while the
  // aisle cell beside a shelf face is crossed by most frames that see the
  // face, so the fraction separates them; 2 frames reject single-frame
  // outliers (flying pixels at depth edges). Ranges: frames [1, 10⁶],
  // fraction [0, 1].
  int occupied_min_frames = 2;
  double occupied_min_hit_fraction = 0.2;

  // A cell that is not occupied is free when rays of at least this many
  // frames crossed it (or ended on its floor). Range [1, 10⁶].
  int free_min_frames = 2;

  // Unknown border kept around the known cells of the grid. Range [0, 10].
  double margin_m = 0.5;

  // Frames sampled (evenly over the used ones) for the floor height
  // histograms; at least 30 per floor segment. Range [1, 10⁶].
  int floor_sample_frames = 400;

  // The floor height is estimated per run of this many used frames and
  // interpolated between run centres, following vertical odometry drift
  // (a few cm per minute is common; the simulator's default drift reaches
  // 12 cm over a 14.5 min walk). 600 = a minute at 10 fps. A run whose own
  // estimate is missing or off the walk's by more than 0.3 m takes the
  // walk's. Range [10, 10⁶].
  int floor_segment_frames = 600;

  // Worker threads. Does not change the result. Range [1, 64].
  int threads = 2;

  // InvalidArgument naming the field, e.g.
  // "occupancy.max_range_m = -1: must be in (0, 20]".
  Status Validate() const;
};

nlohmann::json ToJson(const OccupancyOptions& o);
// Strict: unknown keys and out-of-range values are errors naming the field,
// prefixed by `source` (a file path or a dotted location such as "occupancy").
Result<OccupancyOptions> OccupancyOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source);

// What BuildOccupancy made, and the numbers a report needs.
struct OccupancyBuild {
  OccupancyGrid grid;
  OccupancyOptions options;  // as used

  // World y of the floor: the median over used frames of the floor each was
  // classified against. Per-segment floor heights (see floor_segment_frames):
  // how many, their range (floor_max_m − floor_min_m is the vertical drift
  // followed).
  double floor_height_m = 0;
  int floor_segments = 0;
  double floor_min_m = 0;
  double floor_max_m = 0;
  // Median camera height above its frame's floor (a handheld walk: ~1.2–1.5
  // m).
  double camera_height_m = 0;

  int frames_total = 0;  // in the capture
  int frames_used = 0;   // after frame_stride
  int floor_frames_sampled = 0;

  // Sampled depth pixels of the used frames, by fate. points_floor +
  // points_obstacle + points_above_slice are the points used.
  int64_t pixels_sampled = 0;
  int64_t pixels_no_return = 0;       // depth 0
  int64_t pixels_low_confidence = 0;  // below min_confidence
  int64_t pixels_out_of_range = 0;    // beyond max_range_m
  int64_t points_below_floor = 0;     // h < −slice_min_height_m, dropped
  int64_t points_floor = 0;
  int64_t points_obstacle = 0;
  int64_t points_above_slice = 0;
  int64_t points_used() const {
    return points_floor + points_obstacle + points_above_slice;
  }

  int64_t free_cells = 0;
  int64_t occupied_cells = 0;
  int64_t unknown_cells = 0;

  double seconds = 0;  // wall time of BuildOccupancy
};

// Everything but the grid and the wall time (so that equal builds give equal
// JSON): options, floor, frame and point counts, cell counts, grid geometry.
nlohmann::json ToJson(const OccupancyBuild& b);

// Builds the grid from every frame_stride-th frame. Errors: invalid options
// (naming the field), a capture with no frames, a depth or confidence image
// that fails to load (naming the file), no floor found below the cameras, or
// poses spread so far that the evidence would exceed 2^25 (band, cell)
// entries (100 m × 100 m at the defaults; 12 bytes each per thread). Progress
// reports two steps: "occupancy floor" (sampled frames) and "occupancy" (used
// frames).
Result<OccupancyBuild> BuildOccupancy(const capture::Capture& capture,
                                      const OccupancyOptions& options,
                                      Progress& progress = NullProgress());

// The floor height (world y) under each frame of the capture, as
// BuildOccupancy classifies that frame's points against (frames between two
// used ones take the earlier's). For stages that slice the depth as
// occupancy does (pose refinement). Errors as BuildOccupancy's floor step.
Result<std::vector<double>> EstimateFloorHeights(
    const capture::Capture& capture,
    const OccupancyOptions& options,
    Progress& progress = NullProgress());

}  // namespace gist::map
