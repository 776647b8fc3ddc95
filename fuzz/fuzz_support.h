// What the fuzz targets share: a scratch folder of their own per process, and
// the small template inputs (a capture folder, a map bundle) that a target
// writes once from code and then varies one file at a time.
//
//   const fs::path& dir = gist::fuzz::ScratchDir();  // removed at exit
//   static const gist::fuzz::TemplateBundle& t = gist::fuzz::Bundle();
//   gist::fuzz::FileSwap swap(t.map / "occupancy.yaml", input);  // restored
//   auto loaded = gist::bundle::ReadMapBundle(t.map);             // at scope
//   end
//
// Every failure here is a bug of the harness, not of the input: it aborts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace gist::fuzz {

// <temp>/gist_fuzz_<pid>/, created on first use and removed when the process
// exits normally (libFuzzer's -jobs/-fork workers each get their own).
const std::filesystem::path& ScratchDir();

std::string ReadBytes(const std::filesystem::path& path);
void WriteBytes(const std::filesystem::path& path, std::string_view bytes);

// Replaces one file's bytes for the lifetime of the object and puts the
// original back afterwards (or removes the file when there was none).
class FileSwap {
 public:
  FileSwap(std::filesystem::path path, std::string_view bytes);
  ~FileSwap();
  FileSwap(const FileSwap&) = delete;
  FileSwap& operator=(const FileSwap&) = delete;

 private:
  std::filesystem::path path_;
  bool existed_ = false;
  std::string original_;
};

// A two-frame capture in the Stray Scanner layout (64×48 RGB JPEGs, 256×192
// depth and confidence PNGs, the 15-column odometry.csv, camera_matrix.csv
// and imu.csv), written by CaptureWriter into ScratchDir()/template_capture.
const std::filesystem::path& TemplateCapture();

// The smallest bundle `gist map` could write over TemplateCapture(): a
// 4 m × 2 m grid with a shelf, a one-edge graph, two products and two zones
// (map.json, occupancy.pgm/.yaml, zones_index.png, graph files), in
// ScratchDir()/template_map.
const std::filesystem::path& TemplateMap();

// Copies TemplateCapture() and TemplateMap() into out/capture and out/map,
// and writes out/map/posemap.bin, a pose map of the template bundle with a
// coarse lattice and 16-dimensional embeddings: small valid inputs for
// scripts/fuzz-seeds.sh (`<target>_fuzz_replay --write-templates OUT`).
void WriteTemplates(const std::filesystem::path& out);

// The input as text.
inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace gist::fuzz
