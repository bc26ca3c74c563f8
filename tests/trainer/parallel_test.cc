// The trainer's thread pool (fsrl/learning/parallel.h): every index once, on several threads, and
// the first error stops new work and reaches the caller.
#include "fsrl/learning/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace fsrl::trainer {
namespace {

TEST(ParallelTest, RunsEveryIndexOnceOnSeveralThreads) {
  std::vector<std::atomic<int>> calls(200);
  std::mutex mutex;
  std::set<std::thread::id> threads;
  parallel_for(200, 4, [&](int i) {
    ++calls[static_cast<std::size_t>(i)];
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    std::lock_guard<std::mutex> lock(mutex);
    threads.insert(std::this_thread::get_id());
  });
  for (const auto& c : calls) EXPECT_EQ(c.load(), 1);
  EXPECT_GE(threads.size(), 2u);  // 200 x 0.2 ms of sleep: the four threads all get work
  EXPECT_LE(threads.size(), 4u);
  int ran = 0;
  parallel_for(3, 0, [&](int) { ++ran; });  // no jobs asked: one thread
  EXPECT_EQ(ran, 3);
  parallel_for(0, 4, [&](int) { ++ran; });
  EXPECT_EQ(ran, 3);
}

TEST(ParallelTest, TheFirstErrorStopsNewWorkAndIsRethrown) {
  // One thread: the indices after the failing one never start.
  int started = 0;
  try {
    parallel_for(1000, 1, [&](int i) {
      ++started;
      if (i == 5) throw std::runtime_error("job 5 failed");
    });
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 5 failed");
  }
  EXPECT_EQ(started, 6);
  // Several threads: the error still reaches the caller, after every thread has stopped.
  std::atomic<int> running{0};
  EXPECT_THROW(parallel_for(100, 4,
                            [&](int i) {
                              ++running;
                              if (i == 0) throw std::logic_error("job 0 failed");
                              --running;
                            }),
               std::logic_error);
  EXPECT_EQ(running.load(), 1);  // only the failed job did not finish: none is still running
}

}  // namespace
}  // namespace fsrl::trainer
