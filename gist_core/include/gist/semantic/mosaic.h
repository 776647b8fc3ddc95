// Mosaics (paper §3.3): the selected crops are tiled into grid × grid images
// (5 × 5) so that one labeller call labels 25 products.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/crops.h"

namespace gist::semantic {

struct MosaicOptions {
  int grid = 5;       // cells per side (paper: 5), range [1, 10]
  int cell_px = 192;  // cell side in pixels, range [32, 1024]
  int border_px = 4;  // white gutter between cells, range [0, 64]
  Status Validate() const;
};
nlohmann::json ToJson(const MosaicOptions& o);
Result<MosaicOptions> MosaicOptionsFromJson(const nlohmann::json& j,
                                            std::string_view source);

struct Mosaic {
  int index = 0;
  // CV_8UC3, grid·cell_px + (grid+1)·border_px on a side; each crop scaled to
  // fit its cell keeping its aspect ratio, centred on white.
  cv::Mat image;
  std::vector<int> crops;  // indices into the crop list, row-major cells
  // Where each cell sits in `image` (pixels), parallel to `crops`.
  std::vector<cv::Rect> cells;
};

// Tiles crops in order; the last mosaic may be partly empty (its `crops` and
// `cells` list the filled cells only). A crop with an empty image leaves its
// cell white. Errors: invalid options.
Result<std::vector<Mosaic>> BuildMosaics(const std::vector<Crop>& crops,
                                         const MosaicOptions& options);

}  // namespace gist::semantic
