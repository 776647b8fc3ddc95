// The cells of a Bresenham line between two grid cells, in order from a to b
// (both included): the one line rasteriser line-of-sight checks and metrics
// share.
//
//   bool clear = VisitLineCells(a, b, [&](int col, int row) {
//     return mask.at<uint8_t>(row, col) != 0;  // false stops the walk
//   });
#pragma once

#include <Eigen/Core>
#include <cstdlib>

namespace gist::map {

// Calls visit(col, row) for each cell; stops early and returns false as soon
// as visit returns false, else returns true.
template <typename Visit>
bool VisitLineCells(const Eigen::Vector2i& a,
                    const Eigen::Vector2i& b,
                    Visit&& visit) {
  int x = a.x(), y = a.y();
  const int dx = std::abs(b.x() - x), sx = x < b.x() ? 1 : -1;
  const int dy = -std::abs(b.y() - y), sy = y < b.y() ? 1 : -1;
  int err = dx + dy;
  while (true) {
    if (!visit(x, y)) return false;
    if (x == b.x() && y == b.y()) return true;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y += sy;
    }
  }
}

}  // namespace gist::map
