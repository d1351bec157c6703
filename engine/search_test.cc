// The generic alpha-beta on a game whose solution is known in closed form: the
// subtraction game (take 1, 2 or 3 counters; whoever takes the last one wins).
// A pile of n is lost for the player to move iff n % 4 == 0 (Bouton-style
// analysis, e.g. Berlekamp, Conway & Guy, "Winning Ways", ch. 2), the winner
// takes n % 4, and with a zero evaluation the search must find exactly that.
#include "engine/search.h"

#include <gtest/gtest.h>

#include <string>

#include "engine/subtraction_game.h"

namespace tabula {
namespace {

using testing::Pile;
using testing::Subtraction;

static_assert(HasEvaluation<Subtraction>);

TEST(AlphaBeta, SolvesTheSubtractionGame) {
  using Search = AlphaBeta<Subtraction>;
  for (int n = 1; n <= 30; ++n) {
    const Subtraction game(n);
    Search search(game, 10);
    const SearchResult result = search.search(game.initial_state(), {n, 0.0});
    const int rounds = n / 4;  // full rounds of 4 before the last move
    if (n % 4 != 0) {
      // The mover wins with its move at ply 2 * rounds.
      EXPECT_EQ(result.best, n % 4 - 1) << n;
      EXPECT_DOUBLE_EQ(result.score, Search::kWinScore - 2 * rounds) << n;
    } else {
      // Lost: the opponent's winning move comes at ply 2 * rounds - 1 at the latest.
      EXPECT_DOUBLE_EQ(result.score, -(Search::kWinScore - (2 * rounds - 1))) << n;
    }
  }
}

TEST(AlphaBeta, ShallowSearchSeesOnlyTheEvaluation) {
  const Subtraction game(20);
  AlphaBeta<Subtraction> search(game, 10);
  const SearchResult result = search.search(game.initial_state(), {3, 0.0});
  EXPECT_EQ(result.depth, 3);
  EXPECT_DOUBLE_EQ(result.score, 0.0);  // no end within 3 plies of 20
  EXPECT_EQ(result.best, 0);            // ties go to the first move
}

}  // namespace
}  // namespace tabula
