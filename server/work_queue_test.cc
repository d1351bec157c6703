#include "server/work_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace tabula::server {
namespace {

using namespace std::chrono_literals;
using Clock = WorkQueue::Clock;

TEST(WorkQueue, TimedJobsRunByDeadlineAndEqualDeadlinesInTheOrderPosted) {
  std::mutex mutex;
  std::vector<int> ran;
  std::atomic<int> done = 0;
  {
    WorkQueue queue(1);
    const auto base = Clock::now() + 50ms;
    const auto job = [&](int n) {
      return [&, n] {
        std::lock_guard lock(mutex);
        ran.push_back(n);
        ++done;
      };
    };
    queue.post_at(base + 20ms, job(3));
    queue.post_at(base, job(1));
    queue.post_at(base, job(2));
    queue.post_at(base + 40ms, job(4));
    while (done < 4) std::this_thread::sleep_for(1ms);
  }
  EXPECT_EQ(ran, (std::vector<int>{1, 2, 3, 4}));
}

TEST(WorkQueue, AnEarlierDeadlinePostedWhileAWorkerWaitsRunsFirst) {
  std::atomic<bool> early = false, late = false;
  WorkQueue queue(1);
  queue.post_at(Clock::now() + 10s, [&] { late = true; });
  std::this_thread::sleep_for(20ms);  // the worker now sleeps until the 10 s deadline
  const auto posted = Clock::now();
  queue.post_at(posted + 10ms, [&] { early = true; });
  while (!early && Clock::now() - posted < 5s) std::this_thread::sleep_for(1ms);
  EXPECT_TRUE(early);
  EXPECT_LT(Clock::now() - posted, 1s);
  EXPECT_FALSE(late);
}

// A worker sleeping until the earliest deadline while posts grow the heap (its
// storage moves) and the destructor frees it: the wait must not read the
// deadline from where it was (scripts/test --asan reported a
// heap-use-after-free here in the tournament tests before the fix).
TEST(WorkQueue, AWaitingWorkerOutlivesTheHeapMovingAndTheQueueEnding) {
  for (int round = 0; round < 20; ++round) {
    WorkQueue queue(2);
    const auto far = Clock::now() + 1h;
    queue.post_at(far, [] {});
    std::this_thread::sleep_for(1ms);
    for (int i = 0; i < 200; ++i) queue.post_at(far + std::chrono::seconds(i), [] {});
  }
}

TEST(WorkQueue, AQueueMayRunItsWorkersAtALowerPriority) {
  const int here = WorkQueue::current_nice();
  std::atomic<int> seen = -100, plain = -100;
  {
    WorkQueue niced(WorkQueue::Options{1, 7, 0});
    WorkQueue normal(1);
    niced.post([&] { seen = WorkQueue::current_nice(); });
    normal.post([&] { plain = WorkQueue::current_nice(); });
    while (seen == -100 || plain == -100) std::this_thread::sleep_for(1ms);
  }
  EXPECT_EQ(seen, std::min(19, here + 7));
  EXPECT_EQ(plain, here);
  EXPECT_EQ(WorkQueue::current_nice(), here);  // the caller's own priority is untouched
}

TEST(WorkQueue, ABoundedQueueRefusesJobsBeyondItsBound) {
  std::atomic<bool> release = false, started = false;
  std::atomic<int> ran = 0;
  {
    WorkQueue queue(WorkQueue::Options{1, 0, 2});
    ASSERT_TRUE(queue.try_post([&] {
      started = true;
      while (!release) std::this_thread::sleep_for(1ms);
    }));
    while (!started) std::this_thread::sleep_for(1ms);  // the worker is busy now
    EXPECT_TRUE(queue.try_post([&] { ++ran; }));
    EXPECT_TRUE(queue.try_post([&] { ++ran; }));
    EXPECT_FALSE(queue.try_post([&] { ++ran; }));  // two wait already
    release = true;
    while (ran < 2) std::this_thread::sleep_for(1ms);
    EXPECT_TRUE(queue.try_post([&] { ++ran; }));  // room again
    while (ran < 3) std::this_thread::sleep_for(1ms);
  }
  EXPECT_EQ(ran, 3);
}

}  // namespace
}  // namespace tabula::server
