// Runs a program the way a user would, for tests that drive the real `tabula`
// binary: arguments, text on standard input, captured output and exit code.
#pragma once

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

}  // namespace tabula::testing
