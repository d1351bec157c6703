// PDN files: a multi-game file with comments, variations, NAGs and a set-up
// position (testdata/openings.pdn); the final positions are worked out by hand
// from the move lists. Then write/read round trips and errors.
#include "games/checkers/pdn.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace tabula::checkers {
namespace {

using testing::HasSubstr;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string final_position(const Checkers& game, const PdnGame& pdn) {
  State s = pdn.start_fen.empty() ? game.initial_state() : *game.parse_state(pdn.start_fen);
  Rng rng;
  for (Move m : pdn.moves) game.apply(s, m, rng);
  return game.to_text(s);
}

TEST(CheckersPdn, ReadsAMultiGameFileSkippingCommentsAndVariations) {
  const Checkers game;
  const std::string text = read_file(std::string(TABULA_CHECKERS_TESTDATA) + "/openings.pdn");
  ASSERT_FALSE(text.empty());
  auto games = read_pdn(game, text);
  ASSERT_TRUE(games.ok()) << games.error();
  ASSERT_EQ(games->size(), 4u);
  const auto& g = *games;
  EXPECT_EQ(*g[0].tag("Opening"), "Single Corner");
  EXPECT_EQ(*g[1].tag("Opening"), "Old Fourteenth");
  EXPECT_EQ(g[0].moves.size(), 8u);
  EXPECT_EQ(g[1].moves.size(), 8u);  // the variation's moves are not in the main line
  EXPECT_EQ(g[2].moves.size(), 10u);
  EXPECT_EQ(g[3].moves.size(), 1u);
  // 11-15 22-18 15x22 25x18 8-11 29-25 4-8 25-22
  EXPECT_EQ(final_position(game, g[0]),
            "B:W18,21,22,23,24,26,27,28,30,31,32:B1,2,3,5,6,7,8,9,10,11,12");
  // ... 16x23 27x11 (27x18x11) 7x16 20x11
  EXPECT_EQ(final_position(game, g[2]), "B:W11,17,21,25,26,28,29,30,31,32:B1,2,3,4,5,6,9,10,12");
  EXPECT_EQ(g[3].start_fen, "B:W10,18,19,26,27:BK15");
  EXPECT_EQ(final_position(game, g[3]), "W:W:BK6");
  EXPECT_EQ(g[0].result, "*");
  EXPECT_EQ(g[3].result, "1-0");
}

TEST(CheckersPdn, WriteThenReadGivesTheSameGames) {
  const Checkers game;
  auto games = read_pdn(game, read_file(std::string(TABULA_CHECKERS_TESTDATA) + "/openings.pdn"));
  ASSERT_TRUE(games.ok()) << games.error();
  std::string all;
  for (const PdnGame& pdn : *games) all += write_pdn(game, pdn) + "\n";
  auto again = read_pdn(game, all);
  ASSERT_TRUE(again.ok()) << again.error() << "\n" << all;
  ASSERT_EQ(again->size(), games->size());
  for (std::size_t i = 0; i < games->size(); ++i) {
    EXPECT_EQ((*again)[i].moves, (*games)[i].moves);
    EXPECT_EQ((*again)[i].result, (*games)[i].result);
    EXPECT_EQ((*again)[i].start_fen, (*games)[i].start_fen);
    EXPECT_EQ((*again)[i].tags, (*games)[i].tags) << i;
  }
  EXPECT_THAT(all, HasSubstr("[Event \"Opening study\"]\n[Site \"?\"]\n[Date \"????.??.??\"]\n"));
  EXPECT_THAT(all, HasSubstr("1. 11-15 22-18 2. 15x22 25x18 3. 8-11"));
  EXPECT_THAT(all, HasSubstr("[SetUp \"1\"]\n[FEN \"B:W10,18,19,26,27:BK15\"]"));
}

TEST(CheckersPdn, WriterNumbersWhiteFirstMovesAndWrapsLines) {
  const Checkers game = *Checkers::create({{"repetition", "0"}});
  PdnGame pdn;
  pdn.tags = {{"Event", "Shuffle \"test\""}};
  pdn.start_fen = "W:WK32:BK1,12";
  State s = *game.parse_state(pdn.start_fen);
  Rng rng;
  const char* shuffle[4] = {"32-28", "1-5", "28-32", "5-1"};
  for (int ply = 0; ply < 40; ++ply) {
    const Move m = *game.parse_move(s, shuffle[ply % 4]);
    pdn.moves.push_back(m);
    game.apply(s, m, rng);
  }
  const std::string text = write_pdn(game, pdn);
  EXPECT_THAT(text, HasSubstr("1... 32-28 2. 1-5 28-32"));
  EXPECT_THAT(text, HasSubstr("[Event \"Shuffle \\\"test\\\"\"]"));
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) EXPECT_LE(line.size(), 80u) << line;
  auto back = read_pdn(game, text);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ((*back)[0].moves, pdn.moves);
  EXPECT_EQ(*(*back)[0].tag("Event"), "Shuffle \"test\"");
}

TEST(CheckersPdn, ALineBreakInATagValueIsWrittenAsASpaceAndReadsBack) {
  const Checkers game;
  PdnGame pdn;
  pdn.tags = {{"Event", "two\nlines"}, {"Annotator", "back\\slash\n"}};
  auto back = read_pdn(game, write_pdn(game, pdn));
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->size(), 1u);
  EXPECT_EQ(*(*back)[0].tag("Event"), "two lines");
  EXPECT_EQ(*(*back)[0].tag("Annotator"), "back\\slash ");
}

TEST(CheckersPdn, ErrorsNameTheGameTheMoveAndTheProblem) {
  const Checkers game;
  const struct {
    const char* text;
    const char* says;
  } cases[] = {
      {"[Event \"A\"]\n1. 11-15 22-18 *\n[Event \"B\"]\n1. 11-15 22-18 2. 15-19 *",
       "PDN game 2 (Event \"B\"), line 4: move 2: bad move '15-19'"},
      {"1. 11-15 {never closed", "comment '{' is never closed"},
      {"1. 11-15 (22-18 {x}", "variation '(' is never closed"},
      {"[FEN \"B:W33:B1\"]\n1. 1-5 *", "tag FEN: bad FEN 'B:W33:B1': square 33 is not 1-32"},
      {"[GameType \"20\"]\n1. 32-28 *", "GameType 20 is not English draughts (21)"},
      {"[Event A]\n", "a tag is written [Name \"value\"]"},
      // A backslash does not carry a value over a line break (found by
      // tests/fuzz/checkers_pdn_fuzz: the writer could not write it back).
      {"[Event \"a\\\nb\"]\n1. 11-15 *", "tag Event: the value's '\"' is never closed"},
      {"1. 11-15 ) 22-18", "')' without a matching '('"},
  };
  for (const auto& c : cases) {
    auto games = read_pdn(game, c.text);
    ASSERT_FALSE(games.ok()) << c.text;
    EXPECT_THAT(games.error(), HasSubstr(c.says));
  }
  auto illegal = read_pdn(game, "1. 11-15 22-18 2. 15-19 *");
  ASSERT_FALSE(illegal.ok());
  EXPECT_THAT(illegal.error(), HasSubstr("capture is mandatory"));
  EXPECT_THAT(illegal.error(),
              HasSubstr("B:W18,21,23,24,25,26,27,28,29,30,31,32:B1,2,3,4,5,6,7,8,9,10,12,15"));
}

}  // namespace
}  // namespace tabula::checkers
