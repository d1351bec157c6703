// Every built-in bot kind keeps the clock (issue 22): `tabula tournament run`
// with every bot its own process on loopback sockets, under the server's
// clock, which decides a timeout whatever the bot thinks it spent.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using nlohmann::json;
using testing::run_process;
using testing::tabula_binary;

// Every built-in kind that searches keeps the clock (issue 22): a round robin
// of random, alphabeta, the shipped learned model and one of its checkpoints at
// 50 and 100 ms per move ends with no game lost on time, and `tournament run`
// reports each entrant's time per move, every one within the limit. The models
// database starts empty: the shipped default model is installed into it the
// way `tabula serve` installs it. Two games at once, and ctest runs these tests
// alone (RUN_SERIAL), as on an idle machine: the bots search half the limit,
// and the rest must cover the round trip, which a loaded machine's scheduling
// can pass (docs/benchmarks.md, "Time per move").
void expect_no_timeouts(int move_time_ms) {
  testing::ScratchDir dir("tabula-tournament-time-");
  const auto run =
      run_process(tabula_binary(),
                  {"tournament", "run", "--game", "checkers", "--builtin",
                   "random,alphabeta,model:checkers,model:checkers@5000", "--models",
                   dir.file("models.db"), "--endgame-dir", "", "--games-per-pair", "2",
                   "--concurrency", "2", "--move-time-ms", std::to_string(move_time_ms), "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json standings = json::parse(run.out);
  EXPECT_EQ(standings["status"], "finished");
  EXPECT_EQ(standings["games_played"], 12);  // 6 pairs, 2 games each
  EXPECT_EQ(standings["reasons"].value("timeout", 0), 0) << run.err;
  for (const std::string name : {"random", "alphabeta", "checkers", "checkers-5000"}) {
    const auto line = run.err.find("  " + name + ": ");
    ASSERT_NE(line, std::string::npos) << name << " has no time per move: " << run.err;
    const std::string text = run.err.substr(line, run.err.find('\n', line) - line);
    const auto max = text.find("max ");
    ASSERT_NE(max, std::string::npos) << text;
    EXPECT_LE(std::stod(text.substr(max + 4)), move_time_ms) << text;
  }
}

TEST(TournamentRun, EveryBuiltInCheckersKindKeepsTimeAt50MsAMove) {
  expect_no_timeouts(50);
}

TEST(TournamentRun, EveryBuiltInCheckersKindKeepsTimeAt100MsAMove) {
  expect_no_timeouts(100);
}

}  // namespace
}  // namespace tabula
