// The move generator against the published perft counts of English draughts
// from the start position (Aart Bik; OEIS A133046; every jump path counted).
#include "games/checkers/movegen.h"

#include <gtest/gtest.h>

#include <array>

namespace tabula::checkers {
namespace {

constexpr std::array<std::uint64_t, 10> kStartPerft = {1,    7,     49,     302,    1469,
                                                       7361, 36768, 179740, 845931, 3963680};

TEST(CheckersMovegen, StartPerftMatchesPublishedCountsToDepth9) {
  for (int depth = 0; depth <= 9; ++depth) {
    EXPECT_EQ(perft(kStartBoard, depth, true), kStartPerft[depth]) << "depth " << depth;
  }
}

TEST(CheckersMovegen, PerftWithoutBulkCountingAgrees) {
  for (int depth = 0; depth <= 7; ++depth) {
    EXPECT_EQ(perft(kStartBoard, depth, false), kStartPerft[depth]) << "depth " << depth;
  }
}

}  // namespace
}  // namespace tabula::checkers
