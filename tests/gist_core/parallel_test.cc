#include "gist/common/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <vector>

namespace gist {
namespace {

TEST(ParallelFor, RunsEveryIndexOnceOnAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> runs(1000);
    std::vector<int> out(1000, -1);
    std::atomic<int> max_worker{0};
    const Status s = ParallelFor(1000, threads, [&](int worker, int i) {
      runs[i]++;
      out[i] = i * i;
      int m = max_worker.load();
      while (worker > m && !max_worker.compare_exchange_weak(m, worker)) {
      }
      return Ok();
    });
    ASSERT_TRUE(s.has_value()) << threads;
    for (int i = 0; i < 1000; ++i) {
      EXPECT_EQ(runs[i].load(), 1) << "index " << i << ", threads " << threads;
      EXPECT_EQ(out[i], i * i);
    }
    EXPECT_LT(max_worker.load(), WorkerCount(threads, 1000));
  }
}

TEST(ParallelFor, ReportsTheLowestFailingIndexAsASerialLoopWould) {
  for (int threads : {1, 2, 4}) {
    const Status s = ParallelFor(200, threads, [&](int, int i) -> Status {
      if (i == 37 || i == 150) {
        return InvalidArgument("frame " + std::to_string(i) + ": corrupt");
      }
      return Ok();
    });
    ASSERT_FALSE(s.has_value());
    EXPECT_EQ(s.error().message, "frame 37: corrupt") << threads;
  }
}

TEST(ParallelFor, NoIndicesAndWorkerCounts) {
  int calls = 0;
  EXPECT_TRUE(ParallelFor(0, 4, [&](int, int) {
                ++calls;
                return Ok();
              }).has_value());
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(WorkerCount(4, 2), 2);  // never more workers than indices
  EXPECT_EQ(WorkerCount(4, 0), 1);
  EXPECT_GE(WorkerCount(0, 100), 1);  // 0: the hardware's
  EXPECT_EQ(ThreadCount(3), 3);
}

}  // namespace
}  // namespace gist
