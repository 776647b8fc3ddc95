#include "gist/bundle/map_bundle.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <numbers>
#include <sstream>

#include "gist/common/json_reader.h"

namespace gist::bundle {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("gist_map_bundle_test_" + name +
                                            "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A one-frame capture, a 4 m × 2 m free grid with a shelf along its top, a
// one-edge graph and one mapped product.
struct Fixture {
  fs::path dir;
  capture::Capture capture;
  map::OccupancyBuild occupancy;
  topology::Topology topology;
  semantic::SemanticBuild semantic;

  explicit Fixture(const std::string& name) : dir(TempDir(name)) {
    capture::Intrinsics k{700, 700, 480, 360, 960, 720};
    auto writer = capture::CaptureWriter::Create(dir / "cap", k, {});
    EXPECT_TRUE(writer.has_value());
    cv::Mat depth(capture::kDepthHeight,
                  capture::kDepthWidth,
                  CV_16UC1,
                  cv::Scalar(1500));
    EXPECT_TRUE(writer->WriteFrame(0, {}, depth, {}));
    capture::Frame f;
    f.id = capture::FrameId(0);
    // At (1.5, 0.8) on the floor, looking along world −z (map +y).
    f.world_T_camera = Eigen::Isometry3d::Identity();
    f.world_T_camera.linear() =
        Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY())
            .toRotationMatrix();
    f.world_T_camera.translation() = Eigen::Vector3d(1.5, 1.2, -0.8);
    EXPECT_TRUE(writer->Finish({f}, {}));
    auto opened = capture::Capture::Open(dir / "cap");
    EXPECT_TRUE(opened.has_value());
    capture = *std::move(opened);

    occupancy.grid = map::OccupancyGrid(80, 40, 0.05, {0, 0}, map::Cell::kFree);
    occupancy.grid.FillBox({0, 1.6}, {4, 2}, map::Cell::kOccupied);
    topology.graph.AddEdge(
        topology.graph.AddNode({0.5, 0.8}, topology::NodeKind::kEndpoint),
        topology.graph.AddNode({3.5, 0.8}, topology::NodeKind::kEndpoint));

    semantic::Mosaic m;
    m.image = cv::Mat(100, 100, CV_8UC3, cv::Scalar(255, 255, 255));
    semantic.mosaics.push_back(m);
    semantic::Product p;
    p.label = {true, "Laxmi Chana Dal", "Laxmi", "bag", "dal", false};
    p.key = "laxmi chana dal|laxmi";
    p.position_m = {2.0, 1.6};
    p.raw_position_m = {2.0, 1.7};
    p.access_m = {2.0, 1.55};
    p.height_m = 1.1;
    p.count = 2;
    p.sharp = true;
    semantic.products.products.push_back(p);
    semantic::BindProducts(topology.graph, occupancy.grid, &semantic.products);
  }
  ~Fixture() { fs::remove_all(dir); }

  Status Write(const fs::path& out, bool with_semantic) {
    fs::create_directories(out);
    SemanticPart part{&semantic, "classical", "simulated", "simulated", {}};
    return WriteMapBundle(out,
                          (dir / "cap").string(),
                          capture,
                          {},
                          occupancy,
                          topology,
                          with_semantic ? &part : nullptr);
  }
};

TEST(MapBundle, RoundTripsGeometryAndProducts) {
  Fixture fx("roundtrip");
  ASSERT_TRUE(fx.Write(fx.dir / "map", true));
  EXPECT_TRUE(fs::exists(fx.dir / "map" / "mosaics" / "mosaic_000.jpg"));
  auto loaded = ReadMapBundle(fx.dir / "map");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_EQ(loaded->format_version, kMapFormatVersion);
  EXPECT_TRUE(loaded->has_products);
  ASSERT_EQ(loaded->products.size(), 1u);
  const semantic::Product& p = loaded->products[0];
  EXPECT_EQ(p.label.name, "Laxmi Chana Dal");
  EXPECT_EQ(p.count, 2);
  EXPECT_EQ(p.position_m, fx.semantic.products.products[0].position_m);
  ASSERT_TRUE(p.binding.has_value());
  EXPECT_EQ(p.binding->edge_id, 0);
  EXPECT_EQ(p.binding->side, routing::Side::kLeft);  // +x edge, product at +y
  EXPECT_EQ(loaded->graph.num_edges(), 1);
  EXPECT_EQ(loaded->grid.width(), 80);

  // Written twice from the same inputs: the same map.json bytes.
  ASSERT_TRUE(fx.Write(fx.dir / "map2", true));
  EXPECT_EQ(ReadBytes(fx.dir / "map" / "map.json"),
            ReadBytes(fx.dir / "map2" / "map.json"));
}

// The walk's start is the capture's first pose, read back strictly; a
// bundle from before "start" loads without one.
TEST(MapBundle, RecordsWhereTheWalkBegan) {
  Fixture fx("start");
  ASSERT_TRUE(fx.Write(fx.dir / "map", false));
  auto loaded = ReadMapBundle(fx.dir / "map");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  ASSERT_TRUE(loaded->start.has_value());
  EXPECT_NEAR(loaded->start->position_m.x(), 1.5, 1e-9);
  EXPECT_NEAR(loaded->start->position_m.y(), 0.8, 1e-9);
  ASSERT_TRUE(loaded->start->heading_deg.has_value());
  EXPECT_NEAR(*loaded->start->heading_deg, 90.0, 1e-9);

  const fs::path json = fx.dir / "map" / "map.json";
  auto doc = ReadJsonFile(json.string());
  ASSERT_TRUE(doc.has_value());
  auto load_with = [&](const nlohmann::json& j) {
    std::ofstream(json, std::ios::trunc) << j.dump(1);
    return ReadMapBundle(fx.dir / "map");
  };
  nlohmann::json old = *doc;
  old.erase("start");
  auto before = load_with(old);
  ASSERT_TRUE(before.has_value()) << before.error().message;
  EXPECT_FALSE(before->start.has_value());

  nlohmann::json no_heading = *doc;
  no_heading["start"]["heading_deg"] = nullptr;
  auto unheaded = load_with(no_heading);
  ASSERT_TRUE(unheaded.has_value()) << unheaded.error().message;
  ASSERT_TRUE(unheaded->start.has_value());
  EXPECT_FALSE(unheaded->start->heading_deg.has_value());

  for (const auto& [field, value, message] :
       {std::tuple{"position_m", nlohmann::json{1.0}, "start.position_m"},
        std::tuple{"heading_deg", nlohmann::json("east"), "heading_deg"},
        std::tuple{"side", nlohmann::json(1), "side"}}) {
    nlohmann::json bad = *doc;
    bad["start"][field] = value;
    auto err = load_with(bad);
    ASSERT_FALSE(err.has_value()) << field;
    EXPECT_NE(err.error().message.find(message), std::string::npos)
        << err.error().message;
    EXPECT_NE(err.error().message.find("map.json"), std::string::npos)
        << err.error().message;
  }
}

TEST(MapBundle, GeometryOnlyBundleHasNoProducts) {
  Fixture fx("geometry");
  ASSERT_TRUE(fx.Write(fx.dir / "map", false));
  auto loaded = ReadMapBundle(fx.dir / "map");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_FALSE(loaded->has_products);
  EXPECT_FALSE(fs::exists(fx.dir / "map" / "mosaics"));
}

TEST(MapBundle, RejectsUnknownVersionsAndBrokenProducts) {
  Fixture fx("version");
  ASSERT_TRUE(fx.Write(fx.dir / "map", true));
  const fs::path json = fx.dir / "map" / "map.json";
  auto doc = ReadJsonFile(json.string());
  ASSERT_TRUE(doc.has_value());

  auto rewrite = [&](const nlohmann::json& j) {
    std::ofstream(json, std::ios::trunc) << j.dump(1);
  };
  nlohmann::json future = *doc;
  future["format_version"] = kMapFormatVersion + 1;
  rewrite(future);
  auto err = ReadMapBundle(fx.dir / "map");
  ASSERT_FALSE(err.has_value());
  EXPECT_NE(err.error().message.find("format_version " +
                                     std::to_string(kMapFormatVersion + 1) +
                                     " is not supported"),
            std::string::npos)
      << err.error().message;

  nlohmann::json old = *doc;  // a format-1 bundle: geometry only
  old["format_version"] = 1;
  old.erase("products");
  old.erase("semantic");
  rewrite(old);
  auto v1 = ReadMapBundle(fx.dir / "map");
  ASSERT_TRUE(v1.has_value()) << v1.error().message;
  EXPECT_EQ(v1->format_version, 1);
  EXPECT_FALSE(v1->has_products);

  nlohmann::json bad_edge = *doc;
  bad_edge["products"][0]["edge"] = 7;
  rewrite(bad_edge);
  err = ReadMapBundle(fx.dir / "map");
  ASSERT_FALSE(err.has_value());
  EXPECT_NE(err.error().message.find("products[0].edge = 7"), std::string::npos)
      << err.error().message;

  nlohmann::json missing = *doc;
  missing["products"][0].erase("name");
  rewrite(missing);
  err = ReadMapBundle(fx.dir / "map");
  ASSERT_FALSE(err.has_value());
  EXPECT_NE(err.error().message.find("products[0].name"), std::string::npos)
      << err.error().message;
}

}  // namespace
}  // namespace gist::bundle
