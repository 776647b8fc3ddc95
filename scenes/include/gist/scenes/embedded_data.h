// The data in scenes/data (presets, catalogue sources, zones, scenarios),
// compiled into the binary so that `gist` runs from anywhere.
//
//   auto text = EmbeddedFile("presets/paper-grocery.json");  // std::nullopt if
//   absent
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gist::scenes {

// The bytes of scenes/data/<path>, or nullopt.
std::optional<std::string_view> EmbeddedFile(std::string_view path);
// Every embedded path, sorted.
std::vector<std::string> EmbeddedFiles();

}  // namespace gist::scenes
