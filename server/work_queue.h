// A few worker threads that run posted jobs in order of posting, for work too
// slow for an I/O thread (an AI search with a time bound, an HTTP answer that
// reads the disk or the database), and jobs due at a time (a move clock running
// out, a disconnect's grace period, a coalesced update). The destructor stops
// taking jobs, drops the ones not started and joins the workers.
//
// A pool may run its threads at a lower OS priority (a higher nice value, set
// per thread with setpriority: Linux gives each thread its own), so that the
// I/O threads win the CPU whenever both want it; and may bound the jobs
// waiting (try_post refuses past it), so that a flood of slow requests is
// answered "busy" rather than queued without end.
//
// Delayed jobs cannot be cancelled: a job that may have become moot (the move
// was played in time) checks when it runs, e.g. by a generation counter. That
// keeps the queue free of handles and the common case (the move came) free.
#pragma once

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

namespace tabula::server {

class WorkQueue {
 public:
  using Clock = std::chrono::steady_clock;

  struct Options {
    unsigned threads = 1;
    int nice = 0;                // added to each worker's nice value (0: the process's)
    std::size_t max_queued = 0;  // jobs waiting at most for try_post (0: no bound)
  };

  explicit WorkQueue(unsigned threads) : WorkQueue(Options{threads}) {}
  explicit WorkQueue(Options options) : max_queued_(options.max_queued) {
    for (unsigned i = 0; i < options.threads; ++i) {
      workers_.emplace_back([this, nice = options.nice] {
        if (nice != 0) lower_priority(nice);
        run();
      });
    }
  }
  ~WorkQueue() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
      jobs_.clear();
      timed_ = {};
    }
    ready_.notify_all();
    for (std::thread& worker : workers_) worker.join();
  }
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  void post(std::function<void()> job) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      jobs_.push_back(std::move(job));
    }
    ready_.notify_one();
  }

  // post(), unless `max_queued` jobs are already waiting (or the queue is
  // stopping): then false, and the job is dropped.
  bool try_post(std::function<void()> job) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_ || (max_queued_ > 0 && jobs_.size() >= max_queued_)) return false;
      jobs_.push_back(std::move(job));
    }
    ready_.notify_one();
    return true;
  }

  // The calling thread's nice value (a worker of this queue reports its own).
  static int current_nice() {
    errno = 0;
    return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  }

  // Runs `job` at `when` (at once if that has passed), after the jobs posted
  // before it falls due.
  void post_at(Clock::time_point when, std::function<void()> job) {
    bool earliest;
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      earliest = timed_.empty() || when < timed_.top().when;
      timed_.push({when, next_sequence_++, std::move(job)});
    }
    // Only a new earliest deadline changes how long a worker must sleep.
    if (earliest) ready_.notify_one();
  }

 private:
  struct Timed {
    Clock::time_point when;
    std::uint64_t sequence;  // equal deadlines run in the order posted
    std::function<void()> job;
    bool operator>(const Timed& other) const {
      return when != other.when ? when > other.when : sequence > other.sequence;
    }
  };

  // Raising one's own nice value needs no privilege; a failure (a seccomp
  // filter, say) leaves the thread at the process's priority, which is safe.
  static void lower_priority(int nice) {
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) setpriority(PRIO_PROCESS, tid, std::min(19, now + nice));
  }

  void run() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock lock(mutex_);
        for (;;) {
          if (stopping_) return;
          if (!timed_.empty() && timed_.top().when <= Clock::now()) {
            // priority_queue::top is const: the job is moved out before pop.
            job = std::move(const_cast<Timed&>(timed_.top()).job);
            timed_.pop();
            break;
          }
          if (!jobs_.empty()) {
            job = std::move(jobs_.front());
            jobs_.pop_front();
            break;
          }
          if (timed_.empty()) {
            ready_.wait(lock);
          } else {
            // A copy: wait_until reads its deadline again after waking, when a
            // post may have moved the heap's storage or the destructor freed it
            // (a heap-use-after-free AddressSanitizer found).
            const Clock::time_point deadline = timed_.top().when;
            ready_.wait_until(lock, deadline);
          }
        }
      }
      job();
    }
  }

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  std::priority_queue<Timed, std::vector<Timed>, std::greater<>> timed_;
  std::uint64_t next_sequence_ = 0;
  const std::size_t max_queued_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace tabula::server
