// The principal-variation search (engine/pvs.h) on a game solved in closed
// form, the subtraction game (engine/subtraction_game.h): with a zero
// evaluation it must find the exact result and the fastest win, with one
// thread or several, with or without reductions.
#include "engine/pvs.h"

#include <gtest/gtest.h>

#include "engine/subtraction_game.h"

namespace tabula {
namespace {

using testing::Subtraction;
using Search = PvsSearch<Subtraction, StaticEvaluation<Subtraction>>;

void expect_solved(const SearchConfig& config) {
  for (int n = 1; n <= 30; ++n) {
    const Subtraction game(n);
    Search search(game, StaticEvaluation<Subtraction>{&game}, config);
    const SearchResult result = search.search(game.initial_state(), {n, 0.0});
    const int rounds = n / 4;
    if (n % 4 != 0) {
      EXPECT_EQ(result.best, n % 4 - 1) << n;
      EXPECT_DOUBLE_EQ(result.score, Search::kWinScore - 2 * rounds) << n;
    } else {
      EXPECT_DOUBLE_EQ(result.score, -(Search::kWinScore - (2 * rounds - 1))) << n;
    }
  }
}

TEST(PvsSearch, SolvesTheSubtractionGame) {
  expect_solved({});
}

TEST(PvsSearch, SolvesTheSubtractionGameWithoutReductions) {
  expect_solved({.hash_mb = 1, .threads = 1, .reductions = false});
}

TEST(PvsSearch, SolvesTheSubtractionGameWithHelperThreads) {
  expect_solved({.hash_mb = 1, .threads = 3, .reductions = true});
}

TEST(PvsSearch, TheTableHasTheSizeAsked) {
  const TranspositionTable table(4);
  EXPECT_EQ(table.entries(), (std::size_t{4} << 20) / 24);
  EXPECT_EQ(table.bytes(), table.entries() * 24);
}

TEST(TranspositionTable, KeepsWhatItStoredAndMissesOtherPositions) {
  TranspositionTable table(1);
  table.store(0x1234567890ABCDEFULL, 17, -0.25, 5, Bound::kLower);
  TableHit hit;
  ASSERT_TRUE(table.probe(0x1234567890ABCDEFULL, hit));
  EXPECT_EQ(hit.move, 17);
  EXPECT_EQ(hit.value, -0.25);
  EXPECT_EQ(hit.depth, 5);
  EXPECT_EQ(hit.bound, Bound::kLower);
  EXPECT_FALSE(table.probe(0x1234567890ABCDEEULL, hit));
  // A shallower entry of another position in the same bucket does not evict
  // the deep one; both are found.
  const std::uint64_t other = 0x1234567890ABCDEFULL ^ 2;  // same high bits: same bucket
  table.store(other, 3, 0.5, 1, Bound::kExact);
  ASSERT_TRUE(table.probe(0x1234567890ABCDEFULL, hit));
  EXPECT_EQ(hit.depth, 5);
  ASSERT_TRUE(table.probe(other, hit));
  EXPECT_EQ(hit.move, 3);
}

}  // namespace
}  // namespace tabula
