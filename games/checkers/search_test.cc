// The generic alpha-beta (engine/search.h) on checkers: at a fixed depth its
// score equals plain minimax over the same evaluation, it takes a forced win,
// it beats the random player, and with the endgame database as its oracle it
// plays the database's fastest wins and slowest losses.
#include "engine/search.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/notation.h"
#include "games/checkers/search_oracle_fixture.h"

namespace tabula::checkers {
namespace {

using Search = AlphaBeta<Checkers>;

// Minimax without pruning or table: the ground truth for a fixed depth.
double minimax(const Checkers& game, const State& s, int depth, int ply) {
  if (depth == 0) return game.evaluate(s);
  Checkers::Moves moves;
  game.legal_moves(s, moves);
  double best = -1e300;
  Rng rng;
  for (Move m : moves) {
    State next = s;
    double value = game.apply(next, m, rng) * (Search::kWinScore - ply);
    if (!game.is_terminal(next)) value -= minimax(game, next, depth - 1, ply + 1);
    best = std::max(best, value);
  }
  return best;
}

TEST(CheckersSearch, FixedDepthScoreEqualsMinimax) {
  // Men-only positions: a position cannot recur at another ply, so table hits
  // are exact and the pruned score must equal the full minimax score.
  const Checkers game;
  Rng rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    State s = game.initial_state();
    for (int ply = 0; ply < 6 + 2 * trial && !game.is_terminal(s); ++ply) {
      Checkers::Moves moves;
      game.legal_moves(s, moves);
      game.apply(s, moves[rng.below(static_cast<std::uint32_t>(moves.size()))], rng);
    }
    for (int depth = 1; depth <= 4; ++depth) {
      Search search(game, 16);
      const SearchResult result = search.search(s, {depth, 0.0});
      EXPECT_EQ(result.depth, depth);
      EXPECT_DOUBLE_EQ(result.score, minimax(game, s, depth, 0))
          << game.to_text(s) << " d" << depth;
    }
  }
}

//   8   .   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   w   .   .        9    10    11    12
//   5 .   .   B   .      13    14    15    16
//   4   .   w   w   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   w   w   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersSearch, TakesTheWinningLoop) {
  const Checkers game;
  const State s = *game.parse_state("B:W10,18,19,26,27:BK15");
  Search search(game, 16);
  const SearchResult result = search.search(s, {6, 0.0});
  const std::string best = game.move_to_text(s, result.best);
  EXPECT_TRUE(best == "15x22x31x24x15x6" || best == "15x24x31x22x15x6") << best;
  EXPECT_DOUBLE_EQ(result.score, Search::kWinScore);
}

TEST(CheckersSearch, TimeLimitStopsTheDeepening) {
  // No depth limit: only the clock ends the search (64 plies would take ages).
  const Checkers game;
  Search search(game, 16);
  const State s = game.initial_state();
  const SearchResult result = search.search(s, {0, 0.05});
  Checkers::Moves moves;
  game.legal_moves(s, moves);
  EXPECT_NE(std::find(moves.begin(), moves.end(), result.best), moves.end());
  EXPECT_GE(result.depth, 2);
  EXPECT_LT(result.depth, Search::kMaxDepth);
}

TEST(CheckersSearch, BeatsTheRandomPlayer) {
  const Checkers game;
  Search search(game, 18);
  Rng rng(2024);
  int wins = 0, losses = 0;
  for (int round = 0; round < 4; ++round) {
    const int searcher = round % 2;
    State s = game.initial_state();
    for (int ply = 0; ply < 400 && !game.is_terminal(s); ++ply) {
      Move move;
      if (game.current_player(s) == searcher) {
        move = search.search(s, {4, 0.0}).best;
      } else {
        Checkers::Moves moves;
        game.legal_moves(s, moves);
        move = moves[rng.below(static_cast<std::uint32_t>(moves.size()))];
      }
      game.apply(s, move, rng);
    }
    ASSERT_TRUE(game.is_terminal(s));
    const double result = game.result(s, searcher);
    wins += result > 0;
    losses += result < 0;
  }
  EXPECT_EQ(losses, 0);
  EXPECT_GE(wins, 3);
}

double score_of(const EndgameValue& v) {
  return testing::database_score(v, Search::kWinScore);
}

TEST(CheckersSearch, WithTheDatabaseItPlaysTheFastestWinAndTheSlowestLoss) {
  testing::OracleFixture f("search_oracle");
  ASSERT_TRUE(f.oracle);
  const SignatureIndex index({0, 2, 0, 1});  // two kings against one
  Rng rng(3);
  int wins = 0;
  for (int n = 0; n < 40; ++n) {
    const Board b = index.board(rng.next() % index.size());
    const State s = *f.game.parse_state(board_to_fen(n % 2 ? flip(b) : b));
    if (f.game.is_terminal(s)) continue;
    const EndgameValue v = *f.db->probe(s.board);
    Search search(f.game, 12);
    search.set_oracle(f.oracle.get());
    const SearchResult result = search.search(s, {8, 0.0});
    const std::string where = f.game.to_text(s);
    // The score says the distance, and the move keeps it.
    EXPECT_DOUBLE_EQ(result.score, score_of(v)) << where;
    EXPECT_EQ(f.db->after_move(s.board, f.game.native_move(s, result.best)), v) << where;
    wins += v.outcome == EndgameOutcome::kWin;
  }
  EXPECT_GT(wins, 20);
}

TEST(CheckersSearch, WithTheDatabaseBothSidesPlayOutTheDistance) {
  // Black's king and man against White's king: the winner takes the fastest
  // win, the loser the slowest loss, so the game lasts the database's plies.
  testing::OracleFixture f("search_oracle");
  const SignatureIndex index({1, 1, 0, 1});
  Rng rng(11);
  int played = 0;
  while (played < 10) {
    State s = *f.game.parse_state(board_to_fen(index.board(rng.next() % index.size())));
    const EndgameValue v = *f.db->probe(s.board);
    if (v.outcome != EndgameOutcome::kWin || v.plies < 9) continue;
    ++played;
    Search search(f.game, 12);
    search.set_oracle(f.oracle.get());
    const State start = s;
    int plies = 0;
    for (; !f.game.is_terminal(s) && plies < 200; ++plies) {
      f.game.apply(s, search.search(s, {4, 0.0}).best, rng);
    }
    EXPECT_EQ(plies, v.plies) << f.game.to_text(start);
    EXPECT_EQ(f.game.result(s, kBlack), 1.0) << f.game.to_text(start);
  }
}

TEST(CheckersSearch, AboveTheDatabaseACaptureIntoItIsScoredExactly) {
  // 4 pieces, White to move: its man on 23 must take Black's man on 18
  // (23x14), which leaves 3 pieces, inside the database: the root's score is
  // the database's value one ply down.
  testing::OracleFixture f("search_oracle");
  const State s = *f.game.parse_state("W:W23,K32:B18,K1");
  Search search(f.game, 12);
  search.set_oracle(f.oracle.get());
  const SearchResult result = search.search(s, {2, 0.0});
  ASSERT_EQ(f.game.move_to_text(s, result.best), "23x14");
  EXPECT_DOUBLE_EQ(result.score,
                   score_of(f.db->after_move(s.board, f.game.native_move(s, result.best))));
}

TEST(CheckersSearch, ItSaysWhetherTheOracleKnewTheRoot) {
  // 3 pieces: inside the database. 4 pieces: outside, though every move is a
  // capture into it (the root's value comes from the oracle one ply down, the
  // move from the search).
  testing::OracleFixture f("search_oracle");
  const State inside = *f.game.parse_state("B:WK14:BK1,K5");
  const State above = *f.game.parse_state("W:W23,K32:B18,K1");
  Search search(f.game, 12);
  EXPECT_FALSE(search.search(inside, {2, 0.0}).from_oracle);  // no oracle yet
  search.set_oracle(f.oracle.get());
  const SearchResult result = search.search(inside, {2, 0.0});
  EXPECT_TRUE(result.from_oracle);
  EXPECT_EQ(f.db->after_move(inside.board, f.game.native_move(inside, result.best)),
            *f.db->probe(inside.board));
  EXPECT_FALSE(search.search(above, {2, 0.0}).from_oracle);
}

}  // namespace
}  // namespace tabula::checkers
