// `tabula perft` and `tabula play` on checkers, run as a user runs them: the
// perft contract (total alone on the last line, --divide per first move in PDN),
// and bad input with clear messages.
#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/process.h"

namespace tabula::testing {
namespace {

ProcessResult tabula(const std::vector<std::string>& args, const std::string& input = "") {
  return run_process(tabula_binary(), args, input);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(CheckersCli, PerftDivideListsEachFirstMoveAndEndsWithTheTotal) {
  const auto r = tabula({"perft", "--game", "checkers", "--depth", "5", "--divide"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 8u) << r.out;  // 7 first moves, then the total
  EXPECT_EQ(lines.back(), "7361");       // Bik / OEIS A133046, depth 5
  std::uint64_t sum = 0;
  const std::regex entry(R"((\d+)-(\d+): (\d+))");
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    std::smatch match;
    ASSERT_TRUE(std::regex_match(lines[i], match, entry)) << lines[i];
    sum += std::stoull(match[3]);
  }
  EXPECT_EQ(sum, 7361u);
}

TEST(CheckersCli, PerftFromFenPrintsFullPathsWhenShortFormsClash) {
  const auto r = tabula({"perft", "--game", "checkers", "--depth", "1", "--divide", "--fen",
                         "B:W10,18,19,26,27:BK15"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "15x22x31x24x15x6: 1\n15x24x31x22x15x6: 1\n15x6: 1\n3\n");
  const auto total = tabula({"perft", "--game", "checkers", "--depth", "9"});
  EXPECT_EQ(total.out, "3963680\n");
}

TEST(CheckersCli, BadFenAndBadParameterExitTwoWithTheReason) {
  const auto fen = tabula({"perft", "--game", "checkers", "--depth", "2", "--fen", "B:W21-33:B1"});
  EXPECT_EQ(fen.exit_code, 2);
  EXPECT_NE(fen.err.find("square 33 is not 1-32"), std::string::npos) << fen.err;
  const auto param = tabula({"perft", "--game", "checkers", "--depth", "1", "--param", "flying=1"});
  EXPECT_EQ(param.exit_code, 2);
  EXPECT_NE(param.err.find("unknown checkers parameter 'flying'"), std::string::npos) << param.err;
}

TEST(CheckersCli, PlayAgainstAlphabetaShowsNumbersAndSurvivesBadMoves) {
  const auto r = tabula({"play", "--game", "checkers", "--vs", "alphabeta", "--depth", "3"},
                        "11-17\n11-15\nquit\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bad move '11-17' in B:W21,22,23,24,25,26,27,28,29,30,31,32:B1,2,3,4,5,"
                       "6,7,8,9,10,11,12: illegal"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("alphabeta plays "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("29    30    31    32"), std::string::npos)
      << "square numbers beside the board";
}

}  // namespace
}  // namespace tabula::testing
