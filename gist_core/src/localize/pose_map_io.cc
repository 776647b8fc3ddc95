// posemap.bin: the pose map cached in the bundle (format in pose_map.h).
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "gist/localize/pose_map.h"

namespace gist::localize {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'G', 'I', 'S', 'T', 'P', 'O', 'S', 'E'};

uint64_t Checksum(const char* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; ++i)
    h = (h ^ static_cast<uint8_t>(p[i])) * 0x100000001b3ull;
  return h;
}

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void PutString(std::string_view s) {
    Put(static_cast<uint64_t>(s.size()));
    out_.append(s.data(), s.size());
  }
  template <typename T>
  void PutVector(const std::vector<T>& v) {
    Put(static_cast<uint64_t>(v.size()));
    out_.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string_view bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}
  template <typename T>
  Status Get(T& v, const char* what) {
    if (bytes_.size() - pos_ < sizeof v) return Truncated(what);
    std::memcpy(&v, bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return Ok();
  }
  Status GetString(std::string& s, const char* what) {
    uint64_t n = 0;
    GIST_RETURN_IF_ERROR(Get(n, what));
    if (bytes_.size() - pos_ < n) return Truncated(what);
    s.assign(bytes_.data() + pos_, n);
    pos_ += n;
    return Ok();
  }
  template <typename T>
  Status GetVector(std::vector<T>& v, const char* what) {
    uint64_t n = 0;
    GIST_RETURN_IF_ERROR(Get(n, what));
    if ((bytes_.size() - pos_) / sizeof(T) < n) return Truncated(what);
    v.resize(n);
    // An empty vector's data() may be null, which memcpy must not be given.
    if (n > 0) std::memcpy(v.data(), bytes_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
    return Ok();
  }
  size_t remaining() const { return bytes_.size() - pos_; }

 private:
  Status Truncated(const char* what) {
    return ParseError(source_ + ": truncated in " + what);
  }
  std::string_view bytes_;
  std::string source_;
  size_t pos_ = 0;
};

struct PackedPose {
  int32_t col, row, heading_bin;
};

}  // namespace

Status WritePoseMap(const PoseMap& map, const fs::path& path) {
  Writer w;
  w.bytes().append(kMagic, sizeof kMagic);
  w.Put(kPoseMapFormatVersion);
  w.Put(map.source_hash);
  w.PutString(ToJson(map.options).dump());
  w.PutString(map.encoder_name);
  w.PutString(map.encoder_state);
  w.Put(map.origin_m.x());
  w.Put(map.origin_m.y());
  w.Put(static_cast<int32_t>(map.cols));
  w.Put(static_cast<int32_t>(map.rows));
  w.Put(static_cast<int32_t>(map.dim));
  std::vector<PackedPose> packed;
  packed.reserve(map.poses.size());
  for (const Pose& p : map.poses)
    packed.push_back({p.col, p.row, p.heading_bin});
  w.PutVector(packed);
  w.PutVector(map.product_offsets);
  w.PutVector(map.product_ids);
  w.Put(static_cast<uint64_t>(map.product_labels.size()));
  for (const std::string& l : map.product_labels) w.PutString(l);
  w.PutVector(map.embeddings);
  const uint64_t sum = Checksum(w.bytes().data(), w.bytes().size());
  w.Put(sum);
  return io::WriteFileAtomic(path, w.bytes());
}

Result<PoseMap> ReadPoseMap(const fs::path& path) {
  const std::string src = path.string();
  // paper-grocery's pose map is ~21 MB, the 3,600 m² warehouse's ~10× that.
  constexpr uint64_t kMaxPoseMapBytes = uint64_t{2} << 30;
  GIST_ASSIGN_OR_RETURN(
      const std::string bytes,
      io::ReadFileBounded(path, kMaxPoseMapBytes, "a pose map"));
  if (bytes.size() < sizeof kMagic + 4 + 8 ||
      std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    return ParseError(src + ": not a pose map (no GISTPOSE header)");
  }
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + sizeof kMagic, 4);
  if (version != kPoseMapFormatVersion) {
    return FailedPrecondition(StrFormat("%s: pose map format %u, expected %u",
                                        src.c_str(),
                                        version,
                                        kPoseMapFormatVersion));
  }
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (Checksum(bytes.data(), bytes.size() - 8) != stored) {
    return ParseError(src + ": checksum mismatch (corrupt or truncated file)");
  }
  Reader r(std::string_view(bytes).substr(0, bytes.size() - 8), src);
  PoseMap pm;
  char magic[8];
  GIST_RETURN_IF_ERROR(r.Get(magic, "header"));
  GIST_RETURN_IF_ERROR(r.Get(version, "header"));
  GIST_RETURN_IF_ERROR(r.Get(pm.source_hash, "header"));
  std::string options_text;
  GIST_RETURN_IF_ERROR(r.GetString(options_text, "options"));
  GIST_ASSIGN_OR_RETURN(nlohmann::json oj, ParseJson(options_text, src));
  GIST_ASSIGN_OR_RETURN(pm.options,
                        LocalizerOptionsFromJson(oj, src + ": options"));
  GIST_RETURN_IF_ERROR(r.GetString(pm.encoder_name, "encoder name"));
  GIST_RETURN_IF_ERROR(r.GetString(pm.encoder_state, "encoder state"));
  double ox = 0, oy = 0;
  int32_t cols = 0, rows = 0, dim = 0;
  GIST_RETURN_IF_ERROR(r.Get(ox, "lattice"));
  GIST_RETURN_IF_ERROR(r.Get(oy, "lattice"));
  GIST_RETURN_IF_ERROR(r.Get(cols, "lattice"));
  GIST_RETURN_IF_ERROR(r.Get(rows, "lattice"));
  GIST_RETURN_IF_ERROR(r.Get(dim, "lattice"));
  // The lattice (one int32 per cell and heading) is allocated from these
  // numbers alone, as nothing else in the file grows with it: at most 2^25
  // slots (128 MiB), room for a 1 km × 1 km store at the paper's 0.5 m cells
  // and 8 headings.
  constexpr int64_t kMaxLatticeSlots = int64_t{1} << 25;
  if (cols < 0 || rows < 0 || dim <= 0 ||
      static_cast<int64_t>(cols) * rows * pm.options.headings >
          kMaxLatticeSlots) {
    return ParseError(StrFormat(
        "%s: lattice %d × %d × %d headings, dim %d is not valid (at most "
        "%lld cells × headings)",
        src.c_str(),
        cols,
        rows,
        pm.options.headings,
        dim,
        static_cast<long long>(kMaxLatticeSlots)));
  }
  pm.origin_m = {ox, oy};
  pm.cols = cols;
  pm.rows = rows;
  pm.dim = dim;
  std::vector<PackedPose> packed;
  GIST_RETURN_IF_ERROR(r.GetVector(packed, "poses"));
  GIST_RETURN_IF_ERROR(r.GetVector(pm.product_offsets, "product offsets"));
  GIST_RETURN_IF_ERROR(r.GetVector(pm.product_ids, "product ids"));
  uint64_t labels = 0;
  GIST_RETURN_IF_ERROR(r.Get(labels, "product labels"));
  if (labels > r.remaining() / 8)
    return ParseError(src + ": truncated in product labels");
  pm.product_labels.resize(labels);
  for (auto& l : pm.product_labels)
    GIST_RETURN_IF_ERROR(r.GetString(l, "product labels"));
  GIST_RETURN_IF_ERROR(r.GetVector(pm.embeddings, "embeddings"));
  if (r.remaining() != 0)
    return ParseError(src + ": trailing bytes after the embeddings");
  const size_t n = packed.size();
  const int h = pm.options.headings;
  if (pm.product_offsets.size() != n + 1 ||
      pm.embeddings.size() != n * static_cast<size_t>(dim) ||
      pm.product_offsets.back() != pm.product_ids.size()) {
    return ParseError(src + ": section sizes disagree with the pose count");
  }
  pm.lattice.assign(static_cast<size_t>(cols) * rows * h, -1);
  pm.poses.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const PackedPose& p = packed[i];
    if (p.col < 0 || p.row < 0 || p.col >= cols || p.row >= rows ||
        p.heading_bin < 0 || p.heading_bin >= h ||
        pm.product_offsets[i] > pm.product_offsets[i + 1]) {
      return ParseError(StrFormat("%s: pose %zu is malformed", src.c_str(), i));
    }
    int32_t& slot = pm.lattice[(static_cast<size_t>(p.row) * cols + p.col) * h +
                               p.heading_bin];
    if (slot != -1)
      return ParseError(
          StrFormat("%s: pose %zu is a duplicate", src.c_str(), i));
    slot = static_cast<int32_t>(i);
    const Eigen::Vector2d centre =
        pm.origin_m +
        pm.options.cell_size_m * Eigen::Vector2d(p.col + 0.5, p.row + 0.5);
    pm.poses.push_back({p.col,
                        p.row,
                        p.heading_bin,
                        centre,
                        2 * std::numbers::pi * p.heading_bin / h});
  }
  for (uint32_t id : pm.product_ids) {
    if (id >= pm.product_labels.size())
      return ParseError(src + ": a product id is out of range");
  }
  return pm;
}

Result<PoseMap> LoadOrBuildPoseMap(
    const fs::path& path,
    const map::OccupancyGrid& grid,
    const std::vector<semantic::Product>& products,
    TextEncoder& encoder,
    const LocalizerOptions& options,
    bool rebuild,
    bool* rebuilt) {
  if (rebuilt) *rebuilt = true;
  if (!rebuild && fs::exists(path)) {
    Result<PoseMap> read = ReadPoseMap(path);
    if (!read && read.error().code != ErrorCode::kFailedPrecondition) {
      return std::unexpected(
          Error{read.error().code,
                read.error().message +
                    " (delete it, or rebuild, to make a new pose map)"});
    }
    if (read && read->encoder_name == encoder.name() &&
        read->source_hash ==
            PoseMapSourceHash(grid, products, options, encoder)) {
      if (Status s = encoder.LoadState(read->encoder_state); !s)
        return std::unexpected(s.error().WithContext(path.string()));
      read->options = options;  // k, threads and the query fields
      if (rebuilt) *rebuilt = false;
      return read;
    }
  }
  GIST_ASSIGN_OR_RETURN(PoseMap pm,
                        BuildPoseMap(grid, products, encoder, options));
  GIST_RETURN_IF_ERROR(WritePoseMap(pm, path));
  return pm;
}

}  // namespace gist::localize
