#include "gist/common/option_checks.h"

#include <string>

#include "gist/common/strings.h"

namespace gist {

Status CheckOptionRange(std::string_view prefix,
                        std::string_view name,
                        double v,
                        double lo,
                        double hi,
                        bool open_lo) {
  const bool ok = (open_lo ? v > lo : v >= lo) && v <= hi;
  if (ok) return Ok();
  const std::string field = prefix.empty()
                                ? std::string(name)
                                : std::string(prefix) + "." + std::string(name);
  return InvalidArgument(StrFormat("%s = %g: must be in %c%g, %g]",
                                   field.c_str(),
                                   v,
                                   open_lo ? '(' : '[',
                                   lo,
                                   hi));
}

}  // namespace gist
