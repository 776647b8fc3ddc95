// Reading files whose size and shape are checked before they are trusted.
//
// Every file the project reads is capped in size before a byte is read, and an
// image's header is read (a few bytes) before it is decoded, so a 3 GB
// "map.json" or a PNG that claims 32000 × 24000 pixels is a one-line error, not
// gigabytes of memory:
//
//   GIST_ASSIGN_OR_RETURN(std::string text,
//                         ReadFileBounded(path, 16 << 20, "store spec"));
//   if (auto h = ReadImageHeader(png); !h || h->width > 20000) ...
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "gist/common/status.h"

namespace gist::io {

// The cap on a model file (ONNX detectors, embedders and text encoders):
// larger than any model that runs on a CPU here.
inline constexpr uint64_t kMaxModelBytes = uint64_t{4} << 30;

// Why `path` cannot be read as a regular file, or Ok: it does not exist, it is
// a folder, a symlink loop, a device or pipe. Errors name the path.
Status CheckRegularFile(const std::filesystem::path& path);

// Why `path` cannot be opened as a folder of `what` ("capture folder"), or
// Ok: it does not exist, it is a file, a symlink loop.
Status CheckFolder(const std::filesystem::path& path, std::string_view what);

// The whole file, when it is a regular file of at most `max_bytes`; else an
// error naming the path, its size, `what` it should be and the limit.
Result<std::string> ReadFileBounded(const std::filesystem::path& path,
                                    uint64_t max_bytes,
                                    std::string_view what);

struct ImageHeader {
  int width = 0;
  int height = 0;
};

// Width and height from a PNG IHDR, a JPEG SOF marker or a binary/ASCII PGM
// header, without decoding; nullopt when the bytes are none of these (corrupt,
// truncated, or another format). Sides beyond 2^31 − 1 are clamped.
std::optional<ImageHeader> ImageHeaderOf(std::string_view bytes);
std::optional<ImageHeader> ReadImageHeader(const std::filesystem::path& path);

// False when a JPEG's last bytes are not the end-of-image marker (FF D9),
// trailing zero padding aside: the file was cut short, and libjpeg would only
// warn and return a partly grey image. True for anything that is not a JPEG.
bool JpegLooksComplete(std::string_view bytes);

}  // namespace gist::io
