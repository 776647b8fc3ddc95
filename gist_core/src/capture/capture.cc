// Capture reader: Stray Scanner layout (formats-and-conventions.md §1.2, loader
// contract §1.10).
//
// Decisions that the header leaves open:
// - RGB resolution: the first RGB frame's header (rgb/000000.jpg or .png,
//   parsed without decoding; rgb.mp4's stream size when OpenCV can open it).
//   With no RGB at all it is guessed from the principal point: the common
//   phone size nearest to 2·cx × 2·cy (1920×1440, 1280×960, 960×720, 640×480);
//   if none is within 10 %, round(2·cx) × round(2·cy).
// - Depth resolution: the first depth PNG's header; it must have the RGB
//   aspect ratio (within 1 %). Depth intrinsics are K scaled linearly by the
//   width and height ratios, as StrayVisualizer does.
// - rgb.mp4 is decoded only when gist_core is compiled with
//   GIST_CORE_HAS_VIDEOIO (which needs opencv_videoio linked); frames are read
//   sequentially through a small per-file cache shared by the process.
// - Image sizes are read from the PNG/JPEG header before decoding, so a file
//   with an absurd size is rejected without allocating it.
#include "gist/capture/capture.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <span>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>

#include "gist/common/strings.h"
#include "gist/io/bounded_read.h"

#if defined(GIST_CORE_HAS_VIDEOIO)
#include <deque>
#include <map>
#include <opencv2/videoio.hpp>
#endif

namespace gist::capture {
namespace fs = std::filesystem;

Intrinsics Intrinsics::Scaled(int new_width, int new_height) const {
  GIST_CHECK(width > 0 && height > 0, "Intrinsics::Scaled on an empty size");
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  Intrinsics out;
  out.fx = fx * sx;
  out.fy = fy * sy;
  out.cx = cx * sx;
  out.cy = cy * sy;
  out.width = new_width;
  out.height = new_height;
  return out;
}

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

std::string FrameId(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", i);
  return buf;
}

namespace {

constexpr uintmax_t kMaxCsvBytes = uintmax_t{1} << 30;
constexpr int kMaxImageSide = 1 << 15;
// Depth sensors give far smaller maps than cameras (ARKit 256 × 192, the
// largest time-of-flight sensors about 1 MP): a larger depth PNG is not a
// depth map, and is refused before a frame is decoded.
constexpr int kMaxDepthSide = 4096;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string SizeText(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

// Bytes from a file for an error message: printable ASCII only, truncated.
std::string Printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) {
    out += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  if (s.size() > 40) out += "...";
  return out;
}

struct Line {
  int number = 0;  // 1-based line in the file
  std::string_view text;
};

// Non-blank lines of a text file.
std::vector<Line> SplitLines(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 BOM
  std::vector<Line> out;
  int number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    ++number;
    const std::string_view line = text.substr(start, nl - start);
    if (!Trim(line).empty()) out.push_back({number, line});
    start = nl + 1;
  }
  return out;
}

Result<std::string> ReadText(const fs::path& path) {
  std::error_code ec;
  const uintmax_t bytes = fs::file_size(path, ec);
  if (ec) return IoError(path.string() + ": cannot read: " + ec.message());
  if (bytes > kMaxCsvBytes) {
    return ParseError(path.string() + ": " + std::to_string(bytes) +
                      " bytes is too large for a capture table");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(path.string() + ": cannot open");
  std::string data(static_cast<size_t>(bytes), '\0');
  in.read(data.data(), static_cast<std::streamsize>(bytes));
  if (in.gcount() != static_cast<std::streamsize>(bytes)) {
    return IoError(path.string() + ": read failed");
  }
  return data;
}

// A finite double filling the whole field, or an error text ("not a number").
Result<double> ParseNumber(std::string_view field) {
  if (field.empty()) return ParseError("empty");
  double v = 0;
  const auto [ptr, ec] =
      std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec == std::errc::result_out_of_range) {
    return ParseError("'" + Printable(field) + "' is out of range");
  }
  if (ec != std::errc() || ptr != field.data() + field.size()) {
    return ParseError("not a number");
  }
  if (!std::isfinite(v)) {
    return ParseError("'" + Printable(field) + "' is not finite");
  }
  return v;
}

// A header keyed by name (spaces stripped); rejects unknown and repeated
// names so that no column is silently ignored.
Result<std::unordered_map<std::string, int>> ParseHeader(
    const std::string& file,
    const Line& line,
    std::span<const std::string_view> required,
    std::span<const std::string_view> optional) {
  std::unordered_map<std::string, int> columns;
  const auto fields = SplitFields(line.text);
  for (size_t c = 0; c < fields.size(); ++c) {
    const std::string name(fields[c]);
    const bool known = std::ranges::find(required, name) != required.end() ||
                       std::ranges::find(optional, name) != optional.end();
    const std::string where = file + ":" + std::to_string(line.number) + ": ";
    if (!known) {
      return ParseError(where + "unknown column '" + Printable(name) +
                        "' (is this a Stray Scanner capture?)");
    }
    if (!columns.emplace(name, static_cast<int>(c)).second) {
      return ParseError(where + "column '" + name + "' appears twice");
    }
  }
  for (std::string_view name : required) {
    if (!columns.contains(std::string(name))) {
      return ParseError(file + ":" + std::to_string(line.number) +
                        ": header lacks column '" + std::string(name) + "'");
    }
  }
  return columns;
}

struct Row {
  const std::string* file;
  const Line* line;
  std::vector<std::string_view> fields;
  const std::unordered_map<std::string, int>* columns;

  std::string Where() const {
    return *file + ":" + std::to_string(line->number) + ": ";
  }
  bool Has(const std::string& name) const { return columns->contains(name); }
  std::string_view Field(const std::string& name) const {
    return fields[static_cast<size_t>(columns->at(name))];
  }
  Result<double> Number(const std::string& name) const {
    auto v = ParseNumber(Field(name));
    if (!v)
      return ParseError(Where() + "column " + name + ": " + v.error().message);
    return v;
  }
};

Result<std::vector<Row>> ParseTable(
    const std::string& file,
    const std::vector<Line>& lines,
    const std::unordered_map<std::string, int>& columns) {
  std::vector<Row> rows;
  rows.reserve(lines.size());
  for (size_t k = 1; k < lines.size(); ++k) {
    Row row{&file, &lines[k], SplitFields(lines[k].text), &columns};
    if (row.fields.size() != columns.size()) {
      return ParseError(row.Where() + std::to_string(row.fields.size()) +
                        " fields, the header has " +
                        std::to_string(columns.size()));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

constexpr std::array<std::string_view, 9> kOdometryRequired = {
    "timestamp", "frame", "x", "y", "z", "qx", "qy", "qz", "qw"};
constexpr std::array<std::string_view, 6> kOdometryOptional = {
    "fx", "fy", "cx", "cy", "distortion_center_x", "distortion_center_y"};

struct OdometryRow {
  Frame frame;
  int line = 0;
};

// A long table written row by row (odometry, IMU) that does not end with a
// newline was most likely cut inside its last row, which may still parse.
Status CheckEndsWithNewline(const fs::path& path, std::string_view text) {
  if (text.empty() || text.back() == '\n') return Ok();
  return ParseError(path.string() +
                    ": does not end with a newline: the last row may be cut "
                    "short (if it is whole, add the newline)");
}

Result<std::vector<OdometryRow>> ReadOdometry(const fs::path& path) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const std::string text, ReadText(path));
  const std::vector<Line> lines = SplitLines(text);
  if (lines.empty()) return ParseError(file + ": empty (no header)");
  GIST_ASSIGN_OR_RETURN(
      const auto columns,
      ParseHeader(file, lines[0], kOdometryRequired, kOdometryOptional));
  const int per_frame = static_cast<int>(columns.contains("fx")) +
                        columns.contains("fy") + columns.contains("cx") +
                        columns.contains("cy");
  if (per_frame != 0 && per_frame != 4) {
    return ParseError(file + ":" + std::to_string(lines[0].number) +
                      ": per-frame intrinsics need all of fx, fy, cx, cy");
  }
  GIST_ASSIGN_OR_RETURN(const std::vector<Row> rows,
                        ParseTable(file, lines, columns));
  if (rows.empty()) return ParseError(file + ": no frames");

  std::vector<OdometryRow> out;
  out.reserve(rows.size());
  std::unordered_set<int> seen_ids;
  for (const Row& row : rows) {
    OdometryRow r;
    r.line = row.line->number;
    Frame& f = r.frame;
    f.index = static_cast<int>(out.size());
    GIST_ASSIGN_OR_RETURN(f.timestamp_s, row.Number("timestamp"));

    const std::string_view id = row.Field("frame");
    int number = 0;
    const auto [ptr, ec] =
        std::from_chars(id.data(), id.data() + id.size(), number);
    if (id.empty() || id.size() > 9 || ec != std::errc() ||
        ptr != id.data() + id.size() || id.front() == '-') {
      return ParseError(row.Where() + "column frame: '" + Printable(id) +
                        "' is not a frame number like 000042");
    }
    if (!seen_ids.insert(number).second) {
      return ParseError(row.Where() + "frame " + std::string(id) +
                        " appears twice");
    }
    f.id = FrameId(number);

    std::array<double, 7> v{};  // x y z qx qy qz qw
    const std::array<std::string, 7> names = {
        "x", "y", "z", "qx", "qy", "qz", "qw"};
    for (size_t c = 0; c < names.size(); ++c) {
      GIST_ASSIGN_OR_RETURN(v[c], row.Number(names[c]));
    }
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // (w, x, y, z)
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      return ParseError(row.Where() + "quaternion norm " + Num(norm) +
                        " is not 1");
    }
    q.normalize();
    f.world_T_camera = Eigen::Isometry3d::Identity();
    f.world_T_camera.linear() = q.toRotationMatrix();
    f.world_T_camera.translation() = Eigen::Vector3d(v[0], v[1], v[2]);

    if (per_frame == 4) {
      const bool all_empty = row.Field("fx").empty() &&
                             row.Field("fy").empty() &&
                             row.Field("cx").empty() && row.Field("cy").empty();
      if (!all_empty) {
        Intrinsics k;
        GIST_ASSIGN_OR_RETURN(k.fx, row.Number("fx"));
        GIST_ASSIGN_OR_RETURN(k.fy, row.Number("fy"));
        GIST_ASSIGN_OR_RETURN(k.cx, row.Number("cx"));
        GIST_ASSIGN_OR_RETURN(k.cy, row.Number("cy"));
        if (k.fx <= 0 || k.fy <= 0) {
          return ParseError(row.Where() + "per-frame fx, fy = " + Num(k.fx) +
                            ", " + Num(k.fy) + ": must be > 0");
        }
        f.rgb_intrinsics = k;  // size set once the RGB size is known
      }
    }
    for (const char* name : {"distortion_center_x", "distortion_center_y"}) {
      if (row.Has(name) && !row.Field(name).empty()) {
        GIST_RETURN_IF_ERROR(row.Number(name));  // numeric when present
      }
    }
    if (!out.empty() && !(f.timestamp_s > out.back().frame.timestamp_s)) {
      return ParseError(row.Where() + "timestamp " +
                        std::string(row.Field("timestamp")) +
                        " is not after the previous row's " +
                        Num(out.back().frame.timestamp_s));
    }
    out.push_back(std::move(r));
  }
  // Last: a parse error in the rows says more than a missing newline.
  GIST_RETURN_IF_ERROR(CheckEndsWithNewline(path, text));
  return out;
}

Result<Eigen::Matrix3d> ReadCameraMatrix(const fs::path& path) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const std::string text, ReadText(path));
  const std::vector<Line> lines = SplitLines(text);
  if (lines.size() != 3) {
    return ParseError(file +
                      ": expected 3 rows \"fx, 0, cx\", \"0, fy, cy\", "
                      "\"0, 0, 1\", got " +
                      std::to_string(lines.size()));
  }
  Eigen::Matrix3d k;
  for (int r = 0; r < 3; ++r) {
    const auto fields = SplitFields(lines[r].text);
    const std::string where =
        file + ":" + std::to_string(lines[r].number) + ": ";
    if (fields.size() != 3) {
      return ParseError(where + "expected 3 numbers, got " +
                        std::to_string(fields.size()));
    }
    for (int c = 0; c < 3; ++c) {
      auto v = ParseNumber(fields[c]);
      if (!v) {
        return ParseError(where + "column " + std::to_string(c + 1) + ": " +
                          v.error().message);
      }
      k(r, c) = *v;
    }
  }
  const std::string where3 =
      file + ":" + std::to_string(lines[2].number) + ": ";
  if (k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1) {
    return ParseError(where3 + "last row must be 0, 0, 1");
  }
  if (k(0, 1) != 0 || k(1, 0) != 0) {
    return ParseError(file +
                      ": skew or off-diagonal terms are not 0 (not a "
                      "pinhole K \"fx, 0, cx\\n0, fy, cy\\n0, 0, 1\")");
  }
  if (k(0, 0) <= 0 || k(1, 1) <= 0) {
    return ParseError(file + ": fx = " + Num(k(0, 0)) +
                      ", fy = " + Num(k(1, 1)) + ": must be > 0");
  }
  return k;
}

constexpr std::array<std::string_view, 7> kImuColumns = {
    "timestamp", "a_x", "a_y", "a_z", "alpha_x", "alpha_y", "alpha_z"};

Result<std::vector<ImuSample>> ReadImu(const fs::path& path) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const std::string text, ReadText(path));
  const std::vector<Line> lines = SplitLines(text);
  if (lines.empty()) return std::vector<ImuSample>{};
  GIST_ASSIGN_OR_RETURN(const auto columns,
                        ParseHeader(file, lines[0], kImuColumns, {}));
  GIST_ASSIGN_OR_RETURN(const std::vector<Row> rows,
                        ParseTable(file, lines, columns));
  std::vector<ImuSample> out;
  out.reserve(rows.size());
  for (const Row& row : rows) {
    ImuSample s;
    GIST_ASSIGN_OR_RETURN(s.timestamp_s, row.Number("timestamp"));
    for (int a = 0; a < 3; ++a) {
      GIST_ASSIGN_OR_RETURN(s.accel_g[a],
                            row.Number(std::string(kImuColumns[1 + a])));
      GIST_ASSIGN_OR_RETURN(s.gyro_rad_s[a],
                            row.Number(std::string(kImuColumns[4 + a])));
    }
    if (!out.empty() && s.timestamp_s < out.back().timestamp_s) {
      return ParseError(row.Where() + "timestamp " + Num(s.timestamp_s) +
                        " is before the previous row's " +
                        Num(out.back().timestamp_s));
    }
    out.push_back(s);
  }
  GIST_RETURN_IF_ERROR(CheckEndsWithNewline(path, text));
  return out;
}

// Names of the regular files in a folder (empty when it does not exist).
std::unordered_set<std::string> ListFiles(const fs::path& dir) {
  std::unordered_set<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    names.insert(it->path().filename().string());
  }
  return names;
}

using io::ImageHeader;
using io::ReadImageHeader;

// The last bytes of a file (at most 64), for the JPEG end-of-image check.
std::string FileTail(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return {};
  const std::streamoff size = in.tellg();
  const std::streamoff n = std::min<std::streamoff>(size, 64);
  std::string tail(static_cast<size_t>(n), '\0');
  in.seekg(size - n);
  in.read(tail.data(), n);
  tail.resize(static_cast<size_t>(in.gcount()));
  return tail;
}

std::string DescribeType(const cv::Mat& m) {
  std::string depth;
  switch (m.depth()) {
    case CV_8U:
      depth = "8-bit";
      break;
    case CV_8S:
      depth = "signed 8-bit";
      break;
    case CV_16U:
      depth = "16-bit";
      break;
    case CV_16S:
      depth = "signed 16-bit";
      break;
    case CV_32S:
      depth = "32-bit integer";
      break;
    case CV_32F:
      depth = "32-bit float";
      break;
    default:
      depth = "64-bit float";
      break;
  }
  return depth + " " + std::to_string(m.channels()) + "-channel";
}

// Loads one image, checking that it exists, decodes and has `width`×`height`
// (checked from the header first, so absurd sizes are never allocated).
// `reduce` (1, 2, 4 or 8) decodes a JPEG at 1/reduce of its size in the DCT
// domain (much faster); other formats decode in full and are resized.
Result<cv::Mat> LoadImage(
    const fs::path& path, int width, int height, int flags, int reduce = 1) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return NotFound(name + ": missing");
  const std::optional<ImageHeader> header = ReadImageHeader(path);
  if (!header) {
    return ParseError(name + ": not a valid " +
                      (path.extension() == ".png" ? "PNG" : "image") +
                      " (corrupt file?)");
  }
  if (header->width != width || header->height != height) {
    return ParseError(name + ": size " +
                      SizeText(header->width, header->height) + ", expected " +
                      SizeText(width, height));
  }
  cv::Mat image;
  const bool jpeg = path.extension() == ".jpg" || path.extension() == ".jpeg";
  if (jpeg) {
    // A JPEG's first bytes and its last two (FF D9, end of image): a cut file
    // is an error here, where libjpeg would only warn and fill it with grey.
    std::string ends = FileTail(path);
    ends.insert(0, "\xFF\xD8");
    if (!io::JpegLooksComplete(ends)) {
      return ParseError(name +
                        ": truncated JPEG (no end-of-image marker at the end "
                        "of the file)");
    }
  }
  if (reduce > 1 && flags == cv::IMREAD_COLOR && jpeg) {
    flags = reduce == 2   ? cv::IMREAD_REDUCED_COLOR_2
            : reduce == 4 ? cv::IMREAD_REDUCED_COLOR_4
                          : cv::IMREAD_REDUCED_COLOR_8;
  }
  try {
    image = cv::imread(path.string(), flags);
  } catch (const cv::Exception& e) {
    return ParseError(name + ": cannot decode: " + e.what());
  }
  if (image.empty()) {
    return ParseError(name + ": cannot decode (corrupt or truncated)");
  }
  if (reduce > 1) {
    const cv::Size want((width + reduce - 1) / reduce,
                        (height + reduce - 1) / reduce);
    if (image.size() != want) {
      if (image.cols != width || image.rows != height) {
        return ParseError(name + ": size " + SizeText(image.cols, image.rows) +
                          ", expected " + SizeText(width, height));
      }
      cv::Mat small;
      cv::resize(image, small, want, 0, 0, cv::INTER_AREA);
      image = small;
    }
    return image;
  }
  if (image.cols != width || image.rows != height) {
    return ParseError(name + ": size " + SizeText(image.cols, image.rows) +
                      ", expected " + SizeText(width, height));
  }
  return image;
}

// The nearest common phone RGB size to twice the principal point.
ImageHeader GuessRgbSize(double cx, double cy) {
  static constexpr std::array<ImageHeader, 4> kCommon = {
      {{1920, 1440}, {1280, 960}, {960, 720}, {640, 480}}};
  const double w = 2 * cx, h = 2 * cy;
  ImageHeader best = kCommon[0];
  double best_error = INFINITY;
  for (const ImageHeader& s : kCommon) {
    const double e = std::max(std::abs(w - s.width) / s.width,
                              std::abs(h - s.height) / s.height);
    if (e < best_error) {
      best_error = e;
      best = s;
    }
  }
  if (best_error <= 0.10) return best;
  return {static_cast<int>(std::lround(w)), static_cast<int>(std::lround(h))};
}

fs::path RgbFramePath(const fs::path& dir, const std::string& id) {
  const fs::path jpg = dir / "rgb" / (id + ".jpg");
  std::error_code ec;
  if (fs::exists(jpg, ec)) return jpg;
  const fs::path png = dir / "rgb" / (id + ".png");
  if (fs::exists(png, ec)) return png;
  return jpg;
}

const char kVideoNotDecodable[] =
    ": cannot decode (OpenCV built without a video backend?)";

#if defined(GIST_CORE_HAS_VIDEOIO)
// Sequential decoder for one rgb.mp4 with a cache of recent frames. Seeking
// can desync frames from poses (§1.2), so a backward request re-opens the file
// and reads forward.
struct VideoDecoder {
  std::mutex mu;
  cv::VideoCapture video;
  int next = 0;  // index of the frame the next read() returns
  std::deque<std::pair<int, cv::Mat>> cache;
};

std::shared_ptr<VideoDecoder> DecoderFor(const fs::path& path) {
  static std::mutex registry_mu;
  static std::deque<std::pair<std::string, std::shared_ptr<VideoDecoder>>>
      registry;
  std::lock_guard lock(registry_mu);
  const std::string key = path.string();
  for (auto& [name, decoder] : registry) {
    if (name == key) return decoder;
  }
  registry.emplace_back(key, std::make_shared<VideoDecoder>());
  if (registry.size() > 4) registry.pop_front();  // a few open files at most
  return registry.back().second;
}

Result<cv::Mat> DecodeVideoFrame(const fs::path& path, int i, int frames) {
  const std::string name = path.string();
  std::shared_ptr<VideoDecoder> d = DecoderFor(path);
  std::lock_guard lock(d->mu);
  for (const auto& [index, image] : d->cache) {
    if (index == i) return image.clone();
  }
  try {
    if (!d->video.isOpened() || i < d->next) {
      d->video.release();
      d->cache.clear();
      d->next = 0;
      // FFmpeg directly: probing every backend (camera SDKs, GStreamer) is slow
      // and leaks in some of them.
      if (!d->video.open(path.string(), cv::CAP_FFMPEG)) {
        return IoError(name + kVideoNotDecodable);
      }
    }
    cv::Mat image;
    while (d->next <= i) {
      if (!d->video.read(image) || image.empty()) {
        d->video.release();  // the next request starts over
        if (i == frames - 1) {
          return NotFound(name + ": frame " + std::to_string(i) +
                          " missing (the video is one frame short, as real "
                          "captures can be)");
        }
        return ParseError(name + ": frame " + std::to_string(i) +
                          " cannot be decoded (the video ends or is corrupt)");
      }
      d->cache.emplace_back(d->next, image.clone());
      if (d->cache.size() > 8) d->cache.pop_front();
      ++d->next;
    }
    return image;
  } catch (const cv::Exception& e) {
    d->video.release();
    return IoError(name + ": cannot decode: " + e.what());
  }
}

std::optional<ImageHeader> VideoSize(const fs::path& path) {
  try {
    cv::VideoCapture video(path.string(), cv::CAP_FFMPEG);
    if (!video.isOpened()) return std::nullopt;
    const int w = static_cast<int>(video.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(video.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (w <= 0 || h <= 0) return std::nullopt;
    return ImageHeader{w, h};
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
}
#else
Result<cv::Mat> DecodeVideoFrame(const fs::path& path, int, int) {
  return IoError(path.string() + kVideoNotDecodable +
                 " (gist_core was compiled without opencv_videoio)");
}
std::optional<ImageHeader> VideoSize(const fs::path&) { return std::nullopt; }
#endif

}  // namespace

Result<Capture> Capture::Open(const fs::path& dir) {
  std::error_code ec;
  GIST_RETURN_IF_ERROR(io::CheckFolder(dir, "capture folder"));
  const fs::path odometry_path = dir / "odometry.csv";
  const fs::path camera_path = dir / "camera_matrix.csv";
  const fs::path depth_dir = dir / "depth";
  for (const fs::path& p : {odometry_path, camera_path}) {
    if (!fs::is_regular_file(p, ec)) {
      return NotFound(p.string() +
                      ": missing (a capture needs odometry.csv, "
                      "camera_matrix.csv and depth/)");
    }
  }
  if (!fs::is_directory(depth_dir, ec)) {
    return NotFound(depth_dir.string() +
                    ": missing (a capture needs odometry.csv, "
                    "camera_matrix.csv and depth/)");
  }

  Capture c;
  c.dir_ = dir;
  GIST_ASSIGN_OR_RETURN(const Eigen::Matrix3d k, ReadCameraMatrix(camera_path));
  GIST_ASSIGN_OR_RETURN(std::vector<OdometryRow> rows,
                        ReadOdometry(odometry_path));
  const int n = static_cast<int>(rows.size());

  // Every frame's files, checked against one listing per folder.
  const auto depth_files = ListFiles(depth_dir);
  for (const OdometryRow& r : rows) {
    const std::string& id = r.frame.id;
    if (!depth_files.contains(id + ".png")) {
      std::string hint;
      if (depth_files.contains(id + ".npy")) {
        hint = "; legacy .npy depth is not supported, convert it to 16-bit PNG";
      }
      return NotFound((depth_dir / (id + ".png")).string() + ": missing (" +
                      odometry_path.string() + ":" + std::to_string(r.line) +
                      " names frame " + id + hint + ")");
    }
  }
  const fs::path confidence_dir = dir / "confidence";
  c.has_confidence_ = fs::is_directory(confidence_dir, ec);
  if (c.has_confidence_) {
    const auto files = ListFiles(confidence_dir);
    for (const OdometryRow& r : rows) {
      if (!files.contains(r.frame.id + ".png")) {
        return NotFound((confidence_dir / (r.frame.id + ".png")).string() +
                        ": missing (confidence/ exists, so every frame needs "
                        "one)");
      }
    }
  }
  const fs::path rgb_dir = dir / "rgb";
  const fs::path video_path = dir / "rgb.mp4";
  std::optional<ImageHeader> rgb_size;
  if (fs::is_directory(rgb_dir, ec)) {
    c.has_rgb_ = true;
    const auto files = ListFiles(rgb_dir);
    for (int i = 0; i < n; ++i) {
      const std::string& id = rows[i].frame.id;
      if (files.contains(id + ".jpg") || files.contains(id + ".png")) continue;
      if (i == n - 1 && n > 1) break;  // RGB may be one frame short
      return NotFound((rgb_dir / (id + ".jpg")).string() +
                      ": missing (RGB may lack only the last frame)");
    }
    const fs::path first = RgbFramePath(dir, rows[0].frame.id);
    rgb_size = ReadImageHeader(first);
    if (!rgb_size) {
      return ParseError(first.string() + ": not a valid image (corrupt file?)");
    }
  } else if (fs::is_regular_file(video_path, ec)) {
    c.has_rgb_ = true;
    c.has_rgb_video_ = true;
    rgb_size = VideoSize(video_path);  // nullopt: LoadRgb will say why
  }
  if (!rgb_size) rgb_size = GuessRgbSize(k(0, 2), k(1, 2));
  if (rgb_size->width <= 0 || rgb_size->height <= 0 ||
      rgb_size->width > kMaxImageSide || rgb_size->height > kMaxImageSide) {
    return ParseError(dir.string() + ": RGB size " +
                      SizeText(rgb_size->width, rgb_size->height) +
                      " is not a camera image size");
  }

  Intrinsics& rgb_k = c.rgb_intrinsics_;
  rgb_k.fx = k(0, 0);
  rgb_k.fy = k(1, 1);
  rgb_k.cx = k(0, 2);
  rgb_k.cy = k(1, 2);
  rgb_k.width = rgb_size->width;
  rgb_k.height = rgb_size->height;
  const auto inside = [&](const Intrinsics& ki) {
    return ki.cx >= 0 && ki.cx < ki.width && ki.cy >= 0 && ki.cy < ki.height;
  };
  // fx, fy in [0.05, 100] × the image width: a horizontal field of view
  // between about 1° and 170°. Beyond it the intrinsics are garbage (fx =
  // 1e-300 would otherwise surface as a failed floor estimate).
  const auto focal_error = [&](const Intrinsics& ki) -> std::string {
    const double lo = 0.05 * ki.width, hi = 100.0 * ki.width;
    if (ki.fx >= lo && ki.fx <= hi && ki.fy >= lo && ki.fy <= hi) return {};
    return "fx = " + Num(ki.fx) + ", fy = " + Num(ki.fy) +
           ": not focal lengths of a " + SizeText(ki.width, ki.height) +
           " camera (a field of view of 1° to 170° needs both in [" + Num(lo) +
           ", " + Num(hi) + "] pixels)";
  };
  if (const std::string e = focal_error(rgb_k); !e.empty())
    return ParseError(camera_path.string() + ": " + e);
  if (!inside(rgb_k)) {
    return ParseError(camera_path.string() + ": principal point (" +
                      Num(rgb_k.cx) + ", " + Num(rgb_k.cy) +
                      ") is outside the " +
                      SizeText(rgb_k.width, rgb_k.height) + " RGB image");
  }
  for (OdometryRow& r : rows) {
    if (!r.frame.rgb_intrinsics) continue;
    r.frame.rgb_intrinsics->width = rgb_k.width;
    r.frame.rgb_intrinsics->height = rgb_k.height;
    if (const std::string e = focal_error(*r.frame.rgb_intrinsics);
        !e.empty()) {
      return ParseError(odometry_path.string() + ":" + std::to_string(r.line) +
                        ": " + e);
    }
    if (!inside(*r.frame.rgb_intrinsics)) {
      return ParseError(odometry_path.string() + ":" + std::to_string(r.line) +
                        ": principal point (" +
                        Num(r.frame.rgb_intrinsics->cx) + ", " +
                        Num(r.frame.rgb_intrinsics->cy) + ") is outside the " +
                        SizeText(rgb_k.width, rgb_k.height) + " RGB image");
    }
  }

  const fs::path first_depth = depth_dir / (rows[0].frame.id + ".png");
  const std::optional<ImageHeader> depth_size = ReadImageHeader(first_depth);
  if (!depth_size) {
    return ParseError(first_depth.string() +
                      ": not a valid PNG (corrupt file?)");
  }
  const double rgb_aspect = static_cast<double>(rgb_k.width) / rgb_k.height;
  const double depth_aspect =
      static_cast<double>(depth_size->width) / std::max(1, depth_size->height);
  if (depth_size->width > kMaxDepthSide || depth_size->height > kMaxDepthSide) {
    return ParseError(first_depth.string() + ": size " +
                      SizeText(depth_size->width, depth_size->height) +
                      " is not a depth map's (sides up to " +
                      std::to_string(kMaxDepthSide) + " pixels)");
  }
  if (depth_size->width <= 0 || depth_size->height <= 0 ||
      std::abs(depth_aspect / rgb_aspect - 1) > 0.01) {
    return ParseError(first_depth.string() + ": size " +
                      SizeText(depth_size->width, depth_size->height) +
                      " does not have the aspect ratio of the " +
                      SizeText(rgb_k.width, rgb_k.height) + " RGB image");
  }
  c.depth_intrinsics_ = rgb_k.Scaled(depth_size->width, depth_size->height);

  const fs::path imu_path = dir / "imu.csv";
  if (fs::is_regular_file(imu_path, ec)) {
    GIST_ASSIGN_OR_RETURN(c.imu_, ReadImu(imu_path));
  }
  c.frames_.reserve(rows.size());
  for (OdometryRow& r : rows) c.frames_.push_back(std::move(r.frame));
  return c;
}

namespace {
Status CheckIndex(int i, int size) {
  if (i < 0 || i >= size) {
    return InvalidArgument("frame " + std::to_string(i) + " out of range [0, " +
                           std::to_string(size) + ")");
  }
  return Ok();
}
}  // namespace

Result<Capture> Capture::WithPoses(
    const std::vector<Eigen::Isometry3d>& poses) const {
  if (poses.size() != frames_.size()) {
    return InvalidArgument(dir_.string() + ": " + std::to_string(poses.size()) +
                           " poses for " + std::to_string(frames_.size()) +
                           " frames");
  }
  Capture out = *this;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (!poses[i].matrix().allFinite()) {
      return InvalidArgument(dir_.string() + ": pose of frame " +
                             frames_[i].id + " is not finite");
    }
    out.frames_[i].world_T_camera = poses[i];
  }
  return out;
}

Result<cv::Mat> Capture::LoadDepth(int i) const {
  GIST_RETURN_IF_ERROR(CheckIndex(i, size()));
  const fs::path path = dir_ / "depth" / (frames_[i].id + ".png");
  GIST_ASSIGN_OR_RETURN(cv::Mat depth,
                        LoadImage(path,
                                  depth_intrinsics_.width,
                                  depth_intrinsics_.height,
                                  cv::IMREAD_UNCHANGED));
  if (depth.type() != CV_16UC1) {
    return ParseError(path.string() + ": expected 16-bit single-channel, got " +
                      DescribeType(depth));
  }
  return depth;
}

Result<cv::Mat> Capture::LoadConfidence(int i) const {
  GIST_RETURN_IF_ERROR(CheckIndex(i, size()));
  if (!has_confidence_) {
    return cv::Mat(depth_intrinsics_.height,
                   depth_intrinsics_.width,
                   CV_8UC1,
                   cv::Scalar(2));
  }
  const fs::path path = dir_ / "confidence" / (frames_[i].id + ".png");
  GIST_ASSIGN_OR_RETURN(cv::Mat confidence,
                        LoadImage(path,
                                  depth_intrinsics_.width,
                                  depth_intrinsics_.height,
                                  cv::IMREAD_UNCHANGED));
  if (confidence.type() != CV_8UC1) {
    return ParseError(path.string() + ": expected 8-bit single-channel, got " +
                      DescribeType(confidence));
  }
  for (int v = 0; v < confidence.rows; ++v) {
    const uint8_t* row = confidence.ptr<uint8_t>(v);
    for (int u = 0; u < confidence.cols; ++u) {
      if (row[u] > 2) {
        const bool polycam = row[u] == 127 || row[u] == 255;
        return ParseError(path.string() + ": value " + std::to_string(row[u]) +
                          " at (" + std::to_string(u) + ", " +
                          std::to_string(v) + ") is not in {0, 1, 2}" +
                          (polycam ? " (Polycam-style 0/127/255?)" : ""));
      }
    }
  }
  return confidence;
}

Result<cv::Mat> Capture::LoadRgb(int i) const { return LoadRgb(i, 1); }

Result<cv::Mat> Capture::LoadRgb(int i, int reduce) const {
  GIST_RETURN_IF_ERROR(CheckIndex(i, size()));
  if (reduce != 1 && reduce != 2 && reduce != 4 && reduce != 8) {
    return InvalidArgument("LoadRgb: reduce = " + std::to_string(reduce) +
                           ": must be 1, 2, 4 or 8");
  }
  if (!has_rgb_) {
    return FailedPrecondition(
        dir_.string() + ": capture has no RGB (neither rgb/ nor rgb.mp4)");
  }
  cv::Mat rgb;
  std::string name;
  if (has_rgb_video_) {
    name = (dir_ / "rgb.mp4").string() + ": frame " + std::to_string(i);
    GIST_ASSIGN_OR_RETURN(rgb, DecodeVideoFrame(dir_ / "rgb.mp4", i, size()));
    if (reduce > 1 && rgb.cols == rgb_intrinsics_.width &&
        rgb.rows == rgb_intrinsics_.height) {
      cv::Mat small;
      cv::resize(rgb,
                 small,
                 cv::Size((rgb.cols + reduce - 1) / reduce,
                          (rgb.rows + reduce - 1) / reduce),
                 0,
                 0,
                 cv::INTER_AREA);
      rgb = small;
    }
  } else {
    const fs::path path = RgbFramePath(dir_, frames_[i].id);
    name = path.string();
    std::error_code ec;
    if (!fs::exists(path, ec) && i == size() - 1) {
      return NotFound(name +
                      ": missing (RGB is one frame short, as real "
                      "captures can be)");
    }
    GIST_ASSIGN_OR_RETURN(rgb,
                          LoadImage(path,
                                    rgb_intrinsics_.width,
                                    rgb_intrinsics_.height,
                                    cv::IMREAD_COLOR,
                                    reduce));
  }
  if (rgb.type() != CV_8UC3) {
    return ParseError(name + ": expected 8-bit 3-channel, got " +
                      DescribeType(rgb));
  }
  const int want_w = (rgb_intrinsics_.width + reduce - 1) / reduce;
  const int want_h = (rgb_intrinsics_.height + reduce - 1) / reduce;
  if (rgb.cols != want_w || rgb.rows != want_h) {
    return ParseError(name + ": size " + SizeText(rgb.cols, rgb.rows) +
                      ", expected " +
                      SizeText(rgb_intrinsics_.width, rgb_intrinsics_.height));
  }
  return rgb;
}

}  // namespace gist::capture
