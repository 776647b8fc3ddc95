// A 2-D occupancy grid in the map (floor-plan) frame, and its ROS map_server
// / nav2 form (YAML + trinary PGM).
//
// Map frame: metres, x and y on the floor, y "up" in figures. Cell (col, row)
// covers x in [origin.x + col·res, origin.x + (col+1)·res) and likewise y with
// row 0 at the *bottom* (smallest y). The PGM is written top row first, as
// map_server expects, with 254 free, 0 occupied, 205 unknown; the YAML origin
// is the lower-left corner of the lower-left pixel.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "gist/common/status.h"

namespace gist::map {

enum class Cell : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // A width×height grid filled with `fill`. GIST_CHECKs positive sizes.
  OccupancyGrid(int width,
                int height,
                double resolution_m,
                Eigen::Vector2d origin_m,
                Cell fill = Cell::kUnknown);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  const Eigen::Vector2d& origin_m() const { return origin_m_; }

  bool Contains(int col, int row) const {
    return col >= 0 && row >= 0 && col < width_ && row < height_;
  }
  Cell at(int col, int row) const { return cells_[Index(col, row)]; }
  void set(int col, int row, Cell value) { cells_[Index(col, row)] = value; }

  // Cell containing map point p (may be outside the grid; check Contains).
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p_map) const;
  // Centre of cell (col, row) in the map frame.
  Eigen::Vector2d CenterOf(int col, int row) const;

  // Sets every cell whose centre lies in the axis-aligned box [lo, hi].
  void FillBox(const Eigen::Vector2d& lo,
               const Eigen::Vector2d& hi,
               Cell value);

  int64_t Count(Cell value) const;
  const std::vector<Cell>& cells() const { return cells_; }

  // 8-bit image, top row first: 254 free, 0 occupied, 205 unknown.
  cv::Mat ToImage() const;

 private:
  size_t Index(int col, int row) const {
    return static_cast<size_t>(row) * static_cast<size_t>(width_) +
           static_cast<size_t>(col);
  }
  int width_ = 0;
  int height_ = 0;
  double resolution_m_ = 0.05;
  Eigen::Vector2d origin_m_ = Eigen::Vector2d::Zero();
  std::vector<Cell> cells_;
};

// Writes `<stem>.pgm` and `<stem>.yaml` into `folder` (atomically, each file).
Status WriteRosMap(const OccupancyGrid& grid,
                   const std::filesystem::path& folder,
                   const std::string& stem);

struct RosMapReadOptions {
  // Only the three values WriteRosMap writes (0 occupied, 205 unknown, 254
  // free) may appear: for a map bundle's own grid, where any other value
  // means the image was edited or replaced. Off: any grey value is
  // thresholded, as map_server does.
  bool gist_values_only = false;
  // The image's sides are checked from its header, before it is decoded.
  int max_side = 20000;  // 1 km at 5 cm
};

// Reads a map_server YAML (trinary mode) and the image it names.
Result<OccupancyGrid> ReadRosMap(const std::filesystem::path& yaml_path,
                                 const RosMapReadOptions& options = {});

}  // namespace gist::map
