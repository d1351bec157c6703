// Robot football through the real `tabula` binary: train a grid-world model into
// a SQLite file, draw it with `show`, and measure it with `eval --vs
// value-iteration` (the optimum planned with the model).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "tests/process.h"

namespace tabula::testing {
namespace {

ProcessResult tabula(const std::vector<std::string>& args) {
  return run_process(tabula_binary(), args);
}

class GridWorldCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One file per process: ctest runs each test of this suite as its own process.
    db_ = (std::filesystem::path(::testing::TempDir()) /
           ("gridworld_cli_test_" + std::to_string(getpid()) + ".db"))
              .string();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_ + suffix);
    const auto plain = tabula(
        {"train", "--game", "gridworld", "--model", "robot", "--episodes", "4096", "--db", db_});
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    const auto slippery =
        tabula({"train", "--game", "gridworld", "--param", "slip=0.2", "--param", "cliffs=D4,D5",
                "--model", "slippery", "--episodes", "2048", "--db", db_});
    ASSERT_EQ(slippery.exit_code, 0) << slippery.err;
  }
  static void TearDownTestSuite() {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_ + suffix);
  }
  static std::string db_;
};
std::string GridWorldCli::db_;

// The lesson's picture: one table per action, then the arrows.
TEST_F(GridWorldCli, ShowDrawsOneTablePerActionAndTheGreedyArrows) {
  const auto r = tabula({"show", "--game", "gridworld", "--model", "robot", "--db", db_});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* title : {"Q(s, UP)", "Q(s, DOWN)", "Q(s, LEFT)", "Q(s, RIGHT)", "Q(s, KICK)"})
    EXPECT_NE(r.out.find(title), std::string::npos) << title;
  // Row C of the KICK table: 10 on the ball (C7), elsewhere 0.9 * V = 0.9 * 10 * 0.9^d.
  const auto kick = r.out.find("Q(s, KICK)");
  const auto row_c = r.out.find(" C ", kick);
  ASSERT_NE(row_c, std::string::npos);
  EXPECT_EQ(r.out.substr(row_c, r.out.find('\n', row_c) - row_c),
            " C    4.78   5.31   5.90   6.56   7.29   8.10  10.00   8.10");
  // Row C of the arrows: everything heads for the ball, which is kicked.
  const auto arrows = r.out.find("greedy actions");
  const auto arrow_row = r.out.find(" C ", arrows);
  EXPECT_EQ(r.out.substr(arrow_row, r.out.find('\n', arrow_row) - arrow_row),
            " C   →  →  →  →  →  →  K  ←");
}

TEST_F(GridWorldCli, ShowUsesTheModelsOwnParametersAndMarksCliffs) {
  const auto r = tabula({"show", "--game", "gridworld", "--model", "slippery", "--db", db_});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto arrows = r.out.find("greedy actions");
  const auto row_d = r.out.find(" D ", arrows);
  EXPECT_NE(r.out.substr(row_d, r.out.find('\n', row_d) - row_d).find("#  #"), std::string::npos);
}

TEST_F(GridWorldCli, ShowOptimalNeedsNoModel) {
  const auto r = tabula({"show", "--game", "gridworld", "--optimal", "--gamma", "0.8"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Q* by value iteration"), std::string::npos);
  // KICK off the ball is worth 0.8 * V = 0.8 * 10 * 0.8^d: 6.40 above the ball.
  const auto kick = r.out.find("Q(s, KICK)");
  const auto row_b = r.out.find(" B ", kick);
  EXPECT_EQ(r.out.substr(row_b, r.out.find('\n', row_b) - row_b),
            " B    1.68   2.10   2.62   3.28   4.10   5.12   6.40   5.12");
}

// The learned greedy walk against the plan made with the model: with 4096
// episodes on the deterministic field the table is Q* and every walk optimal.
TEST_F(GridWorldCli, EvalAgainstValueIterationFindsTheOptimum) {
  const auto r = tabula({"eval", "--game", "gridworld", "--model", "robot", "--vs",
                         "value-iteration", "--json", "--db", db_});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(r.out);
  EXPECT_EQ(json["vs"], "value-iteration");
  EXPECT_EQ(json["gamma"], 0.9);  // the learner's default, read from the model
  EXPECT_LT(json["max_q_error"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(json["max_abs_q_star"].get<double>(), 10.0);
  EXPECT_EQ(json["starts"], 48);
  EXPECT_EQ(json["optimal_starts"], 48);
  ASSERT_EQ(json["paths"].size(), 48u);
  for (const auto& path : json["paths"]) EXPECT_EQ(path["steps"], path["optimal_steps"]);
  EXPECT_EQ(json["paths"][0]["start"], "A1");
  EXPECT_EQ(json["paths"][0]["optimal_steps"], 9);  // 2 down, 6 right, kick

  const auto text =
      tabula({"eval", "--game", "gridworld", "--model", "slippery", "--vs", "value-iteration",
              "--param", "slip=0.2", "--param", "cliffs=D4,D5", "--db", db_});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("gridworld vs value iteration (gamma 0.900)"), std::string::npos);
  EXPECT_NE(text.out.find("of 46 start fields"), std::string::npos) << text.out;

  const auto wrong = tabula(
      {"eval", "--game", "tictactoe", "--model", "robot", "--vs", "value-iteration", "--db", db_});
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("value-iteration"), std::string::npos) << wrong.err;
}

TEST_F(GridWorldCli, BadShowUsageIsOneLineWithExitCodes) {
  const std::vector<std::pair<std::vector<std::string>, int>> cases = {
      {{"show", "--game", "gridworld"}, 2},
      {{"show", "--game", "tictactoe", "--optimal"}, 2},
      {{"show", "--game", "gridworld", "--optimal", "--param", "slip=7"}, 2},
      {{"show", "--game", "gridworld", "--model", "nobody", "--db", db_}, 1},
      {{"show", "--game", "gridworld", "--model", "robot", "--db", db_, "--param", "slip=0.1"}, 1},
  };
  for (const auto& [args, code] : cases) {
    const auto r = tabula(args);
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }
}

}  // namespace
}  // namespace tabula::testing
