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
// Cell 36 is the game's phase, from the number of pieces on the board: 0 with
// 19-24, 1 with 13-18, 2 with 8-12, 3 with 7 or fewer.
//
// Tuples (issue 27): every block of three consecutive rows by two neighbouring
// squares of each row, with the phase (18 tuples of 6 squares, 4 x 5^6 weights
// each: a pattern's worth is learned per phase, as the strongest pattern
// evaluations and per-phase networks do); they overlap, so every square's
// neighbourhood is seen by several; and the four counts together (13^4
// weights), a learned material table. 1,153,561 weights, 4.6 MB.
//
// The layout of issue 14 (the same tuples without the phase, 309,811 weights)
// reads a prefix of these cells, so its networks still load and play
// (layout_fits, engine/ntuple.h).
#include "games/checkers/checkers.h"

namespace tabula::checkers {

namespace {
constexpr int kSquareCells = kNumSquares;
constexpr int kCountCells = 4;
constexpr int kPhaseCell = kSquareCells + kCountCells;
constexpr int kPhases = 4;

constexpr std::uint8_t phase_of(int pieces) {
  return pieces >= 19 ? 0 : pieces >= 13 ? 1 : pieces >= 8 ? 2 : 3;
}
}  // namespace

NTupleLayout Checkers::ntuple_layout() const {
  NTupleLayout layout;
  layout.cardinality.assign(kSquareCells, 5);
  layout.cardinality.insert(layout.cardinality.end(), kCountCells, 13);
  layout.cardinality.push_back(kPhases);
  for (int row = 0; row + 2 < 8; ++row) {
    for (int column = 0; column + 1 < 4; ++column) {
      std::vector<int> tuple;
      for (int r = row; r < row + 3; ++r) {
        tuple.push_back(4 * r + column);
        tuple.push_back(4 * r + column + 1);
      }
      tuple.push_back(kPhaseCell);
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
  cells[kPhaseCell] = phase_of(std::popcount(b.black | b.white));
}

}  // namespace tabula::checkers
