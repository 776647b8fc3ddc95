// The simulator's stand-in for NavComposer's vision model (paper §5.1): a
// FrameDescriber that renders each key frame of the action trace from the
// ground-truth store (OSMesa, instance ids) and names what a VLM looking at
// it would name — the instances covering the most of the image, weighted by
// how eye-catching they are (transient clutter and coloured wall sections
// above products, products above plain shelving). It reads ground truth only
// to decide what the frame shows; the composer (gist/instructions/
// navcomposer.h) never sees it.
//
//   GIST_ASSIGN_OR_RETURN(auto vlm,
//                         SimulatedFrameDescriber::Create(scene, catalogue,
//                         {}));
//   GIST_ASSIGN_OR_RETURN(auto seen, vlm->Describe(frames, "Swad Blackeye
//   Peas"));
//
// Phrases: clutter as "shopping cart", "red crates", "yellow wall", "orange
// promotional display" (nearest colour name of its RGB); a product run as
// "bags of Swad beans" (packaging, brand, category); fixtures as "shelving
// unit", "end-cap display", "cooler", ... Deterministic: one renderer, fixed
// poses, ties by instance id.
#pragma once

#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"
#include "gist/generators/renderer.h"
#include "gist/generators/scene_mesh.h"
#include "gist/instructions/navcomposer.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"

namespace gist::generators {

struct SimulatedDescriberOptions {
  // Rendered frame size (a VLM sees a downscaled frame anyway) and camera.
  int width = 320;
  int height = 240;
  double horizontal_fov_deg = 60.0;
  double camera_height_m = 1.4;  // a phone held at chest height
  // Instances covering less of the image than this are not named.
  double min_area_fraction = 0.005;
  // Salience weights by kind (area × weight × (1 − 0.5 |image x|)).
  // [assumption], not measured: no source gives how often a VLM captioning a
  // store frame names clutter, walls, products or shelving. The order
  // (clutter > coloured wall > products > plain fixtures) follows the visual
  // salience literature the research note cites (Raubal & Winter 2002;
  // Sorrows & Hirtle 1999: colour contrast and unusual objects are the most
  // visually salient) and the brief's observation that NavComposer names
  // "shopping cart / red crates / yellow wall"; the magnitudes are ours.
  // They decide how often the NavComposer baseline names transient and
  // coloured things, so its scores depend on them: treat its Landmark
  // Utility and Universal Design as conditional on these values.
  double clutter_weight = 4.0;
  double wall_section_weight = 3.0;
  double product_weight = 1.5;
  double fixture_weight = 0.5;
  // Objects listed per frame. Range [1, 10].
  int max_objects = 4;

  Status Validate() const;  // names "simulated_navcomposer.<field>"
};
nlohmann::json ToJson(const SimulatedDescriberOptions& o);
Result<SimulatedDescriberOptions> SimulatedDescriberOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

class SimulatedFrameDescriber : public instructions::FrameDescriber {
 public:
  // Builds the scene mesh and an OSMesa context (the scene and catalogue
  // must outlive the describer).
  static Result<std::unique_ptr<SimulatedFrameDescriber>> Create(
      const scenes::Scene& scene,
      const scenes::Catalogue& catalogue,
      const SimulatedDescriberOptions& options);

  std::string name() const override { return "simulated-vlm"; }
  Result<std::vector<std::vector<instructions::SeenObject>>> Describe(
      const std::vector<instructions::ActionFrame>& frames,
      const std::string& target) const override;

  // The instance-id image of one frame (CV_32SC1), for tests and figures.
  Result<cv::Mat> RenderInstances(const instructions::ActionFrame& frame) const;

  // The phrase for an instance id ("" for floor, walls, ceiling, nothing).
  std::string PhraseOf(uint32_t instance) const;

 private:
  SimulatedFrameDescriber(const scenes::Scene& scene,
                          const scenes::Catalogue& catalogue,
                          SimulatedDescriberOptions options)
      : scene_(scene), catalogue_(catalogue), options_(options) {}

  const scenes::Scene& scene_;
  const scenes::Catalogue& catalogue_;
  SimulatedDescriberOptions options_;
  SceneMesh mesh_;
  mutable std::mutex mutex_;  // the colour renderer is single-threaded
  std::unique_ptr<ColorRenderer> renderer_;
};

// The nearest of a dozen colour names ("red", "yellow", ...).
std::string ColourName(const scenes::Rgb& rgb);

}  // namespace gist::generators
