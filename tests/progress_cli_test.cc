// The progress display as a user meets it: the real `tabula train` and `tabula
// eval` with their standard error on a pseudo-terminal (forkpty) redraw one line
// in place and end with one final line; into a pipe they write plain lines;
// under --json nothing but the final JSON object.
#include <pty.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <algorithm>
#include <cerrno>

#include <nlohmann/json.hpp>

#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using testing::run_process;
using testing::tabula_binary;

constexpr int kColumns = 120;  // room for the bar beside a 4,000,000-game match

struct PtyResult {
  int exit_code = -1;
  std::string screen;  // what the program wrote to its terminal (stderr)
};

// Runs `tabula args` with stderr on a new pseudo-terminal of kColumns columns
// (output processing off, so bytes arrive as written) and stdout to /dev/null.
PtyResult run_on_pty(const std::vector<std::string>& args) {
  termios terminal{};
  cfmakeraw(&terminal);
  winsize size{};
  size.ws_row = 24;
  size.ws_col = kColumns;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, &terminal, &size);
  if (pid < 0) return {};
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    const std::string binary = tabula_binary();
    std::vector<char*> argv{const_cast<char*>(binary.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  PtyResult result;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(master, buffer, sizeof buffer);
    if (n > 0) {
      result.screen.append(buffer, static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;  // EIO: the child closed the terminal
    }
  }
  close(master);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  return result;
}

std::vector<std::string> train_args(const std::string& db, const char* episodes) {
  return {"train", "--game",     "tictactoe", "--model", "m", "--db",
          db,      "--episodes", episodes,    "--seed",  "1"};
}

// The lines drawn on a terminal screen `s` that shows one line: each starts with
// \r, and only the last ends with a line end. Empty (and a test failure) if the
// screen is not like that.
std::vector<std::string> draws_of_one_line(const std::string& s) {
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1) << s;
  EXPECT_FALSE(s.empty());
  if (s.empty() || s.back() != '\n' || s.front() != '\r') {
    ADD_FAILURE() << "not one line redrawn in place: " << s;
    return {};
  }
  std::vector<std::string> draws;
  for (std::size_t at = 0; at != std::string::npos;) {
    const std::size_t next = s.find('\r', at + 1);
    draws.push_back(s.substr(at + 1, (next == std::string::npos ? s.size() - 1 : next) - at - 1));
    at = next;
  }
  return draws;
}

TEST(ProgressCli, OnATerminalTrainRedrawsOneLineAndEndsWithTheFinalLine) {
  testing::ScratchDir dir("tabula_progress_");
  // Long enough for several redraws (0.1 s apart) even on a fast machine.
  const PtyResult r = run_on_pty(train_args(dir.file("t.db"), "1500000"));
  ASSERT_EQ(r.exit_code, 0) << r.screen;
  const std::vector<std::string> draws = draws_of_one_line(r.screen);
  ASSERT_GE(draws.size(), 3u) << r.screen;  // two draws at least, then the end
  for (std::size_t i = 0; i + 1 < draws.size(); ++i) {
    const std::string& draw = draws[i];
    EXPECT_LT(draw.size(), std::size_t{kColumns}) << draw;  // never wraps
    EXPECT_EQ(draw.rfind("train: [", 0), 0u) << draw;
    EXPECT_NE(draw.find("/1,500,000  "), std::string::npos) << draw;
    EXPECT_NE(draw.find(" episodes/s"), std::string::npos) << draw;
    EXPECT_NE(draw.find("epsilon "), std::string::npos) << draw;
  }
  const std::string last = draws.back();
  EXPECT_EQ(last.rfind("train: 1,500,000/1,500,000 episodes in ", 0), 0u) << last;
  EXPECT_NE(last.find("; epsilon 0.10, 627 states"), std::string::npos) << last;
}

TEST(ProgressCli, OnATerminalEvalRedrawsOneLineWithTheResultsSoFar) {
  testing::ScratchDir dir("tabula_progress_");
  const std::string db = dir.file("e.db");
  ASSERT_EQ(run_process(tabula_binary(), train_args(db, "50000")).exit_code, 0);
  // A match long enough for several redraws (0.1 s apart) even on a fast
  // machine, which plays 4-5 M games/s: the model against random play.
  const PtyResult r = run_on_pty({"eval", "--game", "tictactoe", "--model", "m", "--db", db, "--vs",
                                  "random", "--games", "2000000"});
  ASSERT_EQ(r.exit_code, 0) << r.screen;
  const std::vector<std::string> draws = draws_of_one_line(r.screen);
  ASSERT_GE(draws.size(), 3u) << r.screen;
  for (std::size_t i = 0; i + 1 < draws.size(); ++i) {
    const std::string& draw = draws[i];
    EXPECT_LT(draw.size(), std::size_t{kColumns}) << draw;
    EXPECT_EQ(draw.rfind("eval: [", 0), 0u) << draw;
    EXPECT_NE(draw.find("/4,000,000  "), std::string::npos) << draw;  // both seats
    EXPECT_NE(draw.find(" games/s"), std::string::npos) << draw;
    EXPECT_NE(draw.find("loss 0.0%"), std::string::npos) << draw;  // the model never loses
  }
  const std::string last = draws.back();
  EXPECT_EQ(last.rfind("eval: 4,000,000/4,000,000 games in ", 0), 0u) << last;
  EXPECT_NE(last.find("; win "), std::string::npos) << last;
}

TEST(ProgressCli, IntoAPipeTrainWritesPlainLinesOnStderr) {
  testing::ScratchDir dir("tabula_progress_");
  const auto r = run_process(tabula_binary(), train_args(dir.file("t.db"), "20000"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // a short run: the end
  EXPECT_EQ(r.err.rfind("train: 20,000/20,000 episodes in ", 0), 0u) << r.err;
  EXPECT_NE(r.out.find("trained model 'm'"), std::string::npos) << r.out;
}

TEST(ProgressCli, UnderJsonOnlyTheFinalObjectIsWritten) {
  testing::ScratchDir dir("tabula_progress_");
  auto args = train_args(dir.file("t.db"), "20000");
  args.push_back("--json");
  const auto r = run_process(tabula_binary(), args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["episodes"], 20000);
  const auto eval =
      run_process(tabula_binary(), {"eval", "--game", "tictactoe", "--model", "m", "--db",
                                    dir.file("t.db"), "--games", "1000", "--json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(eval.err, "");
  EXPECT_EQ(std::count(eval.out.begin(), eval.out.end(), '\n'), 1) << eval.out;
  EXPECT_EQ(nlohmann::json::parse(eval.out)["vs"], "random");
}

}  // namespace
}  // namespace tabula
