// Simulated semantic sensors for rendered captures: a product detector
// standing in for the paper's YOLOv9 passes (§3.2) and a labeller standing in
// for the VLM (§3.3). Both read the capture's ground-truth sidecar
// (ground_truth/) only to decide what the sensor would report; what they
// return is what a real back end returns (boxes with confidences; free-text
// labels, never catalogue ids).
//
//   GIST_ASSIGN_OR_RETURN(auto detector,
//                         MakeSimulatedDetector(capture_dir, {}, seed));
//   GIST_ASSIGN_OR_RETURN(auto boxes, detector->Detect(i, bgr));
//   GIST_ASSIGN_OR_RETURN(auto labeler,
//                         MakeSimulatedLabeler(capture_dir, {}, seed));
//   GIST_ASSIGN_OR_RETURN(auto labels, labeler->Label(request));
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "gist/common/status.h"
#include "gist/semantic/detector.h"
#include "gist/semantic/labeler.h"

namespace gist::generators {

// The detector's sensor model. For every product placement visible in the
// frame's instance image (ground_truth/instances/NNNNNN.png):
//
//   box: the bounding box of the placement's visible mask — one box per
//     placement run (all facings of one SKU on one shelf level together, as
//     SKU-110K-style detectors often merge identical adjacent facings), even
//     when an occluder splits the mask. Each edge gets Gaussian jitter of sd
//     box_jitter × the box's width (x edges) or height (y edges); the box is
//     then clipped to the frame.
//   strength p = pass.max_strength · S · O · T · B, each factor a logistic:
//     S = σ((visible_px − pass.size_midpoint_px) / pass.size_scale_px)
//     O = σ((visible_fraction − occlusion_midpoint) / occlusion_scale), with
//         visible_fraction = visible mask pixels / the in-frame projected area
//         of the placement's front rectangle (run width × SKU height, centred
//         on Placement::position_m, true pose from poses.csv), capped at 1
//     T = σ((in_frame_fraction − truncation_midpoint) / truncation_scale),
//         in_frame_fraction = in-frame / total projected front area (1 when
//         the front is not in front of the camera)
//     B = σ((ln(sharpness) − ln(blur_midpoint)) / blur_log_scale), sharpness
//         = variance of the 3×3 Laplacian of the grey `bgr` inside the box.
//   score = σ(logit(p) + N(0, confidence_noise_logit²)); the detection is
//     returned iff score ≥ confidence_threshold, with confidence = score. So
//     recall at threshold t is Φ((logit(p) − logit(t)) / confidence_noise).
//
// Loose produce (SKU packaging loose, or any placement on a produce table or
// bin) is invisible to the shelf pass and seen only by the produce pass
// (DetectionPass::kProduce, the paper's COCO model), with its own `produce`
// parameters. Each pass also reports a Poisson(false_positives_per_frame)
// number of false positives, anchored at a random pixel of a non-product
// region (clutter weighted by clutter_false_positive_weight, fixtures, walls,
// floor; weight ∝ visible pixels), square-ish boxes with sides log-uniform in
// [false_positive_min_side_px, false_positive_max_side_px] and scores
// σ(logit(false_positive_confidence) + noise), thresholded likewise.
//
// Randomness is drawn from (seed, frame, instance) streams only: the result
// of Detect(i, bgr) does not depend on call order or thread.
struct SimulatedDetectorOptions {
  struct Pass {
    // Strength of an ideal (large, unoccluded, sharp, whole) instance.
    // Range [0, 1].
    double max_strength = 0.97;
    // Visible mask pixels (of 960×720) at which the size factor is 0.5.
    // Range [0, 1e6].
    double size_midpoint_px = 500;
    // Width of the size logistic, pixels. Range (0, 1e6].
    double size_scale_px = 150;
    // Mean number of false positives per frame before thresholding.
    // Range [0, 100].
    double false_positives_per_frame = 0.6;
  };
  // Shelf pass (YOLOv9 on SKU-110K).
  Pass shelf;
  // Produce pass (YOLOv9-COCO, loose produce only): weaker on small piles,
  // rarely fires on background.
  Pass produce{0.9, 1500, 400, 0.05};

  // Visible fraction of the front face at which the occlusion factor is 0.5.
  // Range [0, 1].
  double occlusion_midpoint = 0.3;
  // Range (0, 1].
  double occlusion_scale = 0.08;
  // In-frame fraction of the projected front face at which the truncation
  // factor is 0.5. Range [0, 1].
  double truncation_midpoint = 0.45;
  // Range (0, 1].
  double truncation_scale = 0.1;
  // Laplacian variance (grey levels²) in the box at which the blur factor is
  // 0.5. Range (0, 1e6].
  double blur_midpoint = 20;
  // Width of the blur logistic in ln(variance). Range (0, 10].
  double blur_log_scale = 0.5;

  // Edge jitter, sd as a fraction of the box side. Range [0, 0.5].
  double box_jitter = 0.04;
  // Sd of the Gaussian added to logit(p). Range [0, 5].
  double confidence_noise_logit = 0.6;
  // Paper: 0.25. Range [0, 1].
  double confidence_threshold = 0.25;

  // Mean score of false positives (before noise). Range (0, 1).
  double false_positive_confidence = 0.2;
  // Range [1, 2000], min <= max.
  double false_positive_min_side_px = 24;
  double false_positive_max_side_px = 160;
  // Weight of a clutter pixel relative to a fixture/structure pixel when
  // anchoring false positives (carts, promo displays look like products).
  // Range [0, 1000].
  double clutter_false_positive_weight = 8;

  // InvalidArgument naming the field, e.g.
  // "SimulatedDetectorOptions::box_jitter = 2: must be in [0, 0.5]".
  Status Validate() const;
};
nlohmann::json ToJson(const SimulatedDetectorOptions& o);
// Strict: unknown keys are errors naming `source` and the key; validates.
Result<SimulatedDetectorOptions> SimulatedDetectorOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

// Reads capture_dir/ground_truth/{instances.json, scene.json, catalogue.json,
// poses.csv} and capture_dir/camera_matrix.csv now (errors name the file);
// instance images are read per Detect call (errors name the image). Detect
// requires `bgr` CV_8UC3 of the instance image's size. name() = "simulated".
Result<std::unique_ptr<semantic::Detector>> MakeSimulatedDetector(
    const std::filesystem::path& capture_dir,
    const SimulatedDetectorOptions& options,
    uint64_t seed);

// The labeller's confusion model. For every cell, the ground-truth instance
// is the product placement covering most pixels of the crop's detection box
// in the instance image of crop->frame; with fewer than
// min_product_fraction of the box's pixels it is a background cell.
//
//   background: is_product = false with probability background_rejection,
//     else a product drawn uniformly from the catalogue (hallucination).
//   product: answered correctly with probability `accuracy` (p); otherwise,
//     with probability look_alike_probability (q), a look-alike of another
//     name — same look_alike_family, else same category and packaging, else
//     same packaging and nearest base colour; otherwise (or when there is
//     none) a partial answer: with probability brand_only_probability the
//     brand only (name = brand + a generic word of the category, or empty),
//     else the category only (name and brand empty).
//   blurry: crop->sharpness < blur_threshold, flipped with probability
//     blur_flip_probability.
//
// Answers are free text: the category from a vocabulary of spellings per
// catalogue category (synonyms, plurals, "&"/"and", case), the brand
// sometimes in capitals, the name sometimes with the size or a packaging
// word, packaging as a word ("bag", "packet", "jar", ...). Randomness is
// drawn from (seed, frame, detection box) per cell: independent of call order.
struct SimulatedLabelerOptions {
  // p: probability of the correct product. Range [0, 1].
  double accuracy = 0.9;
  // q: probability that a wrong answer is a look-alike. Range [0, 1].
  double look_alike_probability = 0.6;
  // Of the partial answers, the share that names the brand. Range [0, 1].
  double brand_only_probability = 0.5;
  // Probability that a background cell is answered "no product". [0, 1].
  double background_rejection = 0.9;
  // Minimum share of the box covered by one product to be a product cell.
  // Range (0, 1].
  double min_product_fraction = 0.15;
  // Crop sharpness (Laplacian variance) below which the crop is blurry.
  // Range [0, 1e6].
  double blur_threshold = 60;
  // Range [0, 1].
  double blur_flip_probability = 0.05;
  // Probability that the name carries the size ("... 2 lb"). Range [0, 1].
  double name_size_probability = 0.25;
  // Probability that the name carries a packaging word. Range [0, 1].
  double name_packaging_probability = 0.1;
  // Probability of spelling the brand in capitals. Range [0, 1].
  double brand_upper_case_probability = 0.15;

  // InvalidArgument naming the field.
  Status Validate() const;
};
nlohmann::json ToJson(const SimulatedLabelerOptions& o);
Result<SimulatedLabelerOptions> SimulatedLabelerOptionsFromJson(
    const nlohmann::json& j, std::string_view source);

// Reads capture_dir/ground_truth/{instances.json, scene.json, catalogue.json}
// now (errors name the file); instance images per Label call. Label requires
// every cell non-null (and as many cells as mosaic->crops when the mosaic is
// given). name() = "simulated".
Result<std::unique_ptr<semantic::Labeler>> MakeSimulatedLabeler(
    const std::filesystem::path& capture_dir,
    const SimulatedLabelerOptions& options,
    uint64_t seed);

}  // namespace gist::generators
