// Runs a program the way a user would, for tests that drive the real `tabula`
// binary: arguments, text on standard input, captured output and exit code.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace tabula::testing {

struct ProcessResult {
  int exit_code = -1;  // -1 if the process did not exit normally
  std::string out;     // standard output
  std::string err;     // standard error
};

// Runs `program` with `args`, feeding `input` on standard input; waits for it.
ProcessResult run_process(const std::string& program, const std::vector<std::string>& args,
                          const std::string& input = "");

// Path of the built `tabula` binary (set by CMake).
std::string tabula_binary();

// A server program left running, as a user starts `tabula serve`: `program`
// with `args`, in the folder `cwd` ("": this one), with `env` (NAME=VALUE)
// added to this environment. Its port is read from the line it prints,
// "... open http://127.0.0.1:PORT/ ..."; 0 when it exited before printing one
// (`output` then holds what it said). Its stderr, the server's log, goes to the
// file `log` ("": /dev/null).
struct ServeProcess {
  pid_t pid = -1;
  unsigned short port = 0;
  std::string output;  // what it printed on stdout up to the URL line
};
ServeProcess spawn_server(const std::string& program, const std::vector<std::string>& args,
                          const std::string& cwd = "", const std::vector<std::string>& env = {},
                          const std::string& log = "");

// `program` with `args` left running in the background, its stdout written to
// the file `out` and its stderr to `err` ("": into `out` as well).
pid_t spawn_process(const std::string& program, const std::vector<std::string>& args,
                    const std::string& out, const std::string& err = "");

// Waits up to `seconds` for `pid` to exit: its exit code, or -1 (then it is
// killed with SIGKILL).
int wait_exit(pid_t pid, double seconds);

}  // namespace tabula::testing
