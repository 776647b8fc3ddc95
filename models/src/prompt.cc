#include "gist/models/prompt.h"

#include "gist/common/json_reader.h"
#include "gist/scenes/embedded_data.h"

namespace gist::models {

Result<std::string> Prompt::Fill(
    const std::string& text,
    const std::map<std::string, std::string>& values) const {
  std::string out;
  size_t i = 0;
  while (i < text.size()) {
    const size_t open = text.find("{{", i);
    if (open == std::string::npos) {
      out += text.substr(i);
      break;
    }
    const size_t close = text.find("}}", open + 2);
    if (close == std::string::npos)
      return ParseError("prompts/" + file + ".json: unclosed {{ at offset " +
                        std::to_string(open));
    out += text.substr(i, open - i);
    const std::string key = text.substr(open + 2, close - open - 2);
    auto it = values.find(key);
    if (it == values.end())
      return InvalidArgument("prompts/" + file + ".json: no value for {{" +
                             key + "}}");
    out += it->second;
    i = close + 2;
  }
  return out;
}

Result<Prompt> ParsePrompt(std::string_view text, const std::string& source) {
  GIST_ASSIGN_OR_RETURN(nlohmann::json j, ParseJson(text, source));
  Prompt p;
  int format_version = 0;
  JsonReader r(j, "");
  r.Required("format_version", format_version);
  r.Required("id", p.id);
  r.Required("version", p.version);
  r.Required("system", p.system);
  r.Required("user", p.user);
  r.Optional("texts", p.texts);
  if (r.ok() && format_version != 1) r.Fail("format_version", "must be 1");
  if (r.ok() && p.version < 1) r.Fail("version", "must be >= 1");
  if (auto s = r.Finish(); !s)
    return std::unexpected(s.error().WithContext(source));
  return p;
}

Result<Prompt> LoadPrompt(const std::string& file) {
  const std::string path = "prompts/" + file + ".json";
  auto text = scenes::EmbeddedFile(path);
  if (!text) return NotFound("scenes/data/" + path + ": no such prompt");
  GIST_ASSIGN_OR_RETURN(Prompt p, ParsePrompt(*text, "scenes/data/" + path));
  p.file = file;
  return p;
}

}  // namespace gist::models
