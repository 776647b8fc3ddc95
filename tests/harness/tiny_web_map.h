// The smallest map bundle gist serve answers on, for the tests of the web app
// and its server: a one-frame capture (no ground truth), a 4 m × 2 m free
// grid with a shelf along its top, a one-edge graph and two mapped products
// ("Laxmi Chana Dal" at x = 2 m, "Swad Basmati Rice" at x = 3.2 m).
//
//   test_support::WriteTinyWebMap(dir);   // dir/cap, dir/map
//   auto app = harness::WebApp::Create(dir / "map", {});
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/status.h"
#include "gist/semantic/product_map.h"

namespace gist::test_support {

// GIST_CHECKs that every part is written (a test fixture, not input).
inline void WriteTinyWebMap(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::remove_all(dir);
  fs::create_directories(dir);
  capture::Intrinsics k{700, 700, 480, 360, 960, 720};
  auto writer = capture::CaptureWriter::Create(dir / "cap", k, {});
  GIST_CHECK(writer.has_value(), "tiny web map: capture writer");
  cv::Mat depth(
      capture::kDepthHeight, capture::kDepthWidth, CV_16UC1, cv::Scalar(1500));
  GIST_CHECK(writer->WriteFrame(0, {}, depth, {}).has_value(),
             "tiny web map: frame");
  capture::Frame f;
  f.id = capture::FrameId(0);
  f.world_T_camera.translation() = Eigen::Vector3d(0.3, 0, -0.8);
  GIST_CHECK(writer->Finish({f}, {}).has_value(), "tiny web map: finish");
  auto cap = capture::Capture::Open(dir / "cap");
  GIST_CHECK(cap.has_value(), "tiny web map: open capture");

  map::OccupancyBuild occupancy;
  occupancy.grid = map::OccupancyGrid(80, 40, 0.05, {0, 0}, map::Cell::kFree);
  occupancy.grid.FillBox({0, 1.6}, {4, 2}, map::Cell::kOccupied);
  topology::Topology topology;
  topology.graph.AddEdge(
      topology.graph.AddNode({0.5, 0.8}, topology::NodeKind::kEndpoint),
      topology.graph.AddNode({3.5, 0.8}, topology::NodeKind::kEndpoint));
  semantic::SemanticBuild semantic;
  semantic::Mosaic m;
  m.image = cv::Mat(100, 100, CV_8UC3, cv::Scalar(255, 255, 255));
  semantic.mosaics.push_back(m);
  auto add = [&](const char* name, const char* brand, double x) {
    semantic::Product p;
    p.label = {true, name, brand, "bag", "dal", false};
    p.key = std::string(name) + "|" + brand;
    p.position_m = {x, 1.6};
    p.raw_position_m = {x, 1.7};
    p.access_m = {x, 1.55};
    p.height_m = 1.1;
    p.count = 2;
    p.sharp = true;
    p.id = static_cast<int>(semantic.products.products.size());
    semantic.products.products.push_back(p);
  };
  add("Laxmi Chana Dal", "Laxmi", 2.0);
  add("Swad Basmati Rice", "Swad", 3.2);
  semantic::BindProducts(topology.graph, occupancy.grid, &semantic.products);
  bundle::SemanticPart part{
      &semantic, "classical", "simulated", "simulated", {}};
  fs::create_directories(dir / "map");
  auto written = bundle::WriteMapBundle(dir / "map",
                                        (dir / "cap").string(),
                                        *cap,
                                        {},
                                        occupancy,
                                        topology,
                                        &part);
  GIST_CHECK(written.has_value(),
             written.has_value() ? "" : written.error().message);
}

}  // namespace gist::test_support
