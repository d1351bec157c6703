// The 6-piece database as `tabula endgame build --pieces 6` writes it (about 40
// CPU minutes; docs/benchmarks.md), checked against what does not come from it
// (label `slow`; the file from TABULA_ENDGAME6, else the user's data folder,
// else skipped with a line saying how to build it):
//  - every block reads back and the positions are those of Schaeffer et al.,
//    "Checkers Is Solved", Table 1, summed over 1 to 6 pieces;
//  - the negamax equations over the move generator hold at random positions
//    of every 6-piece signature, either side to move (a value is the best of
//    its children's turned around, the children's from the database: captures
//    lead into the 5-piece part, which endgame_slow_test.cc's forward search
//    and these equations check in turn);
//  - short results are proved by the forward search of endgame_test_solver.h
//    without the database: a win or loss in p <= 9 plies is forced within p
//    and not within p - 1, a draw has no forced result within 7 plies.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "engine/rng.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/endgame_test_solver.h"
#include "games/checkers/movegen.h"
#include "games/checkers/notation.h"

namespace tabula::checkers {
namespace {

std::shared_ptr<const EndgameDb> six_pieces() {
  static const std::shared_ptr<const EndgameDb> db = []() -> std::shared_ptr<const EndgameDb> {
    std::string path;
    if (const char* given = std::getenv("TABULA_ENDGAME6")) {
      path = given;
    } else if (const char* home = std::getenv("HOME")) {
      path = std::string(home) + "/.local/share/tabula/endgame/" + endgame_file_name(6);
    }
    std::error_code error;
    if (path.empty() || !std::filesystem::exists(path, error)) return nullptr;
    auto opened = EndgameDb::open(path, std::size_t{256} << 20);
    EXPECT_TRUE(opened.ok()) << opened.error();
    return opened.ok() ? *opened : nullptr;
  }();
  return db;
}

#define REQUIRE_SIX_PIECES()                                                                \
  if (!six_pieces()) {                                                                      \
    GTEST_SKIP()                                                                            \
        << "no 6-piece database: tabula endgame build --pieces 6, or TABULA_ENDGAME6=FILE"; \
  }

TEST(CheckersEndgame6, EveryBlockReadsBackAndThePositionsAreSchaefferTable1s) {
  REQUIRE_SIX_PIECES();
  ASSERT_EQ(six_pieces()->max_pieces(), 6);
  auto positions = six_pieces()->verify();
  ASSERT_TRUE(positions.ok()) << positions.error();
  EXPECT_EQ(*positions, 120u + 6'972u + 261'224u + 7'092'774u + 148'688'232u + 2'503'611'964u);
}

// Higher is better for the side to move.
int rank(const EndgameValue& v) {
  return v.outcome == EndgameOutcome::kWin    ? 1000 - v.plies
         : v.outcome == EndgameOutcome::kLoss ? -1000 + v.plies
                                              : 0;
}

TEST(CheckersEndgame6, ValuesAreConsistentWithEveryMoveAtRandomPositions) {
  REQUIRE_SIX_PIECES();
  const EndgameDb& db = *six_pieces();
  Rng rng(2026);
  for (const Signature& s : signatures_up_to(6)) {
    if (s.pieces() != 6) continue;
    const SignatureIndex index(s);
    for (int n = 0; n < 20'000; ++n) {
      const Board placed = index.board(rng.next() % index.size());
      const Board b = n % 2 == 0 ? placed : flip(placed);
      const auto v = db.probe(b);
      ASSERT_TRUE(v.has_value()) << board_to_fen(b);
      MoveBuffer moves;
      generate_moves(b, moves);
      EndgameValue best{EndgameOutcome::kLoss, 0};
      for (int m = 0; m < moves.size; ++m) {
        const EndgameValue after = db.after_move(b, moves.moves[m]);
        if (m == 0 || rank(after) > rank(best)) best = after;
      }
      ASSERT_EQ(*v, best) << to_string(s) << " " << board_to_fen(b);
    }
  }
}

TEST(CheckersEndgame6, ShortResultsAreProvedByAForwardSearchWithoutTheDatabase) {
  REQUIRE_SIX_PIECES();
  const EndgameDb& db = *six_pieces();
  constexpr int kMaxPlies = 9, kDrawDepth = 7;
  Rng rng(13);
  testing::ForwardSolver solver;
  std::map<EndgameOutcome, int> proved;
  for (const Signature& s : signatures_up_to(6)) {
    if (s.pieces() != 6) continue;
    const SignatureIndex index(s);
    for (int n = 0; n < 2'000; ++n) {
      const Board placed = index.board(rng.next() % index.size());
      const Board b = n % 2 == 0 ? placed : flip(placed);
      const EndgameValue v = *db.probe(b);
      if (v.outcome != EndgameOutcome::kDraw && v.plies > kMaxPlies) continue;
      const std::string where = to_string(s) + " " + board_to_fen(b) +
                                " (database: " + outcome_name(v.outcome) + " " +
                                std::to_string(v.plies) + ")";
      switch (v.outcome) {
        case EndgameOutcome::kWin:
          ASSERT_TRUE(solver.wins_within(b, v.plies)) << where;
          ASSERT_FALSE(solver.wins_within(b, v.plies - 1)) << where;
          break;
        case EndgameOutcome::kLoss:
          ASSERT_TRUE(solver.loses_within(b, v.plies)) << where;
          if (v.plies > 0) {
            ASSERT_FALSE(solver.loses_within(b, v.plies - 1)) << where;
          }
          break;
        case EndgameOutcome::kDraw:
          ASSERT_FALSE(solver.wins_within(b, kDrawDepth)) << where;
          ASSERT_FALSE(solver.loses_within(b, kDrawDepth)) << where;
          break;
      }
      ++proved[v.outcome];
      if (solver.cached() > (std::size_t{1} << 23)) solver.clear();
    }
  }
  // Every kind of result was among them.
  EXPECT_GT(proved[EndgameOutcome::kWin], 100);
  EXPECT_GT(proved[EndgameOutcome::kLoss], 100);
  EXPECT_GT(proved[EndgameOutcome::kDraw], 100);
}

}  // namespace
}  // namespace tabula::checkers
