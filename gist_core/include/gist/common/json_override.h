// Dotted overrides of a JSON configuration, as `--set a.b=value` on the CLI.
//
//   ApplyOverride(config, "topology.turn_threshold_deg=45");  // number
//   ApplyOverride(config, "name=\"my store\"");               // or plain:
//   name=my-store
//
// The value is parsed as JSON when it parses (numbers, true/false, arrays,
// quoted strings), else taken as a plain string. Intermediate objects are
// created; whether the key is known is for the strict reader to decide.
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>

#include "gist/common/status.h"

namespace gist {

Status ApplyOverride(nlohmann::json& config, std::string_view assignment);

}  // namespace gist
