#include "server/log.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <string>
#include <thread>

namespace tabula::server {
namespace {

std::atomic<bool> enabled{true};

// Lines reach standard error from a thread of their own; log_line only appends
// to a buffer. Written in place, every game started and finished cost the I/O
// thread a system call (13,000 a second under load), and a reader of stderr
// that stops reading (a paused terminal, a full pipe) would have stopped every
// connection with it.
class LogWriter {
 public:
  // Past this, lines are counted and dropped until the writer catches up: a
  // log must not grow without bound behind a stderr nobody reads.
  static constexpr std::size_t kMaxPending = 1 << 20;
  // After a write the writer lets lines gather for this long, so that a busy
  // server makes one write per interval rather than one per line; an idle
  // writer is woken at once, so a quiet server's lines are not delayed.
  static constexpr auto kGather = std::chrono::milliseconds(5);

  LogWriter() : thread_([this] { run(); }) {}
  ~LogWriter() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  void append(std::string_view line) {
    bool wake = false;
    {
      std::lock_guard lock(mutex_);
      if (pending_.size() + line.size() > kMaxPending) {
        ++dropped_;
        return;
      }
      pending_ += line;
      wake = waiting_;
      waiting_ = false;
    }
    if (wake) wake_.notify_one();
  }

  void flush() {
    std::unique_lock lock(mutex_);
    flush_wanted_ = true;
    wake_.notify_all();
    flushed_.wait(lock, [&] { return (pending_.empty() && !writing_) || stopping_; });
  }

 private:
  void run() {
    std::string batch;
    std::unique_lock lock(mutex_);
    while (true) {
      waiting_ = true;
      wake_.wait(lock, [&] { return stopping_ || flush_wanted_ || !pending_.empty(); });
      waiting_ = false;
      flush_wanted_ = false;
      if (pending_.empty() && dropped_ == 0) {
        flushed_.notify_all();
        if (stopping_) return;
        continue;
      }
      batch.swap(pending_);
      if (dropped_ > 0) {
        batch += "(log: " + std::to_string(dropped_) + " lines dropped, stderr was not read)\n";
        dropped_ = 0;
      }
      writing_ = true;
      lock.unlock();
      write_all(batch);
      batch.clear();
      lock.lock();
      writing_ = false;
      flushed_.notify_all();
      if (!stopping_) wake_.wait_for(lock, kGather, [&] { return stopping_ || flush_wanted_; });
    }
  }

  static void write_all(std::string_view text) {
    while (!text.empty()) {
      const ssize_t n = ::write(STDERR_FILENO, text.data(), text.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return;  // stderr closed or broken: nothing more can be said
      text.remove_prefix(static_cast<std::size_t>(n));
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, flushed_;
  std::string pending_;
  std::size_t dropped_ = 0;
  bool waiting_ = false, writing_ = false, flush_wanted_ = false, stopping_ = false;
  std::thread thread_;
};

LogWriter& writer() {
  static LogWriter instance;  // joined at exit, after writing what is left
  return instance;
}

}  // namespace

void set_logging(bool on) {
  enabled = on;
}

void log_line(std::string_view line) {
  if (!enabled) return;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::string text(32 + line.size(), '\0');
  std::size_t length = std::strftime(text.data(), 32, "%Y-%m-%dT%H:%M:%SZ ", &utc);
  text.replace(length, std::string::npos, line);
  text += '\n';
  writer().append(text);
}

void flush_log() {
  writer().flush();
}

}  // namespace tabula::server
