// Perft at depths 10 and 11 from the start (Aart Bik; OEIS A133046), with and
// without bulk counting at depth 10. Behind the `slow` label.
#include <gtest/gtest.h>

#include "games/checkers/movegen.h"

namespace tabula::checkers {
namespace {

TEST(CheckersPerftSlow, Depth10And11MatchPublishedCounts) {
  EXPECT_EQ(perft(kStartBoard, 10, true), 18'391'564u);
  EXPECT_EQ(perft(kStartBoard, 10, false), 18'391'564u);
  EXPECT_EQ(perft(kStartBoard, 11, true), 85'242'128u);
}

}  // namespace
}  // namespace tabula::checkers
