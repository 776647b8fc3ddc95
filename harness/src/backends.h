// The perception back ends a harness command runs on a capture: the
// simulated detector and labeller when the capture has ground truth (a
// rendered capture), a YOLO ONNX detector when asked, none otherwise. Shared
// by `gist localize` (and the localization scoring); `gist map` keeps its
// own MakeBackends (which also builds the embedder and ontology) for now.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "gist/common/status.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/labeler.h"

namespace gist::harness {

struct SensorBackends {
  std::unique_ptr<semantic::Detector> detector;  // null: none
  std::unique_ptr<semantic::Labeler> labeler;    // null: none
};

// `detector`: auto (simulated when the capture has ground_truth/, else
// none), simulated, none or onnx:FILE. `labeler`: auto, simulated or none.
// `sensors`: {"simulated_detector": {...}, "simulated_labeler": {...}}
// (absent keys: defaults). Errors name the flag or the capture.
Result<SensorBackends> MakeSensorBackends(
    const std::filesystem::path& capture_dir,
    const std::string& detector,
    const std::string& labeler,
    const nlohmann::json& sensors,
    uint64_t seed);

// True when the capture has the simulator's ground truth.
bool HasGroundTruth(const std::filesystem::path& capture_dir);

}  // namespace gist::harness
