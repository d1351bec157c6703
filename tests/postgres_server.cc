#include "tests/postgres_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <string_view>
#include <vector>

namespace tabula::testing {
namespace {

namespace fs = std::filesystem;

// The user PostgreSQL runs as when the tests run as root.
struct RunAs {
  uid_t uid = 0;
  gid_t gid = 0;
  bool change = false;
};

RunAs run_as() {
  RunAs who;
  if (geteuid() != 0) return who;
  for (const char* name : {"postgres", "nobody"}) {
    if (const passwd* user = getpwnam(name)) {
      who = {user->pw_uid, user->pw_gid, true};
      return who;
    }
  }
  return who;
}

// Runs `program` with `args` as the server's user, its output to `log`; the
// exit code (-1 when it did not exit).
int run(const std::string& program, const std::vector<std::string>& args, const std::string& log) {
  const RunAs who = run_as();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::string cannot_become = "cannot become uid ";
  cannot_become += std::to_string(who.uid);
  std::string cannot_run = "cannot run ";
  cannot_run.append(program).append(" as uid ");
  cannot_run += std::to_string(who.change ? who.uid : getuid());
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
    // A child that cannot start the program says why in the log, which is
    // all the error shows (a folder on the way that the user cannot enter,
    // such as a root directory of mode 700, fails here with EACCES). Only
    // write(2) after fork: the parent may have other threads.
    const auto say = [](const std::string& what) {
      const char* name = strerrorname_np(errno);
      if (!name) name = "?";
      for (const std::string_view part : {std::string_view(what), std::string_view(": "),
                                          std::string_view(name), std::string_view("\n")}) {
        if (::write(STDERR_FILENO, part.data(), part.size()) < 0) _exit(125);
      }
    };
    if (who.change && (setgid(who.gid) != 0 || setuid(who.uid) != 0)) {
      say(cannot_become);
      _exit(126);
    }
    execv(program.c_str(), argv.data());
    say(cannot_run);
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The last lines of a log, for an error message.
std::string tail_of(const std::string& path) {
  std::string text = read_file(path);
  if (text.size() > 1500) text = "..." + text.substr(text.size() - 1500);
  return text;
}

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t size = sizeof address;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) == 0) {
    port = ntohs(address.sin_port);
  }
  close(fd);
  return port;
}

std::string binary(const std::string& name) {
  return postgres_bindir() + "/" + name;
}

}  // namespace

std::string postgres_bindir() {
  if (const char* dir = std::getenv("TABULA_PG_BINDIR")) return dir;
  for (const char* version : {"17", "16", "15", "14"}) {
    const std::string dir = std::string("/usr/lib/postgresql/") + version + "/bin";
    if (fs::exists(dir + "/initdb") && fs::exists(dir + "/pg_ctl")) return dir;
  }
  return "";
}

bool PostgresServer::available() {
  return !postgres_bindir().empty();
}

Result<std::unique_ptr<PostgresServer>> PostgresServer::start_new() {
  if (!available()) return make_error("PostgreSQL is not installed (scripts/setup installs it)");
  char pattern[] = "/tmp/tabula-pg-XXXXXX";
  if (!mkdtemp(pattern)) return make_error("cannot make a folder for PostgreSQL");
  const std::string folder = pattern;
  const RunAs who = run_as();
  if (who.change && chown(folder.c_str(), who.uid, who.gid) != 0) {
    return make_error("cannot give " + folder + " to PostgreSQL's user");
  }
  chmod(folder.c_str(), 0755);
  const std::string log = folder + "/initdb.log";
  if (run(binary("initdb"),
          {"-D", folder + "/data", "-U", "tabula", "-A", "trust", "-E", "UTF8", "--locale=C",
           "--no-sync"},
          log) != 0) {
    return make_error("initdb failed: " + tail_of(log));
  }
  // Loopback only, its socket in its own folder; no fsync (a test never
  // loses power: a killed server's writes are in the page cache), but
  // synchronous commits, so a commit the server acknowledged survives
  // `pg_ctl stop -m immediate`.
  std::ofstream conf(folder + "/data/postgresql.conf", std::ios::app);
  conf << "\nlisten_addresses = '127.0.0.1'\nunix_socket_directories = '" << folder
       << "'\nfsync = off\nfull_page_writes = off\nmax_connections = 300\n"
       << "log_min_messages = warning\n";
  conf.close();
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::unique_ptr<PostgresServer> server(new PostgresServer(folder, free_port(), true));
    if (server->start()) return server;
    server->keep_running();  // nothing runs; try another port
  }
  return make_error("pg_ctl start failed: " + tail_of(folder + "/log"));
}

PostgresServer::~PostgresServer() {
  if (!owned_) return;
  (void)stop(false);
  std::error_code ignored;
  fs::remove_all(folder_, ignored);
}

Result<Unit> PostgresServer::pg_ctl(const std::string& action, const std::string& extra) const {
  std::vector<std::string> args = {"-D", folder_ + "/data", "-l", folder_ + "/log", "-w", "-t",
                                   "60"};
  if (action == "start") {
    args.push_back("-o");
    args.push_back("-p " + std::to_string(port_) + (extra.empty() ? "" : " " + extra));
  } else if (!extra.empty()) {
    args.push_back("-m");
    args.push_back(extra);
  }
  args.push_back(action);
  if (run(binary("pg_ctl"), args, folder_ + "/pg_ctl.log") != 0) {
    return make_error("pg_ctl " + action + " failed: " + tail_of(folder_ + "/log"));
  }
  return Unit{};
}

Result<Unit> PostgresServer::start() {
  return pg_ctl("start");
}

Result<Unit> PostgresServer::stop(bool immediate) {
  return pg_ctl("stop", immediate ? "immediate" : "fast");
}

std::string PostgresServer::url(const std::string& database) const {
  return "postgresql://tabula@127.0.0.1:" + std::to_string(port_) + "/" + database;
}

Result<std::string> PostgresServer::create_database() {
  static std::atomic<int> counter{0};
  std::random_device random;
  // Appended, not "t" + ...: g++ 12 warns wrongly (-Wrestrict) on a literal
  // plus a temporary string.
  std::string name = "t";
  name.append(std::to_string(getpid())).append("_").append(std::to_string(++counter));
  name.append("_").append(std::to_string(random() % 1000000));
  const std::string log = "/tmp/tabula-createdb-" + std::to_string(getpid()) + ".log";
  const int code = run(binary("createdb"),
                       {"-h", "127.0.0.1", "-p", std::to_string(port_), "-U", "tabula", name}, log);
  const std::string output = read_file(log);
  std::error_code ignored;
  fs::remove(log, ignored);
  if (code != 0) return make_error("createdb failed: " + output);
  ++databases_;
  return url(name);
}

Result<Unit> PostgresServer::save(const std::string& info_file) const {
  std::ofstream out(info_file);
  out << folder_ << "\n" << port_ << "\n";
  if (!out.flush()) return make_error("cannot write " + info_file);
  return Unit{};
}

std::unique_ptr<PostgresServer> PostgresServer::attach(const std::string& info_file) {
  std::ifstream in(info_file);
  std::string folder;
  int port = 0;
  if (!(in >> folder >> port) || !fs::exists(folder + "/data")) return nullptr;
  const std::string log = "/tmp/tabula-pg-isready-" + std::to_string(getpid()) + ".log";
  const int ready =
      run(binary("pg_isready"), {"-q", "-h", "127.0.0.1", "-p", std::to_string(port)}, log);
  std::error_code ignored;
  fs::remove(log, ignored);
  if (ready != 0) return nullptr;
  return std::unique_ptr<PostgresServer>(new PostgresServer(folder, port, false));
}

Result<PostgresServer*> PostgresServer::shared() {
  static std::mutex mutex;
  static std::unique_ptr<PostgresServer> server;
  std::lock_guard lock(mutex);
  if (server) return server.get();
#ifdef TABULA_TEST_POSTGRES_INFO
  server = attach(TABULA_TEST_POSTGRES_INFO);
  if (server) return server.get();
#endif
  auto started = start_new();
  if (!started) return started.failure();
  server = std::move(started).value();
  return server.get();
}

}  // namespace tabula::testing
