// What the server's load generator (server_load.cc) and its soak mode
// (soak.cc) share: starting `tabula serve` as a child on a free loopback port,
// one timer for every connection's scheduled sends, the child's memory and CPU
// from /proc, and text scanning of frames (the client shares the machine with
// the server it measures, so frames are scanned, not parsed).
#pragma once

#include <sys/types.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <functional>
#include <queue>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tabula::bench {

using Clock = std::chrono::steady_clock;

// Finds `key` in a frame and returns what follows it (empty if absent).
// Keys are searched without their opening quote where that is unambiguous: a
// frame is mostly quotes, and a search stops to compare at every occurrence
// of the key's first byte.
inline std::string_view after(std::string_view frame, std::string_view key) {
  const auto at = frame.find(key);
  return at == std::string_view::npos ? std::string_view{} : frame.substr(at + key.size());
}

// Sends the scheduled work of every connection from one timer: a timer per
// connection costs this client a timer update and a wake-up per send (20,000
// a second), on the two cores it shares with the server it measures. The
// timer wakes at most once per kTick and runs everything then due, so a send
// may go up to kTick after its time.
class Pacer {
 public:
  static constexpr auto kTick = std::chrono::microseconds(500);

  explicit Pacer(boost::asio::io_context& io) : timer_(io) {}

  void at(Clock::time_point when, std::function<void()> send);

 private:
  struct Due {
    Clock::time_point when;
    std::function<void()> send;
    bool operator>(const Due& other) const { return when > other.when; }
  };

  void arm();

  boost::asio::steady_timer timer_;
  std::priority_queue<Due, std::vector<Due>, std::greater<>> due_;
  bool armed_ = false;
  Clock::time_point armed_for_{}, last_wake_{};
};

struct ServerChild {
  std::string tabula = "build/tabula";
  std::string db;  // "" : the server keeps nothing
  int threads = 1;
  int max_connections = 2000;
  std::vector<std::string> extra_args;  // more `tabula serve` flags
  // When set, this command runs instead of `tabula serve ...` (the bare Beast
  // echo, bench/ws_echo.cc); it must print "http://127.0.0.1:PORT/" first.
  std::vector<std::string> command;
};

// Starts `tabula serve` (its log to /dev/null: a line per connection and per
// game is not what is measured) and returns its pid and port, read from the
// line that names its URL. Exits the program if the server does not start.
std::pair<pid_t, unsigned short> spawn_server(const ServerChild& child);

// The resident memory of process `pid` (VmRSS in /proc/PID/status), -1 if gone.
long rss_kib(pid_t pid);
// CPU seconds (user + system) the process `pid` has used so far.
double cpu_seconds(pid_t pid);
// Times the threads of process `pid` have slept (voluntary context switches).
double voluntary_switches(pid_t pid);
// Seconds the threads of process `pid` have waited for a CPU while runnable
// (the run queue delay in /proc/PID/task/*/schedstat): on a shared machine,
// what tells a stall of the measured program from one of the machine.
double run_queue_seconds(pid_t pid);
// The 1-minute load average (/proc/loadavg).
double load_average();

// The p-quantile (0..1) of `values` (reorders them); 0 when empty.
double percentile(std::vector<double>& values, double p);

}  // namespace tabula::bench
