// PDN FEN and move notation: the standard start, ranges, kings, and the errors
// for each kind of malformed input (from the PDN 3.0 FEN rules).
#include "games/checkers/notation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tabula::checkers {
namespace {

using testing::HasSubstr;

constexpr const char* kStartFen =
    "B:W21,22,23,24,25,26,27,28,29,30,31,32:B1,2,3,4,5,6,7,8,9,10,11,12";

TEST(CheckersFen, StartPositionPrintsAndParses) {
  EXPECT_EQ(board_to_fen(kStartBoard), kStartFen);
  for (const char* text : {kStartFen, "B:W21-32:B1-12", "B:B1-12:W21-32", " b:w21-32:b1-12. "}) {
    auto board = parse_fen(text);
    ASSERT_TRUE(board.ok()) << text << ": " << board.error();
    EXPECT_EQ(*board, kStartBoard) << text;
  }
}

TEST(CheckersFen, KingsAndEmptyGroups) {
  auto board = parse_fen("W:WK1,K2-3,18:BK32,5");
  ASSERT_TRUE(board.ok()) << board.error();
  EXPECT_EQ(board->side, kWhite);
  EXPECT_EQ(board->white, bit(0) | bit(1) | bit(2) | bit(17));
  EXPECT_EQ(board->black, bit(31) | bit(4));
  EXPECT_EQ(board->kings, bit(0) | bit(1) | bit(2) | bit(31));
  EXPECT_EQ(board_to_fen(*board), "W:WK1,K2,K3,18:B5,K32");
  auto lone = parse_fen("B:W:BK9");
  ASSERT_TRUE(lone.ok()) << lone.error();
  EXPECT_EQ(lone->white, 0u);
}

TEST(CheckersFen, MalformedFenNamesTheProblem) {
  const struct {
    const char* fen;
    const char* says;
  } cases[] = {
      {"B:W21-33:B1-12", "square 33 is not 1-32"},
      {"B:W0:B1", "square 0 is not 1-32"},
      {"B:W21,21:B1", "square 21 is given twice"},
      {"B:W12:B12", "square 12 is given twice"},
      {"B:W2:B12", "White man on 2 is on the row where it would have been crowned"},
      {"B:W20:B30", "Black man on 30 is on the row where it would have been crowned"},
      {"B:W20-32:B1", "White has 13 pieces (at most 12)"},
      {"X:W20:B1", "side to move must be B or W"},
      {"B:W20:Q1", "must start with W or B"},
      {"B:W20:W21", "White's squares are given twice"},
      {"B:W20:B1:W21", "up to two colour groups"},
      {"B:W2a:B1", "'2a'"},
      {"B:W9-5:B1", "runs backwards"},
      {"", "empty"},
  };
  for (const auto& c : cases) {
    auto board = parse_fen(c.fen);
    ASSERT_FALSE(board.ok()) << c.fen;
    EXPECT_THAT(board.error(), HasSubstr(c.says)) << c.fen;
    EXPECT_THAT(board.error(), HasSubstr(std::string("'") + c.fen + "'"));
  }
}

TEST(CheckersMoveText, MalformedAndIllegalMovesNameMoveAndPosition) {
  for (const char* text : {"11-17", "9x13", "abc", "33-34", "11", "11-", "11+15", "11-15-"}) {
    auto move = parse_move_text(kStartBoard, text);
    ASSERT_FALSE(move.ok()) << text;
    EXPECT_THAT(move.error(), HasSubstr(std::string("'") + text + "'"));
    EXPECT_THAT(move.error(), HasSubstr(kStartFen));
  }
  auto capture_sign = parse_move_text(kStartBoard, "9x13");
  EXPECT_THAT(capture_sign.error(), HasSubstr("9-13 is not a capture"));
  auto illegal = parse_move_text(kStartBoard, "11-17");
  EXPECT_THAT(illegal.error(), HasSubstr("legal moves: "));
  auto move = parse_move_text(kStartBoard, " 11-15 ");
  ASSERT_TRUE(move.ok()) << move.error();
  EXPECT_EQ(move_text(*move, true), "11-15");
}

}  // namespace
}  // namespace tabula::checkers
