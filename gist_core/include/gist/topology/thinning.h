// Zhang–Suen thinning of a binary mask: the skeleton from which the
// navigation graph is built (paper §3.4; the mask is the free space of the
// 0.05 m/px occupancy grid).
//
//   cv::Mat free_mask = ...;  // CV_8UC1, 255 on free cells, 0 elsewhere
//   GIST_ASSIGN_OR_RETURN(cv::Mat skeleton,
//                         topology::ThinZhangSuen(free_mask));
//   // skeleton: 255 on the 1-pixel-wide skeleton, 0 elsewhere
//
// The result is pixel-identical to OpenCV's
// cv::ximgproc::thinning(binary, out, cv::ximgproc::THINNING_ZHANGSUEN)
// (opencv_contrib 4.6) for every CV_8UC1 input; the tests compare the two on
// generated stores, mazes, lines and noise. What that means in detail:
//
// - Foreground is a pixel value >= 128 (OpenCV divides the input by 255 with
//   rounding), background is < 128. For a 0/255 mask that is "nonzero".
// - Each iteration is two sub-iterations (Zhang & Suen 1984): the first
//   removes south-east boundary and north-west corner pixels, the second
//   north-west boundary and south-east corner pixels. Each decides every pixel
//   on the state before it and then removes the marked pixels together.
// - Pixels of the first and last row and column are never removed, but they
//   are read as neighbours: foreground touching the image border stays, and
//   an image less than 3 pixels high or wide is returned thresholded as is.
// - It stops after the first iteration that removes nothing; the result is a
//   fixed point of both sub-iterations, so thinning it again changes nothing.
//
// Complexity: one pass over the image, then work proportional to the removed
// pixels: a sub-iteration re-examines only the neighbours of the pixels
// removed by the two before it. Memory: the output image and four lists of
// 4-byte pixel indices, reserved at the image's size and filled at most to
// the foreground's. Single-threaded and deterministic. On 2 shared cores,
// 20–35× faster than OpenCV 4.6's thinning on the paper-grocery free-space
// mask and 40–60× on the warehouse one
// (benchmarks/gist_core/thinning_benchmark.cc).
#pragma once

#include <opencv2/core.hpp>

#include "gist/common/status.h"

namespace gist::topology {

// The Zhang–Suen skeleton of `binary`: CV_8UC1 of the same size, 255 on the
// skeleton and 0 elsewhere; a new matrix (the input is not modified and may be
// a non-continuous ROI).
//
// InvalidArgument if `binary` is empty, is not CV_8UC1 (the message names the
// type), or has more than 2^31 - 1 pixels.
Result<cv::Mat> ThinZhangSuen(const cv::Mat& binary);

}  // namespace gist::topology
