#include "gist/common/json_override.h"

#include <string>

namespace gist {

Status ApplyOverride(nlohmann::json& config, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return InvalidArgument("--set " + std::string(assignment) +
                           ": expected key=value");
  }
  const std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  nlohmann::json value;
  // Not JSON, or a number too large for a double (out_of_range.406, not a
  // parse_error): the text as a string.
  try {
    value = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    value = text;
  }
  nlohmann::json* node = &config;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(
        start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty())
      return InvalidArgument("--set " + key + ": empty key component");
    if (!node->is_object()) {
      return InvalidArgument("--set " + key + ": '" +
                             key.substr(0, start ? start - 1 : 0) +
                             "' is not an object");
    }
    if (dot == std::string::npos) {
      (*node)[part] = value;
      return Ok();
    }
    node = &(*node)[part];
    if (node->is_null()) *node = nlohmann::json::object();
    start = dot + 1;
  }
}

}  // namespace gist
