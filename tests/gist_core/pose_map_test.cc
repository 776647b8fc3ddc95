#include "gist/localize/pose_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "gist/localize/text_encoder.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/product_map.h"

namespace gist::localize {
namespace {

// Hand-made maps: a walled room whose walls carry products with distinct
// brands (the same helpers as the other localize test file).

// A width × height room (metres, 0.05 m cells): one-cell occupied walls
// around free space.
inline map::OccupancyGrid Room(double width_m, double height_m) {
  const double res = 0.05;
  const int w = static_cast<int>(width_m / res + 0.5);
  const int h = static_cast<int>(height_m / res + 0.5);
  map::OccupancyGrid g(w, h, res, Eigen::Vector2d::Zero(), map::Cell::kFree);
  for (int c = 0; c < w; ++c) {
    g.set(c, 0, map::Cell::kOccupied);
    g.set(c, h - 1, map::Cell::kOccupied);
  }
  for (int r = 0; r < h; ++r) {
    g.set(0, r, map::Cell::kOccupied);
    g.set(w - 1, r, map::Cell::kOccupied);
  }
  return g;
}

inline semantic::Product MakeProduct(int id,
                                     const std::string& brand,
                                     const std::string& category,
                                     Eigen::Vector2d p_m,
                                     bool sharp = true) {
  semantic::Product p;
  p.id = id;
  p.label.name = brand + " " + category;
  p.label.brand = brand;
  p.label.category = category;
  p.position_m = p_m;
  p.sharp = sharp;
  return p;
}

// A 12 × 3 m corridor whose north wall (y ≈ 2.95) carries one product per
// metre, brand "brandN" (N = 0..11, distinct words) of category "cat N".
inline std::vector<semantic::Product> CorridorProducts() {
  static const char* kBrands[] = {"alpha",
                                  "bravo",
                                  "charlie",
                                  "delta",
                                  "echo",
                                  "foxtrot",
                                  "golf",
                                  "hotel",
                                  "india",
                                  "juliet",
                                  "kilo",
                                  "lima"};
  static const char* kCats[] = {"rice",
                                "flour",
                                "salt",
                                "sugar",
                                "tea",
                                "coffee",
                                "lentils",
                                "spices",
                                "oil",
                                "ghee",
                                "snacks",
                                "pickles"};
  std::vector<semantic::Product> out;
  for (int i = 0; i < 12; ++i) {
    out.push_back(MakeProduct(i, kBrands[i], kCats[i], {i + 0.5, 2.95}));
  }
  return out;
}

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path d =
      fs::temp_directory_path() /
      ("gist_pose_map_test_" + name + "_" +
       std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(LocalizerOptions, DefaultsAreThePapersAndValidate) {
  LocalizerOptions o;
  EXPECT_TRUE(o.Validate());
  EXPECT_EQ(o.cell_size_m, 0.5);
  EXPECT_EQ(o.headings, 8);
  EXPECT_EQ(o.fov_deg, 60.0);
  EXPECT_EQ(o.rays, 20);
  EXPECT_EQ(o.max_range_m, 6.0);
  EXPECT_EQ(o.encoder.dim, 768);
}

TEST(LocalizerOptions, JsonRoundTrip) {
  LocalizerOptions o;
  o.rays = 31;
  o.encoder.min_ngram = 2;
  auto back = LocalizerOptionsFromJson(ToJson(o), "localizer");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
}

TEST(LocalizerOptions, UnknownKeysAndBadValuesAreNamed) {
  auto unknown = LocalizerOptionsFromJson({{"rayz", 3}}, "localizer");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("localizer.rayz"), std::string::npos);
  auto bad = LocalizerOptionsFromJson({{"rays", 0}}, "localizer");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("localizer.rays = 0"), std::string::npos);
  auto enc = LocalizerOptionsFromJson({{"encoder", {{"dim", 2}}}}, "localizer");
  ASSERT_FALSE(enc);
  EXPECT_NE(enc.error().message.find("localizer.encoder.dim"),
            std::string::npos);
}

TEST(LabelDocument, SortsDeduplicatesAndDropsEmpty) {
  EXPECT_EQ(LabelDocument({"tata salt", "", "amul butter", "tata salt"}),
            "amul butter, tata salt");
  semantic::ProductLabel l;
  l.brand = "TATA";
  l.category = "Salt & Sugar";
  EXPECT_EQ(LabelText(l, LocalizerOptions{}), "tata salt sugar");
  l.is_product = false;
  EXPECT_EQ(LabelText(l, LocalizerOptions{}), "");
}

// A 4 × 4 m room with one product on the east wall and one on the west.
TEST(PoseMap, PosesOnFreeCellsSeeWhatTheyFace) {
  const map::OccupancyGrid grid = Room(4, 4);
  const std::vector<semantic::Product> products = {
      MakeProduct(0, "east", "rice", {3.95, 2.0}),
      MakeProduct(1, "west", "salt", {0.05, 2.0})};
  HashedTfIdfEncoder enc;
  auto pm = BuildPoseMap(grid, products, enc, LocalizerOptions{});
  ASSERT_TRUE(pm) << pm.error().message;
  // 8 × 8 lattice cells, all of whose centres are free.
  EXPECT_EQ(pm->cols, 8);
  EXPECT_EQ(pm->rows, 8);
  EXPECT_EQ(pm->size(), 64 * 8);
  const int east = pm->PoseAt({1.75, 2.25}, 0.0);
  const int west = pm->PoseAt({1.75, 2.25}, std::numbers::pi);
  const int north = pm->PoseAt({1.75, 2.25}, std::numbers::pi / 2);
  ASSERT_GE(east, 0);
  ASSERT_GE(west, 0);
  EXPECT_EQ(pm->Text(east), "east rice");
  EXPECT_EQ(pm->Text(west), "west salt");
  EXPECT_EQ(pm->Text(north), "");
  // Embeddings are unit vectors, or zero for a pose that sees nothing.
  double n_east = 0, n_north = 0;
  for (float v : pm->embedding(east)) n_east += v * v;
  for (float v : pm->embedding(north)) n_north += v * v;
  EXPECT_NEAR(n_east, 1.0, 1e-5);
  EXPECT_EQ(n_north, 0.0);
}

TEST(PoseMap, RangeOcclusionAndSharpness) {
  // 10 m wide: a pose 1 m from the west wall facing east does not reach the
  // east wall (8.9 m away, beyond 6 m).
  map::OccupancyGrid grid = Room(10, 4);
  std::vector<semantic::Product> products = {
      MakeProduct(0, "far", "rice", {9.95, 2.0}),
      MakeProduct(1, "blurry", "salt", {0.05, 2.0}, /*sharp=*/false)};
  HashedTfIdfEncoder enc;
  auto pm = BuildPoseMap(grid, products, enc, LocalizerOptions{});
  ASSERT_TRUE(pm);
  EXPECT_EQ(pm->Text(pm->PoseAt({1.25, 2.25}, 0.0)), "");
  EXPECT_EQ(pm->Text(pm->PoseAt({8.25, 2.25}, 0.0)), "far rice");
  // The blurry product never feeds localization (sharp_only) ...
  EXPECT_EQ(pm->Text(pm->PoseAt({1.25, 2.25}, std::numbers::pi)), "");
  // ... unless asked.
  LocalizerOptions all;
  all.sharp_only = false;
  auto pm2 = BuildPoseMap(grid, products, enc, all);
  ASSERT_TRUE(pm2);
  EXPECT_EQ(pm2->Text(pm2->PoseAt({1.25, 2.25}, std::numbers::pi)),
            "blurry salt");
  // A wall between the pose and the product blocks it.
  for (int r = 0; r < grid.height(); ++r)
    for (int c = 100; c < 110; ++c) grid.set(c, r, map::Cell::kOccupied);
  auto pm3 = BuildPoseMap(grid, products, enc, LocalizerOptions{});
  ASSERT_TRUE(pm3);
  EXPECT_EQ(pm3->Text(pm3->PoseAt({8.25, 2.25}, 0.0)), "far rice");
  EXPECT_EQ(pm3->PoseAt({5.0, 2.25}, 0.0), -1);  // the wall's cell: no pose
  EXPECT_EQ(pm3->Text(pm3->PoseAt({4.25, 2.25}, 0.0)), "");
}

TEST(PoseMap, BuildIsThreadCountIndependent) {
  const map::OccupancyGrid grid = Room(12, 3);
  LocalizerOptions one, two;
  one.threads = 1;
  two.threads = 2;
  HashedTfIdfEncoder e1, e2;
  auto a = BuildPoseMap(grid, CorridorProducts(), e1, one);
  auto b = BuildPoseMap(grid, CorridorProducts(), e2, two);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->embeddings, b->embeddings);
  EXPECT_EQ(a->product_ids, b->product_ids);
  EXPECT_EQ(a->source_hash, b->source_hash);
}

TEST(PoseMapFile, RoundTripIsExact) {
  const fs::path dir = TempDir("roundtrip");
  const map::OccupancyGrid grid = Room(12, 3);
  HashedTfIdfEncoder enc;
  auto pm = BuildPoseMap(grid, CorridorProducts(), enc, LocalizerOptions{});
  ASSERT_TRUE(pm);
  ASSERT_TRUE(WritePoseMap(*pm, dir / "posemap.bin"));
  auto back = ReadPoseMap(dir / "posemap.bin");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->source_hash, pm->source_hash);
  EXPECT_EQ(back->encoder_name, pm->encoder_name);
  EXPECT_EQ(back->encoder_state, pm->encoder_state);
  EXPECT_EQ(back->embeddings, pm->embeddings);
  EXPECT_EQ(back->product_ids, pm->product_ids);
  EXPECT_EQ(back->product_offsets, pm->product_offsets);
  EXPECT_EQ(back->product_labels, pm->product_labels);
  EXPECT_EQ(back->lattice, pm->lattice);
  ASSERT_EQ(back->size(), pm->size());
  for (int i = 0; i < pm->size(); ++i) {
    EXPECT_EQ(back->poses[i].p_m, pm->poses[i].p_m);
    EXPECT_EQ(back->poses[i].heading_rad, pm->poses[i].heading_rad);
  }
  fs::remove_all(dir);
}

TEST(PoseMapFile, CorruptAndTruncatedFilesAreErrorsNamingTheFile) {
  const fs::path dir = TempDir("corrupt");
  const map::OccupancyGrid grid = Room(6, 3);
  HashedTfIdfEncoder enc;
  auto pm = BuildPoseMap(grid, CorridorProducts(), enc, LocalizerOptions{});
  ASSERT_TRUE(pm);
  const fs::path path = dir / "posemap.bin";
  ASSERT_TRUE(WritePoseMap(*pm, path));
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write = [&](const std::string& b) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << b;
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x5a;
  write(flipped);
  auto r1 = ReadPoseMap(path);
  ASSERT_FALSE(r1);
  EXPECT_EQ(r1.error().code, ErrorCode::kParse);
  EXPECT_NE(r1.error().message.find(path.string()), std::string::npos);
  EXPECT_NE(r1.error().message.find("checksum"), std::string::npos);

  write(bytes.substr(0, bytes.size() / 3));
  auto r2 = ReadPoseMap(path);
  ASSERT_FALSE(r2);
  EXPECT_NE(r2.error().message.find(path.string()), std::string::npos);

  write("not a pose map at all");
  auto r3 = ReadPoseMap(path);
  ASSERT_FALSE(r3);
  EXPECT_NE(r3.error().message.find("GISTPOSE"), std::string::npos);

  // The cache does not silently replace a corrupt file.
  write(flipped);
  HashedTfIdfEncoder enc2;
  bool rebuilt = false;
  auto cached = LoadOrBuildPoseMap(path,
                                   grid,
                                   CorridorProducts(),
                                   enc2,
                                   LocalizerOptions{},
                                   /*rebuild=*/false,
                                   &rebuilt);
  ASSERT_FALSE(cached);
  EXPECT_NE(cached.error().message.find(path.string()), std::string::npos);
  // ... but rebuilds it when asked.
  auto forced = LoadOrBuildPoseMap(path,
                                   grid,
                                   CorridorProducts(),
                                   enc2,
                                   LocalizerOptions{},
                                   /*rebuild=*/true,
                                   &rebuilt);
  ASSERT_TRUE(forced) << forced.error().message;
  EXPECT_TRUE(rebuilt);
  EXPECT_TRUE(ReadPoseMap(path));
  fs::remove_all(dir);
}

TEST(PoseMapFile, CacheIsReusedUntilTheMapOrOptionsChange) {
  const fs::path dir = TempDir("cache");
  const fs::path path = dir / "posemap.bin";
  const map::OccupancyGrid grid = Room(12, 3);
  auto products = CorridorProducts();
  bool rebuilt = false;
  HashedTfIdfEncoder e1;
  auto first = LoadOrBuildPoseMap(
      path, grid, products, e1, LocalizerOptions{}, false, &rebuilt);
  ASSERT_TRUE(first);
  EXPECT_TRUE(rebuilt);
  // Same inputs: read back, and the encoder's IDF state restored.
  HashedTfIdfEncoder e2;
  LocalizerOptions query_only;
  query_only.k = 9;  // does not change the map
  auto second =
      LoadOrBuildPoseMap(path, grid, products, e2, query_only, false, &rebuilt);
  ASSERT_TRUE(second);
  EXPECT_FALSE(rebuilt);
  EXPECT_EQ(second->options.k, 9);
  EXPECT_EQ(second->embeddings, first->embeddings);
  std::vector<float> a(768), b(768);
  e1.Encode("alpha rice", a);
  e2.Encode("alpha rice", b);
  EXPECT_EQ(a, b);
  // A moved product or a changed option rebuilds.
  products[3].position_m.x() += 1.0;
  HashedTfIdfEncoder e3;
  ASSERT_TRUE(LoadOrBuildPoseMap(
      path, grid, products, e3, LocalizerOptions{}, false, &rebuilt));
  EXPECT_TRUE(rebuilt);
  LocalizerOptions fewer_rays;
  fewer_rays.rays = 10;
  ASSERT_TRUE(LoadOrBuildPoseMap(
      path, grid, products, e3, fewer_rays, false, &rebuilt));
  EXPECT_TRUE(rebuilt);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::localize
