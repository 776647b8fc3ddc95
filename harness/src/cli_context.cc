#include "gist/harness/cli_context.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <thread>

#include "gist/io/atomic_file.h"

namespace gist::harness {
namespace {

// "label [#########.........]  45%  1234/2742" redrawn in place, at most 10×/s.
class TtyProgress final : public Progress {
 public:
  void Begin(std::string_view label, int64_t total) override {
    std::lock_guard lock(mu_);
    label_ = label;
    total_ = total;
    done_ = 0;
    last_draw_ = {};
    Draw(true);
  }
  void Advance(int64_t units) override {
    done_.fetch_add(units);
    std::lock_guard lock(mu_);
    Draw(false);
  }
  void End() override {
    std::lock_guard lock(mu_);
    Draw(true);
    std::fputc('\n', stderr);
  }

 private:
  void Draw(bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    const int64_t done = done_.load();
    constexpr int kWidth = 30;
    if (total_ > 0) {
      const double f = std::min(
          1.0, static_cast<double>(done) / static_cast<double>(total_));
      const int filled = static_cast<int>(f * kWidth);
      std::fprintf(stderr,
                   "\r%-12.12s [%.*s%.*s] %3d%% %lld/%lld",
                   label_.c_str(),
                   filled,
                   "##############################",
                   kWidth - filled,
                   "..............................",
                   static_cast<int>(f * 100),
                   static_cast<long long>(done),
                   static_cast<long long>(total_));
    } else {
      std::fprintf(stderr,
                   "\r%-12.12s %lld",
                   label_.c_str(),
                   static_cast<long long>(done));
    }
    std::fflush(stderr);
  }
  std::mutex mu_;
  std::string label_;
  int64_t total_ = 0;
  std::atomic<int64_t> done_{0};
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace

bool StderrIsTty() { return ::isatty(STDERR_FILENO) == 1; }

CliContext::CliContext() = default;
CliContext::~CliContext() = default;

void CliContext::Info(std::string_view message) const {
  if (quiet) return;
  std::fprintf(
      stderr, "gist: %.*s\n", static_cast<int>(message.size()), message.data());
}

int CliContext::Fail(std::string_view command, const Error& error) const {
  std::string line = error.message;
  for (char& c : line) {
    if (c == '\n') c = ' ';
  }
  std::fprintf(stderr,
               "gist %.*s: error: %s\n",
               static_cast<int>(command.size()),
               command.data(),
               line.c_str());
  return 1;
}

Progress& CliContext::progress() {
  if (!progress_) {
    if (!quiet && StderrIsTty()) {
      progress_ = std::make_unique<TtyProgress>();
    } else {
      return NullProgress();
    }
  }
  return *progress_;
}

void CliContext::StartStage(std::string name) {
  stage_ = std::move(name);
  stage_start_ = std::chrono::steady_clock::now();
}

double CliContext::StopStage() {
  const double s = std::chrono::duration<double>(
                       std::chrono::steady_clock::now() - stage_start_)
                       .count();
  timings_.emplace_back(stage_, s);
  if (verbose && !quiet)
    std::fprintf(stderr, "gist: %s took %.3f s\n", stage_.c_str(), s);
  return s;
}

void RemoveStagingOnInterrupt() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    std::thread([signals] {
      int sig = 0;
      if (sigwait(&signals, &sig) != 0) return;
      io::RemoveActiveStagingFolders();
      constexpr char kMessage[] =
          "gist: interrupted; the unfinished output was removed\n";
      [[maybe_unused]] const ssize_t n =
          ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
      std::_Exit(128 + sig);
    }).detach();
  });
}

}  // namespace gist::harness
