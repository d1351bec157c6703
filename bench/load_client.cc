#include "bench/load_client.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/system/error_code.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

namespace tabula::bench {

void Pacer::at(Clock::time_point when, std::function<void()> send) {
  due_.push({when, std::move(send)});
  if (!armed_ || when < armed_for_) arm();
}

void Pacer::arm() {
  armed_ = true;
  armed_for_ = std::max(due_.top().when, last_wake_ + kTick);
  timer_.expires_at(armed_for_);
  timer_.async_wait([this](boost::system::error_code ec) {
    if (ec) return;  // re-armed earlier, or stopped
    armed_ = false;
    last_wake_ = Clock::now();
    while (!due_.empty() && due_.top().when <= last_wake_) {
      auto send = std::move(const_cast<Due&>(due_.top()).send);
      due_.pop();
      send();
    }
    if (!due_.empty()) arm();
  });
}

std::pair<pid_t, unsigned short> spawn_server(const ServerChild& child) {
  int out[2];
  if (pipe(out) != 0) std::exit(1);
  std::vector<std::string> args = {child.tabula,
                                   "serve",
                                   "--port",
                                   "0",
                                   "--db",
                                   child.db,
                                   "--threads",
                                   std::to_string(child.threads),
                                   "--max-connections",
                                   std::to_string(child.max_connections),
                                   "--max-rate",
                                   "100000"};
  args.insert(args.end(), child.extra_args.begin(), child.extra_args.end());
  if (!child.command.empty()) args = child.command;
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDERR_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out[1]);
  std::string text;
  char c;
  unsigned short port = 0;
  while (read(out[0], &c, 1) == 1) {
    text += c;
    const auto at = text.find("http://127.0.0.1:");
    if (c == '\n' && at != std::string::npos) {
      port = static_cast<unsigned short>(std::atoi(text.c_str() + at + 17));
      break;
    }
  }
  if (port == 0) {
    std::cerr << "server_load: tabula serve did not start:\n" << text;
    std::exit(1);
  }
  return {pid, port};
}

long rss_kib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

double cpu_seconds(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string skip;
  for (int i = 0; i < 11; ++i) fields >> skip;  // state .. cmajflt (fields 3-13)
  double user = 0, system = 0;
  fields >> user >> system;
  return (user + system) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// A thread that never sleeps is saturated, whatever its CPU time says: on this
// VM a busy thread gets well under a full core.
double voluntary_switches(pid_t pid) {
  double total = 0;
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& task : std::filesystem::directory_iterator(tasks)) {
    std::ifstream status(task.path() / "status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("voluntary_ctxt_switches:", 0) == 0) total += std::atof(line.c_str() + 24);
    }
  }
  return total;
}

double run_queue_seconds(pid_t pid) {
  double total = 0;
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
    std::ifstream schedstat(task.path() / "schedstat");
    double running = 0, waiting = 0;
    if (schedstat >> running >> waiting) total += waiting / 1e9;
  }
  return total;
}

double load_average() {
  std::ifstream loadavg("/proc/loadavg");
  double one_minute = -1;
  loadavg >> one_minute;
  return one_minute;
}

double percentile(std::vector<double>& values, double p) {
  if (values.empty()) return 0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

}  // namespace tabula::bench
