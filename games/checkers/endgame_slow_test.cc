// The full check of the endgame database (label `slow`): 10,000 random
// positions of every signature up to 4 pieces (every position of a smaller
// one), half with each side to move, proved by the forward search of
// endgame_test_solver.h in exactly the database's plies; draws have no forced
// result within 15 plies. About NN minutes on one core (docs/benchmarks.md).
#include <gtest/gtest.h>

#include "games/checkers/endgame_test_check.h"

namespace tabula::checkers {
namespace {

TEST(CheckersEndgameSlow, ForwardSearchProves10000PositionsOfEverySignatureUpTo4Pieces) {
  testing::check_against_forward_search(testing::database(4), 1, 4, 10'000, 15);
}

}  // namespace
}  // namespace tabula::checkers
