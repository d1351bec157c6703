// The generic alpha-beta (engine/search.h) on checkers: at a fixed depth its
// score equals plain minimax over the same evaluation, it takes a forced win,
// and it beats the random player.
#include "engine/search.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "games/checkers/checkers.h"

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

}  // namespace
}  // namespace tabula::checkers
