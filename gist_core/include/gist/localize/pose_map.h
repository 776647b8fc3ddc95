// The localizer's pose map (paper §4.3, Algorithm 1's M_text): the free space
// of the occupancy grid discretised into cells × heading bins; for each pose,
// the mapped products its camera would see, as a text, encoded.
//
//   HashedTfIdfEncoder encoder(options.encoder);
//   GIST_ASSIGN_OR_RETURN(PoseMap pm, BuildPoseMap(grid, products, encoder,
//                                                  LocalizerOptions{}));
//   GIST_RETURN_IF_ERROR(WritePoseMap(pm, "MAP/posemap.bin"));
//
// Poses. The lattice starts at the grid's origin: pose cell (col, row)
// covers [origin + col·cell_size_m, +cell_size_m) in x and likewise in y; a
// pose exists for each heading bin h ∈ [0, headings) (heading h·360°/headings,
// counter-clockwise from +x) when the grid cell holding the cell's centre is
// free.
//
// What a pose sees. `rays` rays from the cell centre, evenly spread over the
// field of view including its edges (heading ± fov/2), are walked on the
// grid in steps of half a grid cell up to max_range_m; a ray stops in the
// first cell that is occupied, unknown or off the grid. A product is reached
// by a ray when the ray passes through a grid cell whose centre lies within
// product_radius_m of the product's position (products sit on the shelf
// boundary, where the ray ends). Only products that feed localization count:
// sharp ones (paper §3.3) when sharp_only, with a non-empty label text.
//
// Texts. A product's label is "brand category" (Algorithm 1), normalised
// (semantic::NormaliseLabelText; the brand left out when empty). A pose's
// document is its products' labels deduplicated, sorted alphabetically and
// joined with ", "; a query's document is built the same way from the
// labeller's answers (LabelDocument).
//
// Complexity: poses × rays × max_range_m / (res/2) grid steps, then one
// encoder call per pose, on `threads` workers; the result does not depend on
// the thread count.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/status.h"
#include "gist/localize/text_encoder.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/labeler.h"
#include "gist/semantic/product_map.h"

namespace gist::localize {

struct LocalizerOptions {
  // Pose lattice cell side. Paper: 0.5 m. Metres, range [0.05, 10].
  double cell_size_m = 0.5;
  // Heading bins per cell. Paper: 8 (45°). Range [1, 360].
  int headings = 8;
  // Camera field of view, horizontal. Paper: 60°. Degrees, range (0, 360].
  double fov_deg = 60.0;
  // Rays cast per pose across the field of view. Paper: 20. Range [1, 1000].
  int rays = 20;
  // Ray length. Paper: 6 m. Metres, range (0, 100].
  double max_range_m = 6.0;
  // A ray reaches the products within this distance of a grid cell centre it
  // passes through. Metres, range [0, 5].
  double product_radius_m = 0.3;
  // Only products some observation labelled sharp feed the pose map (paper
  // §3.3: blurry crops are left out of localization).
  bool sharp_only = true;
  // The label fields of a product and of a query answer (Algorithm 1: brand
  // and category). Not both false.
  bool use_brand = true;
  bool use_category = true;
  // Query perception: labeller answers flagged blurry are dropped too.
  bool query_skip_blurry = false;
  // Query perception: detections smaller than this on either side are not
  // labelled. Pixels of the RGB frame, range [1, 1000].
  double query_min_box_side_px = 24.0;
  // Hypotheses returned by a query. Range [1, 1000].
  int k = 5;
  // The offline text encoder's settings.
  HashedTfIdfOptions encoder;
  // Worker threads for the build and the scan; 0 = hardware concurrency.
  // Range [0, 256].
  int threads = 0;

  // InvalidArgument naming the field, e.g. "LocalizerOptions.rays = 0: must
  // be in [1, 1000]".
  Status Validate() const;
};
nlohmann::json ToJson(const LocalizerOptions& o);
// Strict: unknown keys and out-of-range values are errors naming
// "<source>.<field>".
Result<LocalizerOptions> LocalizerOptionsFromJson(const nlohmann::json& j,
                                                  std::string_view source);

// "brand category" of a label as `options` selects its fields, normalised;
// "" when there is nothing (not a product, or both fields empty).
std::string LabelText(const semantic::ProductLabel& label,
                      const LocalizerOptions& options);
// Labels deduplicated, sorted, joined with ", " (empty strings dropped).
std::string LabelDocument(std::vector<std::string> labels);

struct Pose {
  int col = 0, row = 0;  // lattice cell
  int heading_bin = 0;
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();  // cell centre
  double heading_rad = 0;
};

struct PoseMap {
  // Options the map was built with (geometry, labels, encoder).
  LocalizerOptions options;
  std::string encoder_name;   // TextEncoder::name()
  std::string encoder_state;  // TextEncoder::SaveState()
  // Hash of what it was built from (PoseMapSourceHash).
  uint64_t source_hash = 0;
  // The lattice.
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();
  int cols = 0, rows = 0;
  int dim = 0;
  std::vector<Pose> poses;
  // (row·cols + col)·headings + heading_bin → index into poses, −1 none.
  std::vector<int32_t> lattice;
  // Product ids (indices into the product list it was built from) each pose
  // sees, as CSR: poses[i] sees product_ids[product_offsets[i] ..
  // product_offsets[i + 1]), ascending.
  std::vector<uint32_t> product_offsets;
  std::vector<uint32_t> product_ids;
  // Label text per product ("" when it does not feed localization).
  std::vector<std::string> product_labels;
  // poses.size() × dim, row-major: pose i's embedding at i·dim.
  std::vector<float> embeddings;
  double build_seconds = 0;  // not stored

  int size() const { return static_cast<int>(poses.size()); }
  std::span<const float> embedding(int i) const {
    return {embeddings.data() + static_cast<size_t>(i) * dim,
            static_cast<size_t>(dim)};
  }
  std::span<const uint32_t> products_of(int i) const {
    return {product_ids.data() + product_offsets[i],
            product_ids.data() + product_offsets[i + 1]};
  }
  // The document pose i was encoded from.
  std::string Text(int i) const;
  // The pose whose cell holds p_m and whose bin is nearest to heading_rad;
  // −1 when that cell has no pose (not free, off the lattice).
  int PoseAt(const Eigen::Vector2d& p_m, double heading_rad) const;
  // Heading bin nearest to a heading.
  int HeadingBin(double heading_rad) const;
};

// Ids of the products seen from an arbitrary pose (the same rays as a
// lattice pose; used by metrics at true poses). `product_raster` is from
// ProductRaster. Ascending.
struct ProductRaster {
  int width = 0, height = 0;
  std::vector<uint32_t> offsets;  // per grid cell, CSR
  std::vector<uint32_t> ids;
};
ProductRaster BuildProductRaster(const map::OccupancyGrid& grid,
                                 const std::vector<semantic::Product>& products,
                                 const LocalizerOptions& options);
std::vector<uint32_t> VisibleProducts(const map::OccupancyGrid& grid,
                                      const ProductRaster& raster,
                                      const Eigen::Vector2d& p_m,
                                      double heading_rad,
                                      const LocalizerOptions& options);

// Hash of the grid (size, resolution, origin, cells), the products (label
// fields, position, sharp), the options that shape the map (all but k,
// threads and the query fields) and the encoder's name.
uint64_t PoseMapSourceHash(const map::OccupancyGrid& grid,
                           const std::vector<semantic::Product>& products,
                           const LocalizerOptions& options,
                           const TextEncoder& encoder);

// Builds the map; Fit()s `encoder` on the pose documents first (its state is
// then in PoseMap::encoder_state). Errors: invalid options, the encoder's
// dim is not positive, an empty grid. A grid without free cells gives an
// empty map (no poses), not an error.
Result<PoseMap> BuildPoseMap(const map::OccupancyGrid& grid,
                             const std::vector<semantic::Product>& products,
                             TextEncoder& encoder,
                             const LocalizerOptions& options);

// posemap.bin, format 1, little-endian: "GISTPOSE", uint32 format version,
// uint64 source hash, the options as JSON, the encoder's name and state,
// the lattice, poses, CSR, product labels, the float32 embeddings, and a
// trailing FNV-1a 64 checksum of every byte before it. Written atomically.
inline constexpr uint32_t kPoseMapFormatVersion = 1;
Status WritePoseMap(const PoseMap& map, const std::filesystem::path& path);
// Errors (ParseError, naming the file): wrong magic, truncated, checksum
// mismatch, inconsistent sizes. A file of another format version is
// kFailedPrecondition ("format 2, expected 1").
Result<PoseMap> ReadPoseMap(const std::filesystem::path& path);

// The bundle's cache: reads `path` when it exists, is of this format and its
// source hash and encoder name match the current inputs, and loads the
// encoder's state from it; otherwise builds the map and writes it to
// `path`. A file that exists but cannot be read (corrupt, truncated) is an
// error naming it — never silently replaced: delete it (or pass `rebuild`)
// to rebuild. `*rebuilt` (may be null) tells which happened.
Result<PoseMap> LoadOrBuildPoseMap(
    const std::filesystem::path& path,
    const map::OccupancyGrid& grid,
    const std::vector<semantic::Product>& products,
    TextEncoder& encoder,
    const LocalizerOptions& options,
    bool rebuild,
    bool* rebuilt);

}  // namespace gist::localize
