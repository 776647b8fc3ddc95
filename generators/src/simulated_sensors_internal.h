// Shared by the simulated detector and labeller: the capture's ground-truth
// sidecar as the sensors need it, and the labeller's vocabulary.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/random.h"
#include "gist/common/status.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators::internal {

enum class InstanceKind {
  kNone,
  kProduct,
  kFixture,
  kClutter,
  kFloor,
  kWall,
  kCeiling
};

struct InstanceInfo {
  InstanceKind kind = InstanceKind::kNone;
  int placement = -1;                // products: index into scene.placements
  const scenes::Sku* sku = nullptr;  // products
  bool loose_produce = false;        // products seen by the produce pass
};

struct SensorGroundTruth {
  std::filesystem::path capture_dir;
  std::filesystem::path image_folder;  // ground_truth/instances
  scenes::Scene scene;
  scenes::Catalogue catalogue;
  std::vector<InstanceInfo> instances;  // by compact index
};

// Reads ground_truth/{instances.json, scene.json, catalogue.json}; errors
// name the file. Heap-allocated: InstanceInfo points into the catalogue.
Result<std::unique_ptr<SensorGroundTruth>> LoadSensorGroundTruth(
    const std::filesystem::path& capture_dir);

// ground_truth/instances/NNNNNN.png as CV_16UC1; every index must be in the
// table. Errors name the image.
Result<cv::Mat> LoadInstanceImage(const SensorGroundTruth& truth, int frame);

// Variance of the 3×3 Laplacian of the grey image (CV_64F); 0 when empty.
double LaplacianVarianceOf(const cv::Mat& bgr);

// Vocabulary (label_vocabulary.cc), keyed on catalogue category ids; an
// unknown id falls back to its words ("frozen_snacks" → "Frozen snacks").
// A category as a VLM might spell it: a synonym, then random case, plural and
// "&"/"and" changes.
std::string SpellCategory(std::string_view category_id, Rng& rng);
// A generic word for the category's products ("Dal", "Masala", "Chips").
std::string GenericProductWord(std::string_view category_id, Rng& rng);
// Packaging as a word ("bag", "packet", "pouch", "jar", ...).
std::string SpellPackaging(scenes::Packaging packaging, Rng& rng);
// Every spelling SpellCategory draws from before the case/plural changes.
std::vector<std::string> CategorySpellings(std::string_view category_id);

}  // namespace gist::generators::internal
