#include "gist/map/occupancy_grid.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"

namespace gist::map {
namespace fs = std::filesystem;

namespace {
constexpr uint8_t kPgmFree = 254;
constexpr uint8_t kPgmOccupied = 0;
constexpr uint8_t kPgmUnknown = 205;
}  // namespace

OccupancyGrid::OccupancyGrid(int width,
                             int height,
                             double resolution_m,
                             Eigen::Vector2d origin_m,
                             Cell fill)
    : width_(width),
      height_(height),
      resolution_m_(resolution_m),
      origin_m_(origin_m) {
  GIST_CHECK(width > 0 && height > 0, "OccupancyGrid size must be positive");
  GIST_CHECK(resolution_m > 0, "OccupancyGrid resolution must be positive");
  cells_.assign(static_cast<size_t>(width) * static_cast<size_t>(height), fill);
}

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p_map) const {
  const Eigen::Vector2d q = (p_map - origin_m_) / resolution_m_;
  return {static_cast<int>(std::floor(q.x())),
          static_cast<int>(std::floor(q.y()))};
}

Eigen::Vector2d OccupancyGrid::CenterOf(int col, int row) const {
  return origin_m_ + resolution_m_ * Eigen::Vector2d(col + 0.5, row + 0.5);
}

void OccupancyGrid::FillBox(const Eigen::Vector2d& lo,
                            const Eigen::Vector2d& hi,
                            Cell value) {
  const double r = resolution_m_;
  const int c0 = std::max(
      0, static_cast<int>(std::ceil((lo.x() - origin_m_.x()) / r - 0.5)));
  const int r0 = std::max(
      0, static_cast<int>(std::ceil((lo.y() - origin_m_.y()) / r - 0.5)));
  const int c1 = std::min(
      width_ - 1,
      static_cast<int>(std::floor((hi.x() - origin_m_.x()) / r - 0.5)));
  const int r1 = std::min(
      height_ - 1,
      static_cast<int>(std::floor((hi.y() - origin_m_.y()) / r - 0.5)));
  for (int row = r0; row <= r1; ++row) {
    for (int col = c0; col <= c1; ++col) cells_[Index(col, row)] = value;
  }
}

int64_t OccupancyGrid::Count(Cell value) const {
  return std::count(cells_.begin(), cells_.end(), value);
}

cv::Mat OccupancyGrid::ToImage() const {
  cv::Mat image(height_, width_, CV_8UC1);
  for (int row = 0; row < height_; ++row) {
    uint8_t* out = image.ptr<uint8_t>(height_ - 1 - row);
    for (int col = 0; col < width_; ++col) {
      switch (at(col, row)) {
        case Cell::kFree:
          out[col] = kPgmFree;
          break;
        case Cell::kOccupied:
          out[col] = kPgmOccupied;
          break;
        case Cell::kUnknown:
          out[col] = kPgmUnknown;
          break;
      }
    }
  }
  return image;
}

Status WriteRosMap(const OccupancyGrid& grid,
                   const fs::path& folder,
                   const std::string& stem) {
  GIST_RETURN_IF_ERROR(
      io::WriteImageAtomic(folder / (stem + ".pgm"), grid.ToImage()));
  std::ostringstream yaml;
  yaml << std::setprecision(10);
  yaml << "image: " << stem << ".pgm\n"
       << "mode: trinary\n"
       << "resolution: " << grid.resolution_m() << "\n"
       << "origin: [" << grid.origin_m().x() << ", " << grid.origin_m().y()
       << ", 0.0]\n"
       << "negate: 0\n"
       << "occupied_thresh: 0.65\n"
       // 0.196, not nav2's 0.25: with 0.25 a reader would take 205 (occ 0.196)
       // as free.
       << "free_thresh: 0.196\n";
  return io::WriteFileAtomic(folder / (stem + ".yaml"), yaml.str());
}

namespace {

// The map_server YAML is flat "key: value"; this reads exactly that subset.
Result<std::map<std::string, std::string>> ReadFlatYaml(const fs::path& path) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, 1 << 20, "a map_server YAML file"));
  std::istringstream in(text);
  std::map<std::string, std::string> values;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (auto hash = line.find('#'); hash != std::string::npos)
      line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto colon = line.find(':');
    if (colon == std::string::npos) {
      return ParseError(path.string() + ":" + std::to_string(line_no) +
                        ": expected 'key: value'");
    }
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t\r\"'"));
      s.erase(s.find_last_not_of(" \t\r\"'") + 1);
      return s;
    };
    values[trim(line.substr(0, colon))] = trim(line.substr(colon + 1));
  }
  return values;
}

}  // namespace

Result<OccupancyGrid> ReadRosMap(const fs::path& yaml_path,
                                 const RosMapReadOptions& options) {
  GIST_ASSIGN_OR_RETURN(auto values, ReadFlatYaml(yaml_path));
  const std::string where = yaml_path.string();
  for (const char* key : {"image",
                          "resolution",
                          "origin",
                          "negate",
                          "occupied_thresh",
                          "free_thresh"}) {
    if (!values.contains(key))
      return ParseError(where + ": required key '" + key + "' is missing");
  }
  if (values.contains("mode") && values["mode"] != "trinary") {
    return InvalidArgument(where + ": mode '" + values["mode"] +
                           "' is not supported (only trinary)");
  }
  double resolution = 0, ox = 0, oy = 0, oyaw = 0, occ_thresh = 0,
         free_thresh = 0;
  int negate = 0;
  try {
    resolution = std::stod(values["resolution"]);
    occ_thresh = std::stod(values["occupied_thresh"]);
    free_thresh = std::stod(values["free_thresh"]);
    negate = (values["negate"] == "true" || values["negate"] == "1") ? 1 : 0;
    std::string origin = values["origin"];
    std::replace_if(
        origin.begin(),
        origin.end(),
        [](char c) { return c == '[' || c == ']' || c == ','; },
        ' ');
    std::istringstream os(origin);
    if (!(os >> ox >> oy >> oyaw)) throw std::invalid_argument("origin");
  } catch (const std::exception&) {
    return ParseError(
        where +
        ": resolution, origin [x, y, yaw] and thresholds must be numbers");
  }
  if (!(resolution > 0) || !std::isfinite(resolution)) {
    return InvalidArgument(where + ": resolution must be > 0");
  }
  fs::path image_path = values["image"];
  if (image_path.is_relative())
    image_path = yaml_path.parent_path() / image_path;
  const std::string image_name = image_path.string();
  GIST_RETURN_IF_ERROR(io::CheckRegularFile(image_path));
  const std::optional<io::ImageHeader> header = io::ReadImageHeader(image_path);
  if (!header) {
    return ParseError(image_name +
                      ": not a PGM or PNG image (corrupt or truncated header)");
  }
  if (header->width < 1 || header->height < 1 ||
      header->width > options.max_side || header->height > options.max_side) {
    return InvalidArgument(StrFormat(
        "%s: the header says %d × %d pixels: a map's sides must be in [1, %d]",
        image_name.c_str(),
        header->width,
        header->height,
        options.max_side));
  }
  cv::Mat image;
  try {
    image = cv::imread(image_name, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return ParseError(image_name + ": cannot decode: " + e.what());
  }
  if (image.empty())
    return ParseError(image_name + ": cannot decode (corrupt or truncated)");
  OccupancyGrid grid(image.cols, image.rows, resolution, {ox, oy});
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* in = image.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      if (options.gist_values_only && in[x] != kPgmFree &&
          in[x] != kPgmUnknown && in[x] != kPgmOccupied) {
        return ParseError(StrFormat(
            "%s: pixel (%d, %d) is %d: a gist map holds only %d (free), %d "
            "(unknown) and %d (occupied)",
            image_name.c_str(),
            x,
            y,
            in[x],
            kPgmFree,
            kPgmUnknown,
            kPgmOccupied));
      }
      const double shade = in[x] / 255.0;
      const double occ = negate ? shade : 1.0 - shade;
      Cell c = Cell::kUnknown;
      if (occ > occ_thresh)
        c = Cell::kOccupied;
      else if (occ < free_thresh)
        c = Cell::kFree;
      grid.set(x, image.rows - 1 - y, c);
    }
  }
  return grid;
}

}  // namespace gist::map
