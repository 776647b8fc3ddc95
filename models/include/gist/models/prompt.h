// Versioned prompt files (scenes/data/prompts/<id>_v<N>.json, compiled into
// the binary): {"format_version": 1, "id": "labeler", "version": 1,
// "system": "...", "user": "... {{cells}} ..."}. A back end loads its prompt
// by file name and fills the {{placeholders}}; the version goes into the
// back end's name() so results say which prompt made them, and the text into
// the request (so a changed prompt never hits an old cache entry).
//
//   GIST_ASSIGN_OR_RETURN(Prompt p, LoadPrompt("labeler_v1"));
//   GIST_ASSIGN_OR_RETURN(std::string user, p.Fill(p.user, {{"cells", "25"}}));
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "gist/common/status.h"

namespace gist::models {

struct Prompt {
  std::string file;  // "labeler_v1"
  std::string id;    // "labeler"
  int version = 0;
  std::string system, user;
  // Extra named texts of the prompt (the judge's rubrics): "rubrics.ego".
  std::map<std::string, std::string> texts;

  // `text` with every {{key}} replaced by values[key]. Error: a placeholder
  // with no value, naming it and the prompt file.
  Result<std::string> Fill(
      const std::string& text,
      const std::map<std::string, std::string>& values) const;
};

// Parses a prompt file's JSON; errors name `source` and the field.
Result<Prompt> ParsePrompt(std::string_view text, const std::string& source);
// The embedded prompts/<file>.json.
Result<Prompt> LoadPrompt(const std::string& file);

}  // namespace gist::models
