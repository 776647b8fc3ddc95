// Error values for everything that can fail because of its input.
//
// gist_core reports bad input (a missing file, a malformed field, a NaN pose)
// as a value, never by terminating: functions return `Result<T>` (a
// `std::expected<T, Error>`) or `Status` (`Result<void>`). The message names
// the file or field and says what is wrong, so a CLI can print it as is:
//
//   Result<Scene> scene = ReadScene(path);
//   if (!scene) return Fail(scene.error());      // "scene.json: store.width_m
//   = -1: must be > 0" GIST_ASSIGN_OR_RETURN(auto grid, ReadRosMap(yaml_path));
//
// A broken internal invariant (a bug, not bad input) is a GIST_CHECK.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <expected>
#include <string>
#include <string_view>
#include <utility>

namespace gist {

enum class ErrorCode {
  kInvalidArgument,     // a value or combination of values that cannot be used
  kNotFound,            // a file, key or name that does not exist
  kIo,                  // reading or writing failed
  kParse,               // a file exists but its content is malformed
  kFailedPrecondition,  // the input is valid but the operation cannot apply
};

std::string_view ErrorCodeName(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInvalidArgument;
  std::string message;

  // "context: message", e.g. WithContext("scene.json") on "store.width_m: must
  // be > 0".
  Error WithContext(std::string_view context) const;
};

template <typename T>
using Result = std::expected<T, Error>;
using Status = std::expected<void, Error>;

inline std::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return std::unexpected<Error>(Error{code, std::move(message)});
}
inline std::unexpected<Error> InvalidArgument(std::string message) {
  return MakeError(ErrorCode::kInvalidArgument, std::move(message));
}
inline std::unexpected<Error> NotFound(std::string message) {
  return MakeError(ErrorCode::kNotFound, std::move(message));
}
inline std::unexpected<Error> IoError(std::string message) {
  return MakeError(ErrorCode::kIo, std::move(message));
}
inline std::unexpected<Error> ParseError(std::string message) {
  return MakeError(ErrorCode::kParse, std::move(message));
}
inline std::unexpected<Error> FailedPrecondition(std::string message) {
  return MakeError(ErrorCode::kFailedPrecondition, std::move(message));
}
inline Status Ok() { return {}; }

[[noreturn]] void CheckFailed(const char* file,
                              int line,
                              const char* condition,
                              std::string_view message);

}  // namespace gist

// Aborts with a message when an internal invariant is broken (a bug).
#define GIST_CHECK(condition, message)                                \
  do {                                                                \
    if (!(condition)) [[unlikely]]                                    \
      ::gist::CheckFailed(__FILE__, __LINE__, #condition, (message)); \
  } while (false)

#define GIST_CONCAT_INNER_(a, b) a##b
#define GIST_CONCAT_(a, b) GIST_CONCAT_INNER_(a, b)

// Returns the error of a Status-returning expression from the enclosing
// function.
#define GIST_RETURN_IF_ERROR(expr)                              \
  do {                                                          \
    if (auto gist_status_ = (expr); !gist_status_) [[unlikely]] \
      return std::unexpected(std::move(gist_status_).error());  \
  } while (false)

// `GIST_ASSIGN_OR_RETURN(auto x, F())` declares x from F()'s value or returns
// its error.
#define GIST_ASSIGN_OR_RETURN(decl, expr) \
  GIST_ASSIGN_OR_RETURN_IMPL_(GIST_CONCAT_(gist_result_, __LINE__), decl, expr)
#define GIST_ASSIGN_OR_RETURN_IMPL_(tmp, decl, expr) \
  auto tmp = (expr);                                 \
  if (!tmp) [[unlikely]]                             \
    return std::unexpected(std::move(tmp).error());  \
  decl = std::move(tmp).value()
