#include "gist/topology/thinning.h"

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

namespace gist::topology {
namespace {

static_assert(std::endian::native == std::endian::little,
              "NeighbourCode packs bytes loaded as little-endian words");

// Working pixel values. Bit 7 is foreground, which is all the neighbourhood
// code reads; bit 0 is cleared while a foreground pixel waits in the work
// list, so the list needs no separate "queued" array. Border pixels are
// marked queued for good (they are never examined) and reset at the end.
constexpr uint8_t kBackground = 0x00;
constexpr uint8_t kForeground = 0xFF;
constexpr uint8_t kQueued = 0xFE;
static_assert(kForeground == 0xFF && kQueued == kForeground - 1,
              "queueing relies on (pixel + 1) >> 8 and pixel - 1");

// The neighbourhood code: bit i is set when neighbour i is foreground, with
// the neighbours numbered in the order NeighbourCode gathers them.
constexpr uint32_t kNorthWest = 1u << 0;
constexpr uint32_t kNorth = 1u << 1;
constexpr uint32_t kNorthEast = 1u << 2;
constexpr uint32_t kWest = 1u << 3;
constexpr uint32_t kEast = 1u << 4;
constexpr uint32_t kSouthWest = 1u << 5;
constexpr uint32_t kSouth = 1u << 6;
constexpr uint32_t kSouthEast = 1u << 7;
constexpr uint32_t kFourNeighbours = kNorth | kEast | kSouth | kWest;

// removable[code] for one sub-iteration (Zhang & Suen's conditions, with P2
// north and P3..P9 clockwise from it): exactly one 0→1 transition in the
// cyclic sequence P2..P9, 2..6 foreground neighbours, and the products
// P2·P4·P6 and P4·P6·P8 (sub-iteration 0) or P2·P4·P8 and P2·P6·P8
// (sub-iteration 1) both zero.
constexpr std::array<uint8_t, 256> RemovalTable(int sub_iteration) {
  constexpr std::array<uint32_t, 8> kClockwiseFromNorth = {kNorth,
                                                           kNorthEast,
                                                           kEast,
                                                           kSouthEast,
                                                           kSouth,
                                                           kSouthWest,
                                                           kWest,
                                                           kNorthWest};
  std::array<uint8_t, 256> table{};
  for (uint32_t code = 0; code < 256; ++code) {
    int transitions = 0;
    int neighbours = 0;
    for (int k = 0; k < 8; ++k) {
      const bool here = code & kClockwiseFromNorth[k];
      const bool next = code & kClockwiseFromNorth[(k + 1) % 8];
      transitions += (!here && next) ? 1 : 0;
      neighbours += here ? 1 : 0;
    }
    const bool p2 = code & kNorth;
    const bool p4 = code & kEast;
    const bool p6 = code & kSouth;
    const bool p8 = code & kWest;
    const bool products_zero = sub_iteration == 0
                                   ? !(p2 && p4 && p6) && !(p4 && p6 && p8)
                                   : !(p2 && p4 && p8) && !(p2 && p6 && p8);
    table[code] =
        transitions == 1 && neighbours >= 2 && neighbours <= 6 && products_zero;
  }
  return table;
}

constexpr std::array<std::array<uint8_t, 256>, 2> kRemovable = {
    RemovalTable(0), RemovalTable(1)};

inline uint64_t Load32(const uint8_t* p) {
  uint32_t word;
  std::memcpy(&word, p, sizeof word);
  return word;
}

inline uint64_t Load64(const uint8_t* p) {
  uint64_t word;
  std::memcpy(&word, p, sizeof word);
  return word;
}

// The 8 neighbours of the interior pixel `p` as one byte per neighbour in a
// 64-bit word (NW N NE W E SW S SE, low byte first), then bit 7 of each byte
// moved to bit i of the code with one multiply. The three 4-byte loads read
// one byte past the 3×3 block (after NE, after E, before SW), which for an
// interior pixel is still inside the continuous image.
inline uint32_t NeighbourCode(const uint8_t* p, ptrdiff_t stride) {
  const uint64_t above = Load32(p - stride - 1) & 0xFFFFFFu;  // NW N NE
  const uint64_t middle = Load32(p - 1);                      // W p E
  const uint64_t west_east = (middle & 0xFFu) | ((middle >> 8) & 0xFF00u);
  const uint64_t below = Load32(p + stride - 2) >> 8;  // SW S SE
  const uint64_t bytes = above | (west_east << 24) | (below << 40);
  return static_cast<uint32_t>(
      ((bytes & 0x8080808080808080u) * 0x0002040810204081u) >> 56);
}

// A list of pixel indices in storage sized up front, appended to without a
// branch: the entry is always written, and kept only if `keep` is 1.
struct IndexList {
  void Append(int32_t index, uint32_t keep) {
    data[size] = index;
    size += keep;
  }
  int32_t operator[](size_t i) const { return data[i]; }

  int32_t* data = nullptr;
  size_t size = 0;
};

void SetBorder(cv::Mat& image, uint8_t from, uint8_t to) {
  auto set = [&](uint8_t& pixel) {
    if (pixel == from) pixel = to;
  };
  const int last_row = image.rows - 1;
  const int last_col = image.cols - 1;
  for (int c = 0; c <= last_col; ++c) {
    set(image.at<uint8_t>(0, c));
    set(image.at<uint8_t>(last_row, c));
  }
  for (int r = 1; r < last_row; ++r) {
    set(image.at<uint8_t>(r, 0));
    set(image.at<uint8_t>(r, last_col));
  }
}

}  // namespace

Result<cv::Mat> ThinZhangSuen(const cv::Mat& binary) {
  if (binary.empty()) {
    return InvalidArgument("ThinZhangSuen: the input image is empty");
  }
  if (binary.type() != CV_8UC1) {
    return InvalidArgument("ThinZhangSuen: the input image has type " +
                           cv::typeToString(binary.type()) +
                           ", expected CV_8UC1");
  }
  if (binary.total() >
      static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return InvalidArgument("ThinZhangSuen: the input image has " +
                           std::to_string(binary.total()) +
                           " pixels, more than 2^31 - 1");
  }

  // OpenCV's `input / 255` rounds, so 128..255 become foreground.
  cv::Mat image;
  cv::threshold(binary, image, 127, kForeground, cv::THRESH_BINARY);
  const int rows = image.rows;
  const int cols = image.cols;
  if (rows < 3 || cols < 3) return image;  // no pixel off the border

  GIST_CHECK(image.isContinuous(), "cv::threshold allocates a new matrix");
  uint8_t* const pixels = image.data;
  const ptrdiff_t stride = cols;
  SetBorder(image, kForeground, kQueued);

  // A pixel's decision depends only on its 8-neighbourhood, so after the
  // first two sub-iterations a sub-iteration re-examines only the foreground
  // neighbours of the pixels removed by the two sub-iterations before it: any
  // other pixel sees the neighbourhood it had when the same sub-iteration
  // last kept it. Lists hold distinct foreground pixels, so `total + 1`
  // entries (one spare for the branch-free appends) always suffice.
  const size_t capacity = image.total() + 1;
  const auto storage = std::make_unique_for_overwrite<int32_t[]>(4 * capacity);
  // removed: by the last sub-iteration; exposed: the foreground neighbours
  // of those removed by the one before; work: the pixels to examine.
  IndexList removed{storage.get(), 0};
  IndexList removed_now{storage.get() + capacity, 0};
  IndexList exposed{storage.get() + 2 * capacity, 0};
  IndexList work{storage.get() + 3 * capacity, 0};

  // Sub-iteration 0 examines every interior foreground pixel. Removal needs a
  // background 4-neighbour, so only the kept pixels that have one need
  // examining by sub-iteration 1 (with the neighbours of the removed ones);
  // the others gain one only by a removal, which queues them. Runs of 8
  // background pixels, or of 8 foreground pixels with foreground above,
  // below and at both ends, are skipped a word at a time.
  const auto& first = kRemovable[0];
  auto examine_first = [&](int32_t index) {
    if (pixels[index] == kBackground) return;
    const uint32_t code = NeighbourCode(pixels + index, stride);
    if ((code & kFourNeighbours) == kFourNeighbours) return;
    const uint32_t remove = first[code];
    removed.Append(index, remove);
    exposed.Append(index, remove ^ 1u);
  };
  constexpr uint64_t kAllForeground = ~uint64_t{0};
  for (int r = 1; r < rows - 1; ++r) {
    const int32_t row_start = r * cols;
    const uint8_t* row = pixels + row_start;
    int c = 1;
    for (; c + 8 < cols; c += 8) {  // pixels c..c+7, and c+8 exists
      const uint64_t word = Load64(row + c);
      if (word == 0) continue;
      if (word == kAllForeground && row[c - 1] != kBackground &&
          row[c + 8] != kBackground &&
          Load64(row - stride + c) == kAllForeground &&
          Load64(row + stride + c) == kAllForeground) {
        continue;
      }
      for (int k = 0; k < 8; ++k) examine_first(row_start + c + k);
    }
    for (; c < cols - 1; ++c) examine_first(row_start + c);
  }
  for (size_t i = 0; i < removed.size; ++i) pixels[removed[i]] = kBackground;

  const std::array<int32_t, 8> neighbour_offsets = {
      -cols - 1, -cols, -cols + 1, -1, 1, cols - 1, cols, cols + 1};
  auto queue = [&](int32_t q) {
    const uint32_t pixel = pixels[q];
    const uint32_t take = (pixel + 1) >> 8;          // pixel == kForeground
    pixels[q] = static_cast<uint8_t>(pixel - take);  // kForeground → kQueued
    work.Append(q, take);
  };
  for (int t = 1;; ++t) {
    // Foreground neighbours of the last removals, each once; then those of
    // the removals before, unless queued already or removed since.
    work.size = 0;
    for (size_t i = 0; i < removed.size; ++i) {
      for (int32_t offset : neighbour_offsets) queue(removed[i] + offset);
    }
    const size_t newly_exposed = work.size;
    for (size_t i = 0; i < exposed.size; ++i) queue(exposed[i]);
    if (work.size == 0) break;

    const auto& removable = kRemovable[t % 2];
    removed_now.size = 0;
    for (size_t i = 0; i < work.size; ++i) {
      const int32_t q = work[i];
      removed_now.Append(q, removable[NeighbourCode(pixels + q, stride)]);
    }
    // Un-queue, then remove. Not in the loop above: a byte store there would
    // stall the next pixel's word loads that overlap it.
    for (size_t i = 0; i < work.size; ++i) pixels[work[i]] = kForeground;
    for (size_t i = 0; i < removed_now.size; ++i) {
      pixels[removed_now[i]] = kBackground;
    }

    std::swap(removed, removed_now);
    std::swap(exposed, work);
    exposed.size = newly_exposed;
  }
  SetBorder(image, kQueued, kForeground);
  return image;
}

}  // namespace gist::topology
