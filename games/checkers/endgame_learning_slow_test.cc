// The check of the Q-learner on every 3-piece signature (label
// `slow`): each trained alone from an empty table, the greedy move keeps the
// database's value everywhere and the learned value has its sign in 99.9% of
// the positions. Training on a signature covers its colour flip (both sides to
// move), so six trainings cover all twelve.
#include <gtest/gtest.h>

#include "games/checkers/endgame_learning_check.h"

namespace tabula::checkers {
namespace {

class EveryThreePieceSignature : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryThreePieceSignature, IsLearnedExactly) {
  const EndgameEvaluation e = testing::train_and_evaluate(GetParam(), 2'000'000);
  EXPECT_EQ(e.value_kept, e.positions);
  EXPECT_GE(static_cast<double>(e.sign_agrees), 0.999 * static_cast<double>(e.positions));
}

INSTANTIATE_TEST_SUITE_P(CheckersEndgameLearningSlow, EveryThreePieceSignature,
                         ::testing::Values("2K1K", "2K1M", "1K1M1K", "1K1M1M", "2M1K", "2M1M"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param);
                         });

}  // namespace
}  // namespace tabula::checkers
