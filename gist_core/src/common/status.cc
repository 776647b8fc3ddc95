#include "gist/common/status.h"

namespace gist {

std::string_view ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kNotFound:
      return "not found";
    case ErrorCode::kIo:
      return "I/O error";
    case ErrorCode::kParse:
      return "parse error";
    case ErrorCode::kFailedPrecondition:
      return "failed precondition";
  }
  return "error";
}

Error Error::WithContext(std::string_view context) const {
  Error out = *this;
  out.message = std::string(context) + ": " + message;
  return out;
}

void CheckFailed(const char* file,
                 int line,
                 const char* condition,
                 std::string_view message) {
  std::fprintf(stderr,
               "%s:%d: GIST_CHECK(%s) failed: %.*s\n",
               file,
               line,
               condition,
               static_cast<int>(message.size()),
               message.data());
  std::abort();
}

}  // namespace gist
