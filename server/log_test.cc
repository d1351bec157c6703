#include "server/log.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <future>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace tabula::server {
namespace {

// Points standard error at `fd` for the life of the object.
class StderrTo {
 public:
  explicit StderrTo(int fd) : saved_(dup(STDERR_FILENO)) { dup2(fd, STDERR_FILENO); }
  ~StderrTo() {
    dup2(saved_, STDERR_FILENO);
    close(saved_);
  }

 private:
  int saved_;
};

std::string read_all(int fd) {
  std::string text;
  char buffer[65536];
  lseek(fd, 0, SEEK_SET);
  for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;) text.append(buffer, n);
  return text;
}

TEST(Log, EveryLineOfEveryThreadArrivesInItsOrderWithATimestamp) {
  set_logging(true);
  std::FILE* capture = std::tmpfile();
  ASSERT_NE(capture, nullptr);
  const int file = fileno(capture);
  constexpr int kThreads = 2, kLines = 5000;
  {
    StderrTo redirect(file);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([t] {
        for (int i = 0; i < kLines; ++i) {
          log_line("thread " + std::to_string(t) + " line " + std::to_string(i));
        }
      });
    }
    for (auto& thread : threads) thread.join();
    flush_log();
  }
  std::istringstream lines(read_all(file));
  std::fclose(capture);
  const std::regex shape(R"((\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ) thread (\d) line (\d+))");
  std::vector<int> next(kThreads, 0);
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    std::smatch match;
    ASSERT_TRUE(std::regex_match(line, match, shape)) << line;
    const int thread = std::stoi(match[2]);
    ASSERT_EQ(std::stoi(match[3]), next[thread]) << "out of order: " << line;
    ++next[thread];
    ++count;
  }
  EXPECT_EQ(count, kThreads * kLines);
}

// A stderr that nobody reads (a paused terminal, a full pipe) must not stop the
// thread that logs: lines beyond the buffer are dropped and counted, and the
// count is written once the reader is back.
TEST(Log, AStderrNobodyReadsNeverBlocksTheCaller) {
  set_logging(true);
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  constexpr int kLines = 100000;  // 5 MB: far more than a pipe and the log's buffer hold
  std::string text;
  std::thread reader;
  {
    StderrTo redirect(pipe_fds[1]);
    auto logging = std::async(std::launch::async, [] {
      const std::string padding(30, 'x');
      for (int i = 0; i < kLines; ++i) log_line("payload " + padding);
    });
    const auto finished = logging.wait_for(std::chrono::seconds(20));
    // Now read, whatever happened: a blocked logger is released and joined.
    reader = std::thread([&] {
      char buffer[65536];
      for (ssize_t n; (n = read(pipe_fds[0], buffer, sizeof buffer)) > 0;) text.append(buffer, n);
    });
    logging.wait();
    flush_log();
    EXPECT_EQ(finished, std::future_status::ready) << "log_line waited for stderr";
  }
  close(pipe_fds[1]);  // stderr is restored: the reader sees the end
  reader.join();
  close(pipe_fds[0]);
  std::size_t written = 0, dropped = 0;
  for (std::size_t at = 0; (at = text.find("payload", at)) != std::string::npos; ++at) ++written;
  const std::regex note(R"(\(log: (\d+) lines dropped, stderr was not read\))");
  for (std::sregex_iterator it(text.begin(), text.end(), note), end; it != end; ++it) {
    dropped += std::stoul((*it)[1]);
  }
  // Every line is either written or counted as dropped, and some were dropped.
  EXPECT_GT(written, 0u);
  EXPECT_GT(dropped, 0u);
  EXPECT_EQ(written + dropped, static_cast<std::size_t>(kLines));
}

}  // namespace
}  // namespace tabula::server
