#include "gist/common/parallel.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace gist {

int ThreadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

int WorkerCount(int requested, int n) {
  return std::clamp(ThreadCount(requested), 1, std::max(n, 1));
}

Status ParallelFor(int n,
                   int threads,
                   const std::function<Status(int worker, int i)>& fn) {
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mu;
  std::optional<Error> first_error;  // of the lowest failing index
  int first_error_at = n;
  const auto worker = [&](int w) {
    for (int i = next++; i < n && !failed; i = next++) {
      Status s = fn(w, i);
      if (s) continue;
      std::lock_guard lock(error_mu);
      if (i < first_error_at) {
        first_error_at = i;
        first_error = s.error();
      }
      failed = true;
    }
  };
  const int workers = WorkerCount(threads, n);
  if (workers == 1) {
    worker(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(worker, w);
    for (auto& t : pool) t.join();
  }
  if (first_error) return std::unexpected(*first_error);
  return Ok();
}

}  // namespace gist
