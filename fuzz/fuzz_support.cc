#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <system_error>
#include <utility>

#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/localize/pose_map.h"
#include "gist/localize/text_encoder.h"
#include "gist/semantic/zones.h"

namespace gist::fuzz {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "fuzz harness: %s\n", what.c_str());
  std::abort();
}

void RemoveScratch() {
  std::error_code ec;
  fs::remove_all(ScratchDir(), ec);
}

}  // namespace

const fs::path& ScratchDir() {
  static const fs::path* dir = [] {
    auto* d = new fs::path(fs::temp_directory_path() /
                           ("gist_fuzz_" + std::to_string(::getpid())));
    std::error_code ec;
    fs::remove_all(*d, ec);
    fs::create_directories(*d, ec);
    if (ec) Die("cannot create " + d->string() + ": " + ec.message());
    std::atexit(RemoveScratch);
    return d;
  }();
  return *dir;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Die("cannot read " + path.string());
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const fs::path& path, std::string_view bytes) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) Die("cannot write " + path.string());
}

FileSwap::FileSwap(fs::path path, std::string_view bytes)
    : path_(std::move(path)) {
  std::error_code ec;
  existed_ = fs::is_regular_file(path_, ec);
  if (existed_) original_ = ReadBytes(path_);
  WriteBytes(path_, bytes);
}

FileSwap::~FileSwap() {
  if (existed_) {
    WriteBytes(path_, original_);
  } else {
    std::error_code ec;
    fs::remove(path_, ec);
  }
}

const fs::path& TemplateCapture() {
  static const fs::path* dir = [] {
    auto* d = new fs::path(ScratchDir() / "template_capture");
    const capture::Intrinsics k{56, 56, 32, 24, 64, 48};
    auto writer = capture::CaptureWriter::Create(*d, k, {});
    if (!writer) Die(writer.error().message);
    std::vector<capture::Frame> frames;
    for (int i = 0; i < 2; ++i) {
      cv::Mat rgb(48, 64, CV_8UC3, cv::Scalar(40 + 100 * i, 120, 200));
      cv::Mat depth(capture::kDepthHeight,
                    capture::kDepthWidth,
                    CV_16UC1,
                    cv::Scalar(1500 + 100 * i));
      cv::Mat confidence(
          capture::kDepthHeight, capture::kDepthWidth, CV_8UC1, cv::Scalar(2));
      if (auto s = writer->WriteFrame(i, rgb, depth, confidence); !s)
        Die(s.error().message);
      capture::Frame f;
      f.index = i;
      f.id = capture::FrameId(i);
      f.timestamp_s = 0.1 * i;
      f.world_T_camera.translation() = Eigen::Vector3d(0.3 + 0.2 * i, 0, -0.8);
      f.rgb_intrinsics = k;
      frames.push_back(f);
    }
    std::vector<capture::ImuSample> imu(3);
    for (int i = 0; i < 3; ++i) {
      imu[i].timestamp_s = 0.05 * i;
      imu[i].accel_g = Eigen::Vector3d(0, -1, 0);
    }
    if (auto s = writer->Finish(frames, imu); !s) Die(s.error().message);
    if (auto c = capture::Capture::Open(*d); !c) Die(c.error().message);
    return d;
  }();
  return *dir;
}

const fs::path& TemplateMap() {
  static const fs::path* dir = [] {
    auto* d = new fs::path(ScratchDir() / "template_map");
    auto cap = capture::Capture::Open(TemplateCapture());
    if (!cap) Die(cap.error().message);

    map::OccupancyBuild occupancy;
    occupancy.grid = map::OccupancyGrid(80, 40, 0.05, {0, 0}, map::Cell::kFree);
    occupancy.grid.FillBox({0, 1.6}, {4, 2}, map::Cell::kOccupied);
    topology::Topology topology;
    topology.graph.AddEdge(
        topology.graph.AddNode({0.5, 0.8}, topology::NodeKind::kEndpoint),
        topology.graph.AddNode({3.5, 0.8}, topology::NodeKind::kEndpoint));
    semantic::SemanticBuild semantic;
    semantic::Mosaic m;
    m.image = cv::Mat(20, 20, CV_8UC3, cv::Scalar(255, 255, 255));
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
    add("Laxmi Chana Dal", "Laxmi", 1.0);
    add("Swad Basmati Rice", "Swad", 3.2);
    semantic::BindProducts(topology.graph, occupancy.grid, &semantic.products);
    auto zones = semantic::BuildZoneMap(occupancy.grid,
                                        {"lentils", "rice"},
                                        {{{1.0, 1.5}, 0}, {{3.2, 1.5}, 1}},
                                        {});
    if (!zones) Die(zones.error().message);
    semantic.zones = std::move(*zones);
    semantic.product_zones = {"lentils", "rice"};
    const bundle::SemanticPart part{
        &semantic, "classical", "simulated", "simulated", {}};
    std::error_code ec;
    fs::create_directories(*d, ec);
    auto written = bundle::WriteMapBundle(
        *d, TemplateCapture().string(), *cap, {}, occupancy, topology, &part);
    if (!written) Die(written.error().message);
    if (auto r = bundle::ReadMapBundle(*d); !r) Die(r.error().message);
    return d;
  }();
  return *dir;
}

void WriteTemplates(const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  for (const auto& [from, to] : {std::pair{TemplateCapture(), out / "capture"},
                                 std::pair{TemplateMap(), out / "map"}}) {
    fs::remove_all(to, ec);
    fs::copy(from, to, fs::copy_options::recursive, ec);
    if (ec) Die("cannot copy " + from.string() + ": " + ec.message());
  }
  auto loaded = bundle::ReadMapBundle(TemplateMap());
  if (!loaded) Die(loaded.error().message);
  localize::LocalizerOptions options;
  options.cell_size_m = 1.0;
  options.headings = 2;
  options.encoder.dim = 16;
  options.threads = 1;
  localize::HashedTfIdfEncoder encoder(options.encoder);
  auto pm =
      localize::BuildPoseMap(loaded->grid, loaded->products, encoder, options);
  if (!pm) Die(pm.error().message);
  if (auto s = localize::WritePoseMap(*pm, out / "map" / "posemap.bin"); !s)
    Die(s.error().message);
}

}  // namespace gist::fuzz
