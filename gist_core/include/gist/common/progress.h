// Progress reporting for long steps, decoupled from how it is shown.
//
// Library code takes a `Progress&` and reports work units; the `gist` CLI
// passes a bar that draws on a TTY and stays silent when stderr is piped.
// Tests and library users pass NullProgress().
#pragma once

#include <cstdint>
#include <string_view>

namespace gist {

class Progress {
 public:
  virtual ~Progress() = default;
  // Starts a step of `total` units (0 when unknown) named `label`.
  virtual void Begin(std::string_view label, int64_t total) = 0;
  // Adds `units` done; may be called from several threads.
  virtual void Advance(int64_t units = 1) = 0;
  // Ends the current step.
  virtual void End() = 0;
};

// A Progress that reports nothing.
Progress& NullProgress();

}  // namespace gist
