#include "gist/common/json_reader.h"

#include <fstream>
#include <sstream>

namespace gist {

Result<nlohmann::json> ParseJson(std::string_view text,
                                 std::string_view source) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    // nlohmann's message is "[json.exception.parse_error.101] parse error at
    // line 3, column 5: ..."; keep the part after the bracketed id. Not only
    // parse_error: a number too large for a double is out_of_range.406.
    std::string what = e.what();
    if (auto pos = what.find("] "); pos != std::string::npos)
      what = what.substr(pos + 2);
    return ParseError(std::string(source) + ": malformed JSON: " + what);
  }
}

Result<nlohmann::json> ReadJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound(path + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return IoError(path + ": read failed");
  return ParseJson(text.str(), path);
}

JsonReader::JsonReader(const nlohmann::json& json, std::string path)
    : json_(json), path_(std::move(path)) {
  if (!json_.is_object()) {
    error_ = Error{ErrorCode::kInvalidArgument,
                   (path_.empty() ? std::string("document") : path_) +
                       ": must be a JSON object"};
  }
}

std::string JsonReader::FieldPath(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

const nlohmann::json& JsonReader::Object(std::string_view key) {
  static const nlohmann::json kEmpty = nlohmann::json::object();
  if (error_ || !json_.is_object()) return kEmpty;
  seen_.emplace(key);
  auto it = json_.find(key);
  if (it == json_.end()) return kEmpty;
  if (!it->is_object()) {
    Fail(key, "must be a JSON object");
    return kEmpty;
  }
  return *it;
}

void JsonReader::Fail(std::string_view key, std::string_view what) {
  if (error_) return;
  error_ = Error{ErrorCode::kInvalidArgument,
                 FieldPath(key) + ": " + std::string(what)};
}

void JsonReader::CheckRange(std::string_view key,
                            double value,
                            double lo,
                            double hi) {
  if (error_) return;
  if (!(value >= lo && value <= hi)) {
    std::ostringstream msg;
    msg << FieldPath(key) << " = " << value << ": must be in [" << lo << ", "
        << hi << "]";
    error_ = Error{ErrorCode::kInvalidArgument, msg.str()};
  }
}

Status JsonReader::Finish() {
  if (error_) return std::unexpected(*error_);
  for (auto it = json_.begin(); it != json_.end(); ++it) {
    if (!seen_.contains(it.key())) {
      return InvalidArgument(FieldPath(it.key()) + ": unknown key");
    }
  }
  return Ok();
}

}  // namespace gist
