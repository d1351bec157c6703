// The checkers position as an n-tuple network sees it (engine/features.h).
//
// From the view of the side to move: a White-to-move position is first turned
// into its colour-flipped, rotated image (the rules' one symmetry, board.h), so
// the network learns one value function for both colours, always for a side
// moving toward 29-32. Cells 0-31 hold each square (0 empty, 1 own man, 2 own
// king, 3 the opponent's man, 4 its king); cells 32-35 the counts of own men,
// own kings, the opponent's men and kings (0-12). These are the board and
// nothing computed from it beyond counting: no hand-set weights.
//
// Tuples: every block of three consecutive rows by two neighbouring squares of
// each row (18 tuples of 6 squares, 5^6 weights each): they overlap, so every
// square's neighbourhood is seen by several; and the four counts together
// (13^4 weights), a learned material table. 309,811 weights, 1.2 MB.
#include "games/checkers/checkers.h"

namespace tabula::checkers {

namespace {
constexpr int kSquareCells = kNumSquares;
constexpr int kCountCells = 4;
}  // namespace

NTupleLayout Checkers::ntuple_layout() const {
  NTupleLayout layout;
  layout.cardinality.assign(kSquareCells, 5);
  layout.cardinality.insert(layout.cardinality.end(), kCountCells, 13);
  for (int row = 0; row + 2 < 8; ++row) {
    for (int column = 0; column + 1 < 4; ++column) {
      std::vector<int> tuple;
      for (int r = row; r < row + 3; ++r) {
        tuple.push_back(4 * r + column);
        tuple.push_back(4 * r + column + 1);
      }
      layout.tuples.push_back(std::move(tuple));
    }
  }
  layout.tuples.push_back({32, 33, 34, 35});
  return layout;
}

void Checkers::encode_cells(const State& s, std::uint8_t* cells) const {
  const Board b = s.board.side == kBlack ? s.board : flip(s.board);
  for (int i = 0; i < kNumSquares; ++i) {
    const Mask m = bit(i);
    const bool king = (b.kings & m) != 0;
    cells[i] = (b.black & m) ? (king ? 2 : 1) : (b.white & m) ? (king ? 4 : 3) : 0;
  }
  cells[32] = static_cast<std::uint8_t>(std::popcount(b.black & ~b.kings));
  cells[33] = static_cast<std::uint8_t>(std::popcount(b.black & b.kings));
  cells[34] = static_cast<std::uint8_t>(std::popcount(b.white & ~b.kings));
  cells[35] = static_cast<std::uint8_t>(std::popcount(b.white & b.kings));
}

}  // namespace tabula::checkers
