// The tabular Q-learner on checkers endgames, from an empty table, checked
// against the endgame database (the checkers version of the grid world's Q
// against value iteration's Q*): after training from uniformly random starts of
// a signature, the greedy move keeps the database's value in every position and
// the learned value has its sign in at least 99.9% of them.
// endgame_learning_slow_test.cc does every 3-piece signature.
#include <gtest/gtest.h>

#include "games/checkers/endgame_learning_check.h"

namespace tabula::checkers {
namespace {

TEST(CheckersEndgameLearning, TwoKingsAgainstOneAreLearnedExactly) {
  const EndgameEvaluation e = testing::train_and_evaluate("2K1K", 500'000);
  EXPECT_EQ(e.positions, 29'758);  // 2 x 14,880 placements, less 2 without a move
  EXPECT_EQ(e.value_kept, e.positions);
  EXPECT_GE(static_cast<double>(e.sign_agrees), 0.999 * static_cast<double>(e.positions));
}

}  // namespace
}  // namespace tabula::checkers
