// The principal-variation search (engine/pvs.h) on checkers: without
// reductions its score at a fixed depth equals plain minimax that searches
// capture sequences out (the search's definition of a depth), and with the
// endgame database as its oracle, on one thread or two, it plays the
// database's fastest wins and slowest losses; the clock stops it.
#include "engine/pvs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/notation.h"
#include "games/checkers/search_oracle_fixture.h"

namespace tabula::checkers {
namespace {

using Search = PvsSearch<Checkers, StaticEvaluation<Checkers>>;

// Minimax without pruning or table, where a position with a capture pending
// is never evaluated: the ground truth for a fixed depth.
double minimax(const Checkers& game, const State& s, int depth, int ply) {
  if (depth <= 0 && game.is_quiet(s)) return game.evaluate(s);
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

Search make_search(const Checkers& game, SearchConfig config = {.hash_mb = 4}) {
  return Search(game, StaticEvaluation<Checkers>{&game}, config);
}

TEST(CheckersPvs, FixedDepthScoreEqualsMinimaxWithCapturesSearchedOut) {
  // Men-only positions: none recurs at another ply, so table hits are exact.
  const Checkers game;
  Rng rng(7);
  int unquiet = 0;
  for (int trial = 0; trial < 8; ++trial) {
    State s = game.initial_state();
    for (int ply = 0; ply < 6 + 2 * trial && !game.is_terminal(s); ++ply) {
      Checkers::Moves moves;
      game.legal_moves(s, moves);
      game.apply(s, moves[rng.below(static_cast<std::uint32_t>(moves.size()))], rng);
    }
    unquiet += !game.is_quiet(s);
    for (int depth = 1; depth <= 5; ++depth) {
      Search search = make_search(game, {.hash_mb = 4, .threads = 1, .reductions = false});
      const SearchResult result = search.search(s, {depth, 0.0});
      EXPECT_EQ(result.depth, depth);
      EXPECT_DOUBLE_EQ(result.score, minimax(game, s, depth, 0))
          << game.to_text(s) << " d" << depth;
    }
  }
  EXPECT_GT(unquiet, 0);  // some roots had a capture pending
}

TEST(CheckersPvs, ADepthOneSearchSeesTheRecapture) {
  // Black's man on 14 may step to 18, where White's man on 22 and 23 take it
  // (22x15 or 23x14): one ply of plain search would count the position as
  // even; searched out, the man is lost.
  const Checkers game;
  const State s = *game.parse_state("B:W22,23,32:B14,1");
  Search search = make_search(game);
  const SearchResult result = search.search(s, {1, 0.0});
  // 14-17 loses the man to 22x13 as well: only the man on 1 moves safely.
  EXPECT_EQ(game.move_to_text(s, result.best).substr(0, 2), "1-");
}

TEST(CheckersPvs, TimeLimitStopsTheDeepening) {
  const Checkers game;
  Search search = make_search(game);
  const State s = game.initial_state();
  const auto start = std::chrono::steady_clock::now();
  const SearchResult result = search.search(s, {0, 0.05});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Checkers::Moves moves;
  game.legal_moves(s, moves);
  EXPECT_NE(std::find(moves.begin(), moves.end(), result.best), moves.end());
  EXPECT_GE(result.depth, 2);
  EXPECT_LT(result.depth, Search::kMaxDepth);
  EXPECT_LT(seconds, 1.0);  // 50 ms asked; a loaded machine may add a scheduling slice
}

double score_of(const EndgameValue& v) {
  return testing::database_score(v, Search::kWinScore);
}

void expect_database_play(int threads) {
  testing::OracleFixture f("pvs_oracle");
  ASSERT_TRUE(f.oracle);
  const SignatureIndex index({0, 2, 0, 1});  // two kings against one
  Rng rng(3);
  int wins = 0;
  for (int n = 0; n < 40; ++n) {
    const Board b = index.board(rng.next() % index.size());
    const State s = *f.game.parse_state(board_to_fen(n % 2 ? flip(b) : b));
    if (f.game.is_terminal(s)) continue;
    const EndgameValue v = *f.db->probe(s.board);
    Search search = make_search(f.game, {.hash_mb = 2, .threads = threads, .reductions = true});
    search.set_oracle(f.oracle.get());
    const SearchResult result = search.search(s, {8, 0.0});
    const std::string where = f.game.to_text(s);
    EXPECT_DOUBLE_EQ(result.score, score_of(v)) << where;
    EXPECT_EQ(f.db->after_move(s.board, f.game.native_move(s, result.best)), v) << where;
    wins += v.outcome == EndgameOutcome::kWin;
  }
  EXPECT_GT(wins, 20);
}

TEST(CheckersPvs, WithTheDatabaseItPlaysTheFastestWinAndTheSlowestLoss) {
  expect_database_play(1);
}

TEST(CheckersPvs, WithTheDatabaseTwoThreadsPlayTheSame) {
  expect_database_play(2);
}

}  // namespace
}  // namespace tabula::checkers
