// The range check every option struct's Validate() makes, with the message
// users see: "localizer.fov_deg = 400: must be in (0, 360]".
#pragma once

#include <string_view>

#include "gist/common/status.h"

namespace gist {

// Ok when lo <= v <= hi (lo < v when open_lo); otherwise InvalidArgument
// "prefix.name = v: must be in [lo, hi]" ("(lo, hi]" when open_lo; no
// "prefix." when the prefix is empty). NaN is never in range.
Status CheckOptionRange(std::string_view prefix,
                        std::string_view name,
                        double v,
                        double lo,
                        double hi,
                        bool open_lo);

}  // namespace gist
