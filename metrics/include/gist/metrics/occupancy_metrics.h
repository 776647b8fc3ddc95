// Score of a built occupancy grid (paper §3.1, map::BuildOccupancy) against
// the generator's ground-truth raster (GeneratedStore::occupancy: walls and
// fixture footprints occupied, the store floor free, outside unknown).
//
//   OccupancyScore s = ScoreOccupancy(build.grid, store.occupancy);
//   s.free.iou, s.occupied.recall, s.occupied_tolerant.precision, s.coverage
//
// Both grids are in the map frame (for a simulated capture the plan frame).
// Cells are compared on the truth's lattice, extended to cover the built grid
// too: each lattice cell takes the truth label of its own cell (unknown
// outside the truth grid) and the built label of the built cell containing
// its centre (unknown outside the built grid). Grids of different resolution
// or offset are thereby resampled by cell centres; counts are in truth cells.
//
// Per class (occupied, free), over the lattice:
//   TP = built and truth both the class; FP = built the class, truth not
//   (including truth unknown: a built claim about space off the map is
//   wrong); FN = truth the class, built not (including built unknown: what
//   the build never observed is missed).
//   IoU = TP / (TP + FP + FN), precision = TP / (TP + FP), recall = TP / (TP +
//   FN). So unknown built cells lower recall and IoU, never precision.
// A ratio with a zero denominator is NaN (null in JSON): e.g. the precision
// of a build with no occupied cell.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "gist/map/occupancy_grid.h"

namespace gist::metrics {

struct OccupancyScoreOptions {
  // Tolerance of the occupied scores "within tolerance", in truth cells
  // (Chebyshev distance). Walls are thin (the truth draws them 2 cells thick,
  // the built wall's hits fall either side of a cell boundary), so an exact
  // cell match under-rates a map that is right to a cell. Range >= 0.
  int tolerance_cells = 1;
};

struct ClassScore {
  int64_t true_positive = 0;
  int64_t false_positive = 0;
  int64_t false_negative = 0;
  double iou = 0;
  double precision = 0;
  double recall = 0;
};

// Occupied cells matched within a distance: precision = built occupied cells
// with a truth occupied cell within `cells` / built occupied cells; recall =
// truth occupied cells with a built occupied cell within `cells` / truth
// occupied cells; f1 their harmonic mean.
struct ToleranceScore {
  int cells = 1;
  double precision = 0;
  double recall = 0;
  double f1 = 0;
};

struct OccupancyScore {
  OccupancyScoreOptions options;
  double resolution_m = 0;  // of the lattice (the truth's)
  ClassScore occupied;
  ClassScore free;
  ToleranceScore occupied_tolerant;
  // Share of truth free cells the build knows at all (free or occupied).
  double coverage = 0;
  // confusion[built][truth], indexed by map::Cell (0 unknown, 1 free, 2
  // occupied), in lattice cells.
  std::array<std::array<int64_t, 3>, 3> confusion{};
  // Built free or occupied cells where the truth is unknown or absent (seen
  // through a wall, or drift shifting the map): counted as false positives
  // above, and reported on their own.
  int64_t built_known_off_map = 0;
};

// Scores `built` against `truth`; an empty grid (0 cells) scores as all
// unknown.
OccupancyScore ScoreOccupancy(const map::OccupancyGrid& built,
                              const map::OccupancyGrid& truth,
                              const OccupancyScoreOptions& options = {});

// For MAP/metrics.json: the scores (NaN as null), counts and the confusion
// matrix as {"built_free": {"truth_unknown": n, ...}, ...}.
nlohmann::json ToJson(const OccupancyScore& score);

}  // namespace gist::metrics
