#include "bench/stage_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

namespace gist::harness::bench {
namespace {

namespace fs = std::filesystem;

TEST(StageLock, SecondTakerWaitsUntilTheFirstReleases) {
  const fs::path root = fs::temp_directory_path() /
                        ("stage_lock_test_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const StageCache cache(root);
  const nlohmann::json key = {{"stage", "render"}, {"x", 1}};
  auto first = cache.Lock("render", key);
  ASSERT_TRUE(first.has_value()) << first.error().message;
  EXPECT_FALSE(first->waited());
  std::atomic<bool> waiting{false}, acquired{false};
  std::thread second([&] {
    // Another open file description: flock excludes it as it would another
    // process.
    auto lock = cache.Lock("render", key, [&] { waiting = true; });
    ASSERT_TRUE(lock.has_value());
    EXPECT_TRUE(lock->waited());
    acquired = true;
  });
  for (int i = 0; i < 200 && !waiting; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(waiting);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(acquired);
  first->Release();
  second.join();
  EXPECT_TRUE(acquired);
  // Another stage's lock is independent.
  auto other = cache.Lock("map", key);
  ASSERT_TRUE(other.has_value());
  EXPECT_FALSE(other->waited());
  fs::remove_all(root);
}

}  // namespace
}  // namespace gist::harness::bench
