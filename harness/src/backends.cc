#include "backends.h"

#include "gist/generators/simulated_sensors.h"

namespace gist::harness {

namespace fs = std::filesystem;

bool HasGroundTruth(const fs::path& capture_dir) {
  return fs::exists(capture_dir / "ground_truth" / "instances.json");
}

Result<SensorBackends> MakeSensorBackends(const fs::path& capture_dir,
                                          const std::string& detector,
                                          const std::string& labeler,
                                          const nlohmann::json& sensors,
                                          uint64_t seed) {
  const bool simulated = HasGroundTruth(capture_dir);
  auto section = [&](const char* key) {
    return sensors.is_object() && sensors.contains(key)
               ? sensors[key]
               : nlohmann::json::object();
  };
  SensorBackends b;
  const std::string d =
      detector == "auto" ? (simulated ? "simulated" : "none") : detector;
  if (d == "simulated") {
    if (!simulated) {
      return FailedPrecondition(
          capture_dir.string() +
          ": --detector simulated needs the capture's ground_truth/ (a "
          "capture rendered by gist render)");
    }
    GIST_ASSIGN_OR_RETURN(
        auto o,
        generators::SimulatedDetectorOptionsFromJson(
            section("simulated_detector"), "simulated_detector"));
    GIST_ASSIGN_OR_RETURN(
        b.detector, generators::MakeSimulatedDetector(capture_dir, o, seed));
  } else if (d.starts_with("onnx:")) {
    semantic::OnnxDetectorOptions o;
    o.model = d.substr(5);
    GIST_ASSIGN_OR_RETURN(b.detector, semantic::MakeOnnxDetector(o));
  } else if (d != "none") {
    return InvalidArgument("--detector " + detector +
                           ": must be auto, simulated, none or onnx:FILE");
  }
  const std::string l =
      labeler == "auto" ? (simulated ? "simulated" : "none") : labeler;
  if (l == "simulated") {
    if (!simulated) {
      return FailedPrecondition(
          capture_dir.string() +
          ": --labeler simulated needs the capture's ground_truth/");
    }
    GIST_ASSIGN_OR_RETURN(
        auto o,
        generators::SimulatedLabelerOptionsFromJson(
            section("simulated_labeler"), "simulated_labeler"));
    GIST_ASSIGN_OR_RETURN(
        b.labeler, generators::MakeSimulatedLabeler(capture_dir, o, seed));
  } else if (l != "none") {
    return InvalidArgument("--labeler " + labeler +
                           ": must be auto, simulated or none");
  }
  return b;
}

}  // namespace gist::harness
