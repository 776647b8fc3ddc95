#include "gist/semantic/product_map.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"

namespace gist::semantic {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("gist_product_map_test_" + name +
                                            "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

capture::Intrinsics RgbK() {
  capture::Intrinsics k;
  k.fx = k.fy = 700;
  k.cx = 480;
  k.cy = 360;
  k.width = 960;
  k.height = 720;
  return k;
}

// A level camera at map (x, y), 1.4 m above the floor (world y = 0), looking
// along map +x: camera z → world +x, camera x (right) → world +z (map −y),
// camera y (down) → world −y.
capture::Frame FrameAt(int i, double x, double y) {
  capture::Frame f;
  f.index = i;
  f.id = capture::FrameId(i);
  f.timestamp_s = i * 0.1;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, 0, 1);
  r.col(1) = Eigen::Vector3d(0, -1, 0);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  f.world_T_camera.linear() = r;
  f.world_T_camera.translation() = Eigen::Vector3d(x, 1.4, -y);
  return f;
}

// Frames seeing a flat wall `depth_mm` ahead everywhere.
capture::Capture MakeCapture(const fs::path& dir,
                             const std::vector<Vector2d>& cameras,
                             uint16_t depth_mm) {
  auto writer = capture::CaptureWriter::Create(dir, RgbK(), {});
  EXPECT_TRUE(writer.has_value());
  std::vector<capture::Frame> frames;
  for (size_t i = 0; i < cameras.size(); ++i) {
    cv::Mat depth(capture::kDepthHeight,
                  capture::kDepthWidth,
                  CV_16UC1,
                  cv::Scalar(depth_mm));
    cv::Mat conf(
        capture::kDepthHeight, capture::kDepthWidth, CV_8UC1, cv::Scalar(2));
    cv::Mat rgb(720, 960, CV_8UC3, cv::Scalar(90, 120, 150));
    EXPECT_TRUE(writer->WriteFrame(static_cast<int>(i), rgb, depth, conf));
    frames.push_back(
        FrameAt(static_cast<int>(i), cameras[i].x(), cameras[i].y()));
  }
  EXPECT_TRUE(writer->Finish(frames, {}));
  auto capture = capture::Capture::Open(dir);
  EXPECT_TRUE(capture.has_value()) << capture.error().message;
  return *std::move(capture);
}

// 0.05 m cells over x ∈ [−1, 5), y ∈ [−2, 2), free, with an occupied band
// (a shelf) over x ∈ [shelf_from, shelf_to).
map::OccupancyGrid MakeGrid(double shelf_from, double shelf_to) {
  map::OccupancyGrid grid(120, 80, 0.05, Vector2d(-1, -2), map::Cell::kFree);
  if (shelf_to > shelf_from)
    grid.FillBox({shelf_from, -2}, {shelf_to, 2}, map::Cell::kOccupied);
  return grid;
}

Crop CentreCrop(int frame, int detection = 0) {
  Crop c;
  c.frame = frame;
  c.detection = detection;
  c.detection_box = cv::Rect2d(460, 340, 40, 40);  // centre (480, 360)
  c.box = cv::Rect(458, 338, 44, 44);
  c.confidence = 0.9;
  c.sharpness = 200;
  return c;
}

ProductLabel Label(const std::string& name, const std::string& brand) {
  ProductLabel l;
  l.name = name;
  l.brand = brand;
  l.packaging = "bag";
  l.category = "Lentils & Pulses";
  return l;
}

TEST(NormaliseLabelText, LowerCaseWordsOfLettersAndDigits) {
  EXPECT_EQ(NormaliseLabelText("  Laxmi  Chana-Dal 2LB "),
            "laxmi chana dal 2lb");
  EXPECT_EQ(NormaliseLabelText("Patak's"), "pataks");
  EXPECT_EQ(NormaliseLabelText("&&"), "");
}

TEST(LocateProducts, UnprojectsTheBoxCentreAtItsMedianDepth) {
  const fs::path dir = TempDir("unproject");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  ProductMapOptions options;
  options.snap = false;
  auto map = LocateProducts(capture,
                            MakeGrid(0, 0),
                            0.0,
                            {CentreCrop(0)},
                            {Label("Laxmi Chana Dal", "Laxmi")},
                            options);
  ASSERT_TRUE(map.has_value()) << map.error().message;
  ASSERT_EQ(map->products.size(), 1u);
  const Observation& o = map->observations.front();
  EXPECT_TRUE(o.has_depth);
  EXPECT_NEAR(o.depth_m, 2.0, 1e-9);
  EXPECT_NEAR(o.raw_m.x(), 2.0, 1e-9);
  EXPECT_NEAR(o.raw_m.y(), 0.0, 1e-9);
  EXPECT_NEAR(o.height_m, 1.4, 1e-9);
  EXPECT_FALSE(o.snapped);
  fs::remove_all(dir);
}

TEST(LocateProducts, SnapDragsForwardToTheShelfAndPullsBackOutOfIt) {
  const fs::path dir = TempDir("snap");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  const std::vector<Crop> crops = {CentreCrop(0)};
  const std::vector<ProductLabel> labels = {Label("A", "B")};
  // Shelf front at x = 2.5: the point at x = 2 falls short of it.
  auto forward =
      LocateProducts(capture, MakeGrid(2.5, 3.0), 0.0, crops, labels, {});
  ASSERT_TRUE(forward.has_value());
  EXPECT_TRUE(forward->observations[0].snapped);
  EXPECT_NEAR(forward->products[0].position_m.x(), 2.5, 0.03);
  EXPECT_NEAR(forward->products[0].raw_position_m.x(), 2.0, 1e-9);
  EXPECT_LT(forward->products[0].access_m.x(), 2.5);
  // Shelf front at x = 1.5: the point lies inside it.
  auto back =
      LocateProducts(capture, MakeGrid(1.5, 3.0), 0.0, crops, labels, {});
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(back->products[0].position_m.x(), 1.5, 0.03);
  // A boundary farther than max_snap_m is not trusted.
  ProductMapOptions tight;
  tight.max_snap_m = 0.2;
  auto kept =
      LocateProducts(capture, MakeGrid(2.5, 3.0), 0.0, crops, labels, tight);
  ASSERT_TRUE(kept.has_value());
  EXPECT_FALSE(kept->observations[0].snapped);
  EXPECT_NEAR(kept->products[0].position_m.x(), 2.0, 1e-9);
  fs::remove_all(dir);
}

TEST(LocateProducts, MergesRepeatedObservationsOfOneProductOnly) {
  const fs::path dir = TempDir("merge");
  // Frames 0 and 1 at the same spot, frame 2 three metres to the side.
  auto capture = MakeCapture(dir / "cap", {{0, 0}, {0, 0}, {0, 1.5}}, 2000);
  const std::vector<Crop> crops = {
      CentreCrop(0), CentreCrop(0, 1), CentreCrop(1), CentreCrop(2)};
  std::vector<ProductLabel> labels = {Label("Laxmi Chana Dal", "Laxmi"),
                                      Label("Swad Soya Wadi", "Swad"),
                                      Label("LAXMI chana dal", "laxmi"),
                                      Label("Laxmi Chana Dal", "Laxmi")};
  labels[2].blurry = true;
  auto map = LocateProducts(
      capture, MakeGrid(0, 0), 0.0, crops, labels, {.snap = false});
  ASSERT_TRUE(map.has_value());
  ASSERT_EQ(map->products.size(), 3u);
  // In order of first observation: the Laxmi pair, Swad, the far Laxmi.
  EXPECT_EQ(map->products[0].count, 2);
  EXPECT_EQ(map->products[0].label.name, "Laxmi Chana Dal");  // sharp wins
  EXPECT_TRUE(map->products[0].sharp);
  EXPECT_EQ(map->products[1].label.brand, "Swad");
  EXPECT_EQ(map->products[2].count, 1);
  EXPECT_NEAR(map->products[2].position_m.y(), 1.5, 1e-9);
  EXPECT_EQ(map->observations[2].product, 0);
  fs::remove_all(dir);
}

TEST(LocateProducts, ViewsOfOneTrackAreOneProductWhateverTheirLabels) {
  const fs::path dir = TempDir("track");
  // The same spot seen from two frames 1.5 m apart along the aisle would be
  // two products by label; as views of one track they are one.
  auto capture = MakeCapture(dir / "cap", {{0, 0}, {0, 0.3}}, 2000);
  std::vector<Crop> crops = {CentreCrop(0), CentreCrop(1)};
  crops[0].track = crops[1].track = 7;
  const std::vector<ProductLabel> labels = {Label("Laxmi Chana Dal", "Laxmi"),
                                            Label("", "")};
  auto map = LocateProducts(capture,
                            MakeGrid(0, 0),
                            0.0,
                            crops,
                            labels,
                            {.snap = false, .merge_radius_m = 0.0});
  ASSERT_TRUE(map.has_value()) << map.error().message;
  ASSERT_EQ(map->products.size(), 1u);
  EXPECT_EQ(map->products[0].count, 2);
  EXPECT_EQ(map->products[0].label.name, "Laxmi Chana Dal");  // complete wins
  EXPECT_EQ(map->observations[1].track, 7);
  // Without tracks the two labels are two products.
  crops[0].track = crops[1].track = -1;
  auto paper = LocateProducts(capture,
                              MakeGrid(0, 0),
                              0.0,
                              crops,
                              labels,
                              {.snap = false, .merge_radius_m = 0.0});
  ASSERT_TRUE(paper.has_value());
  EXPECT_EQ(paper->products.size(), 2u);
  fs::remove_all(dir);
}

TEST(LocateProducts, APartialAnswerOfATrackJoinsTheCompleteAnswerAtItsSpot) {
  const fs::path dir = TempDir("partial");
  // Frames 0 and 1 at the same spot (same point on the wall), frame 2 0.5 m
  // to the side: only the partial answer at the complete one's spot joins.
  auto capture = MakeCapture(dir / "cap", {{0, 0}, {0, 0}, {0, 0.5}}, 2000);
  std::vector<Crop> crops = {CentreCrop(0), CentreCrop(1), CentreCrop(2)};
  crops[0].track = 1;
  crops[1].track = 2;
  crops[2].track = 3;
  std::vector<ProductLabel> labels = {
      Label("Laxmi Chana Dal", "Laxmi"), Label("", ""), Label("", "")};
  auto map = LocateProducts(capture,
                            MakeGrid(0, 0),
                            0.0,
                            crops,
                            labels,
                            {.snap = false, .merge_radius_m = 0.3});
  ASSERT_TRUE(map.has_value()) << map.error().message;
  ASSERT_EQ(map->products.size(), 2u);
  EXPECT_EQ(map->products[0].count, 2);
  EXPECT_EQ(map->products[0].label.name, "Laxmi Chana Dal");
  EXPECT_EQ(map->products[1].count, 1);
  // Off: three products.
  auto off = LocateProducts(
      capture,
      MakeGrid(0, 0),
      0.0,
      crops,
      labels,
      {.snap = false, .merge_radius_m = 0.3, .partial_merge_radius_m = 0.0});
  ASSERT_TRUE(off.has_value());
  EXPECT_EQ(off->products.size(), 3u);
  fs::remove_all(dir);
}

TEST(LocateDetection, PutsTheFaceSegmentOnTheWallAndAFrontalViewScoresOne) {
  const fs::path dir = TempDir("locate_detection");
  // A level camera at the origin looking along map +x at a wall 2 m ahead.
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  auto depth = capture.LoadDepth(0);
  auto confidence = capture.LoadConfidence(0);
  ASSERT_TRUE(depth && confidence);
  DetectionRecord r;
  r.frame = 0;
  r.box = cv::Rect2d(410, 310, 140, 100);  // centred on (480, 360)
  LocateDetection(capture, *depth, *confidence, 0.0, {}, &r);
  ASSERT_TRUE(r.located);
  EXPECT_NEAR(r.depth_m, 2.0, 1e-9);
  EXPECT_NEAR(r.centre_m.x(), 2.0, 1e-9);
  EXPECT_NEAR(r.centre_m.y(), 0.0, 1e-9);
  EXPECT_NEAR(r.height_m, 1.4, 1e-9);
  // 140 px at f = 700 and 2 m: 0.4 m wide, on the wall (x = 2).
  EXPECT_NEAR((r.right_m - r.left_m).norm(), 0.4, 1e-9);
  EXPECT_NEAR(r.left_m.x(), 2.0, 1e-9);
  EXPECT_NEAR(r.frontality, 1.0, 1e-9);
  // No depth at all: not located.
  cv::Mat none = cv::Mat::zeros(depth->size(), depth->type());
  DetectionRecord far = r;
  LocateDetection(capture, none, *confidence, 0.0, {}, &far);
  EXPECT_FALSE(far.located);
  fs::remove_all(dir);
}

TEST(LocateProducts, DropsCellsWithoutProductOrDepth) {
  const fs::path dir = TempDir("drop");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 0);  // no returns
  ProductLabel none;
  none.is_product = false;
  auto map = LocateProducts(capture,
                            MakeGrid(0, 0),
                            0.0,
                            {CentreCrop(0), CentreCrop(0, 1)},
                            {Label("A", "B"), none},
                            {});
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(map->products.size(), 0u);
  EXPECT_EQ(map->not_products, 1);
  EXPECT_EQ(map->dropped_no_depth, 1);
  auto mismatch =
      LocateProducts(capture, MakeGrid(0, 0), 0.0, {CentreCrop(0)}, {}, {});
  ASSERT_FALSE(mismatch.has_value());
  EXPECT_NE(mismatch.error().message.find("1 crops but 0 labels"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(LocateProducts, WithoutDepthTheRayIsWalkedOnTheGrid) {
  const fs::path dir = TempDir("grid_ray");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 0);  // beyond range
  ProductMapOptions on;
  on.grid_ray_without_depth = true;
  auto map = LocateProducts(
      capture, MakeGrid(3.0, 3.5), 0.0, {CentreCrop(0)}, {Label("A", "B")}, on);
  ASSERT_TRUE(map.has_value());
  ASSERT_EQ(map->products.size(), 1u);
  EXPECT_TRUE(map->observations[0].from_grid);
  EXPECT_EQ(map->placed_by_grid, 1);
  EXPECT_NEAR(map->products[0].position_m.x(), 3.0, 0.03);
  EXPECT_NEAR(map->products[0].height_m, 1.4, 1e-9);  // a level ray
  ProductMapOptions off;
  off.grid_ray_without_depth = false;
  auto dropped = LocateProducts(capture,
                                MakeGrid(3.0, 3.5),
                                0.0,
                                {CentreCrop(0)},
                                {Label("A", "B")},
                                off);
  ASSERT_TRUE(dropped.has_value());
  EXPECT_EQ(dropped->products.size(), 0u);
  EXPECT_EQ(dropped->dropped_no_depth, 1);
  fs::remove_all(dir);
}

TEST(LocateProducts, SnapToleranceKeepsPointsNearTheBoundary) {
  const fs::path dir = TempDir("tolerance");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  ProductMapOptions options;
  options.snap_tolerance_m = 0.2;
  // Boundary 0.1 m past the point: within tolerance, kept.
  auto near = LocateProducts(capture,
                             MakeGrid(2.1, 3.0),
                             0.0,
                             {CentreCrop(0)},
                             {Label("A", "B")},
                             options);
  ASSERT_TRUE(near.has_value());
  EXPECT_FALSE(near->observations[0].snapped);
  EXPECT_NEAR(near->products[0].position_m.x(), 2.0, 1e-9);
  EXPECT_LT(near->products[0].access_m.x(), 2.1);  // still in front of it
  // 0.5 m: snapped.
  auto far = LocateProducts(capture,
                            MakeGrid(2.5, 3.0),
                            0.0,
                            {CentreCrop(0)},
                            {Label("A", "B")},
                            options);
  ASSERT_TRUE(far.has_value());
  EXPECT_TRUE(far->observations[0].snapped);
  fs::remove_all(dir);
}

TEST(BindProducts,
     PrefersTheEdgeThatSeesTheProductOverANearerOneBehindTheShelf) {
  const fs::path dir = TempDir("bind");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  const map::OccupancyGrid grid = MakeGrid(2.5, 3.0);
  auto map = LocateProducts(
      capture, grid, 0.0, {CentreCrop(0)}, {Label("A", "B")}, {});
  ASSERT_TRUE(map.has_value());
  topology::Graph graph;
  // Edge 0 behind the shelf (0.7 m from the product), edge 1 in front of it
  // (1.5 m), both running along +y.
  const int a = graph.AddNode({3.2, -1.5}, topology::NodeKind::kEndpoint);
  const int b = graph.AddNode({3.2, 1.5}, topology::NodeKind::kEndpoint);
  const int c = graph.AddNode({1.0, -1.5}, topology::NodeKind::kEndpoint);
  const int d = graph.AddNode({1.0, 1.5}, topology::NodeKind::kEndpoint);
  graph.AddEdge(a, b);
  graph.AddEdge(c, d);
  BindProducts(graph, grid, &*map);
  const auto& binding = map->products[0].binding;
  ASSERT_TRUE(binding.has_value());
  EXPECT_EQ(binding->edge_id, 1);
  EXPECT_EQ(binding->side, routing::Side::kRight);  // +y heading, +x is right
  EXPECT_NEAR(binding->distance_m, 1.5, 0.03);
  fs::remove_all(dir);
}

TEST(ProductMapOptions, StrictJson) {
  auto ok = ProductMapOptionsFromJson({{"merge_radius_m", 1.0}}, "products");
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->merge_radius_m, 1.0);
  auto unknown = ProductMapOptionsFromJson({{"merge_radius", 1.0}}, "products");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("products.merge_radius"),
            std::string::npos);
  auto range =
      ProductMapOptionsFromJson({{"box_core_fraction", 0.0}}, "products");
  ASSERT_FALSE(range.has_value());
  EXPECT_NE(range.error().message.find("products.box_core_fraction = 0"),
            std::string::npos);
}

TEST(ProductsJson, RoundTripsTheEntries) {
  const fs::path dir = TempDir("json");
  auto capture = MakeCapture(dir / "cap", {{0, 0}}, 2000);
  const map::OccupancyGrid grid = MakeGrid(2.5, 3.0);
  auto map = LocateProducts(capture,
                            grid,
                            0.0,
                            {CentreCrop(0)},
                            {Label("Laxmi Chana Dal", "Laxmi")},
                            {});
  ASSERT_TRUE(map.has_value());
  topology::Graph graph;
  graph.AddEdge(graph.AddNode({1, -1}, topology::NodeKind::kEndpoint),
                graph.AddNode({1, 1}, topology::NodeKind::kEndpoint));
  BindProducts(graph, grid, &*map);
  const nlohmann::json j = ProductsToJson(*map);
  auto back = ProductsFromJson(j, "products");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  ASSERT_EQ(back->size(), 1u);
  const Product& p = back->front();
  EXPECT_EQ(p.label.name, "Laxmi Chana Dal");
  EXPECT_EQ(p.position_m, map->products[0].position_m);
  ASSERT_TRUE(p.binding.has_value());
  EXPECT_EQ(p.binding->side, map->products[0].binding->side);
  EXPECT_EQ(p.key, map->products[0].key);
  nlohmann::json bad = j;
  bad[0]["pass"] = "aisle";
  auto err = ProductsFromJson(bad, "map.json: products");
  ASSERT_FALSE(err.has_value());
  EXPECT_NE(err.error().message.find("products[0].pass"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::semantic
