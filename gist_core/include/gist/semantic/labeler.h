// Labelling (paper §3.3): one call per mosaic returns, per cell, the
// product's name, brand, packaging type and category and whether the crop is
// blurry, as a VLM answers: free text, spelled as the model likes.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/semantic/crops.h"
#include "gist/semantic/mosaic.h"

namespace gist::semantic {

struct ProductLabel {
  // false: the labeller saw no product in the cell (a false detection,
  // background); the other fields are then empty.
  bool is_product = true;
  std::string name;       // "Laxmi Chana Dal"
  std::string brand;      // "Laxmi"; "" when unreadable or loose produce
  std::string packaging;  // "bag", "box", "jar", ...
  std::string category;   // "Lentils & Pulses", "dal", ...
  bool blurry = false;
};

// What a labeller is given: the mosaic image, and per cell the crop it holds
// (frame, box; a real VLM looks only at the image).
struct LabelRequest {
  const Mosaic* mosaic = nullptr;
  std::vector<const Crop*> cells;  // parallel to mosaic->crops
};

class Labeler {
 public:
  virtual ~Labeler() = default;
  virtual std::string name() const = 0;  // "simulated", "http:<model>"
  // One label per cell, in cell order. Not required to be thread-safe.
  virtual Result<std::vector<ProductLabel>> Label(
      const LabelRequest& request) = 0;
  // Calls made so far (the paper's 39 mosaics = 39 calls).
  virtual int calls() const = 0;
};

}  // namespace gist::semantic
