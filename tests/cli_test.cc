// The `tabula` program as a user runs it: outputs, exit codes (0 ok, 2 bad usage)
// and the terminal game surviving bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/process.h"

namespace tabula::testing {
namespace {

ProcessResult tabula(const std::vector<std::string>& args, const std::string& input = "") {
  return run_process(tabula_binary(), args, input);
}

TEST(Cli, HelpListsTheSubcommands) {
  const auto r = tabula({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* command : {"games", "solve", "play", "perft"}) {
    EXPECT_NE(r.out.find(command), std::string::npos) << command;
  }
}

TEST(Cli, GamesListsTicTacToe) {
  const auto r = tabula({"games"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("tictactoe"), std::string::npos);
}

TEST(Cli, SolveJsonReportsTheDrawAndEveryPosition) {
  const auto r = tabula({"solve", "--game", "tictactoe", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(r.out);
  EXPECT_EQ(json["game"], "tictactoe");
  EXPECT_EQ(json["value"], 0);
  EXPECT_EQ(json["positions"], 5478);
  EXPECT_TRUE(json["seconds"].is_number());
}

TEST(Cli, BadUsageExitsTwoWithOneLine) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"solve", "--game", "chess"},
           {"solve"},
           {"frobnicate"},
           {"solve", "--game", "tictactoe", "--bogus"},
           {"play", "--game", "tictactoe", "--vs", "nobody"},
           {"play", "--game", "tictactoe", "--server", "http://x"},
           {"play", "--game", "tictactoe", "--server", "ws://127.0.0.1:99999/ws"},
           {"solve", "--game", "tictactoe", "--param", "size"}}) {
    const auto r = tabula(args);
    EXPECT_EQ(r.exit_code, 2) << args[0];
    EXPECT_TRUE(r.out.empty());
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // exactly one line
  }
}

TEST(Cli, PlayOnAServerThatIsNotThereIsOneLineAndExitOne) {
  // Port 1 on loopback: nothing listens there, the connection is refused.
  const auto r = tabula({"play", "--game", "tictactoe", "--server", "ws://127.0.0.1:1/ws"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("ws://127.0.0.1:1/ws"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
}

TEST(Cli, PerftCountsEveryTicTacToeGame) {
  const auto r = tabula({"perft", "--game", "tictactoe", "--depth", "9"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Leaves at exactly nine plies: the 127,872 of the 255,168 complete games that fill
  // the board (81,792 X wins on the last move + 46,080 draws).
  EXPECT_EQ(r.out, "127872\n");
}

TEST(Cli, PlaySurvivesBadMovesAndNeverLosesAsMinimax) {
  // The human (X) plays badly and types junk; every bad line gets a message and a
  // new prompt, and minimax (O) wins.
  const auto r = tabula({"play", "--game", "tictactoe", "--vs", "minimax", "--seed", "3"},
                        "4\n4\n9\nhello\n\n0\n1\n2\n3\n5\n6\n7\n8\n");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cell 4 is taken"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cell number 0-8"), std::string::npos);
  EXPECT_EQ(r.out.find("You win."), std::string::npos);
  EXPECT_TRUE(r.out.find("You lose.") != std::string::npos ||
              r.out.find("Draw.") != std::string::npos)
      << r.out;
}

TEST(Cli, PlayEndsQuietlyAtEndOfInput) {
  const auto r = tabula({"play", "--game", "tictactoe", "--vs", "random", "--side", "second"}, "");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("random plays"), std::string::npos);
}

}  // namespace
}  // namespace tabula::testing
