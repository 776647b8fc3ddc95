#include "gist/common/json_reader.h"

#include <sstream>
#include <vector>

#include "gist/io/bounded_read.h"

namespace gist {

namespace {

// Where the parser is: one frame per open object or array, for the
// duplicate-key check and its message ("graph.nodes[].id").
struct OpenValue {
  bool object = false;
  std::string path;
  std::string last_key;
  std::set<std::string, std::less<>> keys;
};

std::string ChildPath(const std::vector<OpenValue>& open) {
  if (open.empty()) return {};
  const OpenValue& top = open.back();
  if (!top.object) return top.path + "[]";
  return top.path.empty() ? top.last_key : top.path + "." + top.last_key;
}

}  // namespace

Result<nlohmann::json> ParseJson(std::string_view text,
                                 std::string_view source) {
  // nlohmann keeps the last of two equal keys in an object; here a repeated
  // key is an error, since one of the two values would be silently lost.
  std::vector<OpenValue> open;
  std::string duplicate;
  const nlohmann::json::parser_callback_t check_keys =
      [&](int /*depth*/,
          nlohmann::json::parse_event_t event,
          nlohmann::json& parsed) {
        using Event = nlohmann::json::parse_event_t;
        switch (event) {
          case Event::object_start:
          case Event::array_start: {
            OpenValue v;
            v.object = event == Event::object_start;
            v.path = ChildPath(open);
            open.push_back(std::move(v));
            break;
          }
          case Event::object_end:
          case Event::array_end:
            if (!open.empty()) open.pop_back();
            break;
          case Event::key: {
            if (open.empty() || !parsed.is_string()) break;
            OpenValue& top = open.back();
            top.last_key = parsed.get<std::string>();
            if (!top.keys.insert(top.last_key).second && duplicate.empty())
              duplicate = ChildPath(open);
            break;
          }
          case Event::value:
            break;
        }
        return true;
      };
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text.begin(), text.end(), check_keys);
  } catch (const nlohmann::json::exception& e) {
    // nlohmann's message is "[json.exception.parse_error.101] parse error at
    // line 3, column 5: ..."; keep the part after the bracketed id. Not only
    // parse_error: a number too large for a double is out_of_range.406.
    std::string what = e.what();
    if (auto pos = what.find("] "); pos != std::string::npos)
      what = what.substr(pos + 2);
    return ParseError(std::string(source) + ": malformed JSON: " + what);
  }
  if (!duplicate.empty()) {
    return ParseError(std::string(source) + ": the key \"" + duplicate +
                      "\" appears twice in one object (one value would be "
                      "lost)");
  }
  return doc;
}

Result<nlohmann::json> ReadJsonFile(const std::string& path,
                                    uint64_t max_bytes) {
  GIST_ASSIGN_OR_RETURN(const std::string text,
                        io::ReadFileBounded(path, max_bytes, "a JSON file"));
  return ParseJson(text, path);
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
