// Plumbing every `gist` subcommand shares: logging, the progress bar, stage
// timing and the one-line error format.
//
// Progress draws on stderr only when stderr is a terminal (and not --quiet);
// piped or redirected output stays free of control characters. stdout is kept
// for machine-readable results.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gist/common/progress.h"
#include "gist/common/status.h"

namespace gist::harness {

class CliContext {
 public:
  CliContext();
  ~CliContext();

  bool quiet = false;    // --quiet: no progress, no info lines
  bool verbose = false;  // --verbose: timing of every stage

  // "gist <cmd>: message" on stderr, unless quiet.
  void Info(std::string_view message) const;
  // The one-line error; returns the exit code to use (1).
  int Fail(std::string_view command, const Error& error) const;

  // A bar on a TTY, silent otherwise.
  Progress& progress();

  // Times a named stage; Stop() records it. Timings are listed in order.
  void StartStage(std::string name);
  double StopStage();
  const std::vector<std::pair<std::string, double>>& timings() const {
    return timings_;
  }

 private:
  std::unique_ptr<Progress> progress_;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_;
  std::vector<std::pair<std::string, double>> timings_;
};

// True when stderr is an interactive terminal.
bool StderrIsTty();

// From here on SIGINT and SIGTERM remove the staging folders of the outputs
// being written (io::RemoveActiveStagingFolders) and end the process with
// 130 / 143. Blocks both signals in the calling thread, so call it from the
// main thread before any other starts (threads started later inherit the
// mask; one thread waits for the signals). Idempotent. The commands that
// write folders call it first; `gist serve` keeps its own handlers.
void RemoveStagingOnInterrupt();

}  // namespace gist::harness
