#include "gist/io/bounded_read.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>
#include <system_error>

namespace gist::io {

namespace fs = std::filesystem;

Status CheckRegularFile(const fs::path& path) {
  const std::string name = path.string();
  if (name.empty()) return InvalidArgument("an empty path names no file");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec) {
    if (ec.value() == ELOOP) {
      return InvalidArgument(name +
                             ": a symlink loop (too many levels of "
                             "symbolic links)");
    }
    if (ec.value() == ENOENT || ec.value() == ENOTDIR)
      return NotFound(name + ": no such file");
    return IoError(name + ": cannot read: " + ec.message());
  }
  if (fs::is_directory(st)) {
    return InvalidArgument(name + ": is a folder, not a file");
  }
  if (!fs::exists(st)) return NotFound(name + ": no such file");
  if (!fs::is_regular_file(st)) {
    return InvalidArgument(name +
                           ": not a regular file (a device, pipe or socket)");
  }
  return Ok();
}

Status CheckFolder(const fs::path& path, std::string_view what) {
  const std::string name = path.string();
  const std::string kind(what);
  if (name.empty()) return InvalidArgument("an empty path names no " + kind);
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec.value() == ELOOP) {
    return InvalidArgument(name +
                           ": a symlink loop (too many levels of "
                           "symbolic links), not a " +
                           kind);
  }
  if (ec || !fs::exists(st))
    return NotFound(name + ": " + kind + " does not exist");
  if (!fs::is_directory(st)) {
    return InvalidArgument(name + ": is a file, not a " + kind);
  }
  return Ok();
}

Result<std::string> ReadFileBounded(const fs::path& path,
                                    uint64_t max_bytes,
                                    std::string_view what) {
  GIST_RETURN_IF_ERROR(CheckRegularFile(path));
  const std::string name = path.string();
  std::error_code ec;
  const uintmax_t bytes = fs::file_size(path, ec);
  if (ec) return IoError(name + ": cannot read: " + ec.message());
  if (bytes > max_bytes) {
    return InvalidArgument(name + ": " + std::to_string(bytes) +
                           " bytes is too large for " + std::string(what) +
                           " (the limit is " + std::to_string(max_bytes) +
                           " bytes)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(name + ": cannot open for reading");
  std::string data(static_cast<size_t>(bytes), '\0');
  in.read(data.data(), static_cast<std::streamsize>(bytes));
  if (in.gcount() != static_cast<std::streamsize>(bytes)) {
    return IoError(name + ": read failed (the file changed while read?)");
  }
  return data;
}

namespace {

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
         (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

int ClampSide(uint64_t v) {
  return static_cast<int>(std::min<uint64_t>(v, INT32_MAX));
}

std::optional<ImageHeader> PngHeader(const unsigned char* b, size_t n) {
  if (n < 24) return std::nullopt;
  if (std::memcmp(b + 12, "IHDR", 4) != 0) return std::nullopt;
  return ImageHeader{ClampSide(BigEndian32(b + 16)),
                     ClampSide(BigEndian32(b + 20))};
}

std::optional<ImageHeader> JpegHeader(const unsigned char* b, size_t n) {
  size_t p = 2;
  while (p + 4 <= n) {
    if (b[p] != 0xFF) return std::nullopt;
    const unsigned char m = b[p + 1];
    if (m == 0xFF) {  // fill byte
      ++p;
      continue;
    }
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // no length
      p += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) return std::nullopt;  // no SOF before data
    const size_t len = (size_t{b[p + 2]} << 8) | b[p + 3];
    if (len < 2) return std::nullopt;
    const bool sof =
        m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (p + 9 > n) return std::nullopt;
      const int h = (b[p + 5] << 8) | b[p + 6];
      const int w = (b[p + 7] << 8) | b[p + 8];
      return ImageHeader{w, h};
    }
    p += 2 + len;
  }
  return std::nullopt;
}

// "P5" or "P2", whitespace and '#' comments, then width, height and maxval.
std::optional<ImageHeader> PgmHeader(const unsigned char* b, size_t n) {
  size_t p = 2;
  uint64_t fields[3] = {0, 0, 0};
  for (uint64_t& field : fields) {
    while (p < n && (std::isspace(b[p]) || b[p] == '#')) {
      if (b[p] == '#') {
        while (p < n && b[p] != '\n') ++p;
      } else {
        ++p;
      }
    }
    if (p >= n || !std::isdigit(b[p])) return std::nullopt;
    int digits = 0;
    while (p < n && std::isdigit(b[p])) {
      if (++digits > 10) return std::nullopt;
      field = field * 10 + static_cast<uint64_t>(b[p] - '0');
      ++p;
    }
  }
  if (fields[2] == 0 || fields[2] > 65535) return std::nullopt;
  return ImageHeader{ClampSide(fields[0]), ClampSide(fields[1])};
}

}  // namespace

std::optional<ImageHeader> ImageHeaderOf(std::string_view bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  static constexpr unsigned char kPng[8] = {
      0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (n >= 8 && std::memcmp(b, kPng, 8) == 0) return PngHeader(b, n);
  if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) return JpegHeader(b, n);
  if (n >= 3 && b[0] == 'P' && (b[1] == '5' || b[1] == '2'))
    return PgmHeader(b, n);
  return std::nullopt;
}

std::optional<ImageHeader> ReadImageHeader(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  // JPEG APPn segments (EXIF, ICC) come before the SOF: read up to 1 MiB.
  std::string b(1 << 20, '\0');
  in.read(b.data(), static_cast<std::streamsize>(b.size()));
  b.resize(static_cast<size_t>(in.gcount()));
  return ImageHeaderOf(b);
}

bool JpegLooksComplete(std::string_view bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  size_t n = bytes.size();
  if (n < 2 || b[0] != 0xFF || b[1] != 0xD8) return true;
  while (n > 2 && b[n - 1] == 0x00) --n;
  return n >= 4 && b[n - 2] == 0xFF && b[n - 1] == 0xD9;
}

}  // namespace gist::io
