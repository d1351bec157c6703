// English draughts board geometry and the bitboard position.
//
// The 32 dark squares carry the standard PDN numbers 1-32; square s is bit s-1
// of a 32-bit mask. Seen from White's side, 1-4 are the far row (b8, d8, f8, h8)
// and 29-32 the near row (a1, c1, e1, g1). Black's men start on 1-12 and move
// toward 29-32, White's on 21-32 and move toward 1-4; Black moves first.
//
// With this numbering a step to a diagonal neighbour is a shift by 3, 4 or 5
// depending on the parity of the row (the classic layout of bitboard checkers
// programs, e.g. J. Kreuzer, "Checkers Bitboard Tutorial"). All masks and shift
// amounts below are derived at compile time from the geometry, not typed in.
#pragma once

#include <array>
#include <bit>
#include <cstdint>

namespace tabula::checkers {

using Mask = std::uint32_t;

inline constexpr int kNumSquares = 32;
inline constexpr int kBlack = 0;  // player 0, moves first
inline constexpr int kWhite = 1;

// Directions as (row step, column step), rows counted from Black's side (row 0
// holds squares 1-4). Opposite directions differ in both bits (d ^ 3), and so do
// a direction and its image under the 180-degree rotation.
enum Direction : int { kDownLeft = 0, kDownRight = 1, kUpLeft = 2, kUpRight = 3 };
inline constexpr int kNumDirections = 4;
constexpr int opposite(int direction) {
  return direction ^ 3;
}
constexpr bool is_down(int direction) {
  return direction < 2;
}
// Men move forward only: Black down (toward 29-32), White up.
constexpr bool is_forward(int side, int direction) {
  return side == kBlack ? is_down(direction) : !is_down(direction);
}

constexpr int row_of(int index) {
  return index / 4;
}
constexpr int column_of(int index) {
  return row_of(index) % 2 == 0 ? 2 * (index % 4) + 1 : 2 * (index % 4);
}
// Index (square - 1) at (row, column), or -1 off the board or on a light square.
constexpr int index_at(int row, int column) {
  if (row < 0 || row > 7 || column < 0 || column > 7 || (row + column) % 2 == 0) return -1;
  return row * 4 + column / 2;
}
constexpr int step(int index, int direction, int distance) {
  const int rows = is_down(direction) ? distance : -distance;
  const int columns = direction % 2 == 0 ? -distance : distance;
  return index_at(row_of(index) + rows, column_of(index) + columns);
}

struct Geometry {
  std::array<std::array<std::int8_t, kNumDirections>, kNumSquares> neighbour{};  // -1: none
  std::array<std::array<std::int8_t, kNumDirections>, kNumSquares> jump_land{};  // -1: none
};
constexpr Geometry make_geometry() {
  Geometry g;
  for (int i = 0; i < kNumSquares; ++i)
    for (int d = 0; d < kNumDirections; ++d) {
      g.neighbour[i][d] = static_cast<std::int8_t>(step(i, d, 1));
      g.jump_land[i][d] = static_cast<std::int8_t>(step(i, d, 2));
    }
  return g;
}
inline constexpr Geometry kGeometry = make_geometry();

constexpr Mask bit(int index) {
  return Mask{1} << index;
}
inline constexpr Mask kEvenRows = 0x0F0F0F0Fu;  // rows 0, 2, 4, 6 (squares 1-4, 9-12, ...)
inline constexpr Mask kOddRows = ~kEvenRows;
// The row where a man of `side` is crowned.
constexpr Mask crown_row(int side) {
  return side == kBlack ? 0xF0000000u : 0x0000000Fu;
}

// A signed shift: left for positive amounts.
constexpr Mask shift(Mask mask, int amount) {
  return amount >= 0 ? mask << amount : mask >> -amount;
}

// Shift tables per direction: a step from an even-row square is a shift by
// kStepEven[d], from an odd-row square by kStepOdd[d]; kStepFrom[d] holds the
// squares that have a neighbour in direction d. A jump lands at a shift of
// kJumpShift[d] from any square in kJumpFrom[d].
struct Shifts {
  std::array<int, kNumDirections> step_even{}, step_odd{}, jump{};
  std::array<Mask, kNumDirections> step_from{}, jump_from{};
};
constexpr Shifts make_shifts() {
  Shifts s;
  for (int d = 0; d < kNumDirections; ++d) {
    s.step_even[d] = s.step_odd[d] = s.jump[d] = 0;
    for (int i = 0; i < kNumSquares; ++i) {
      const int n = kGeometry.neighbour[i][d], j = kGeometry.jump_land[i][d];
      if (n >= 0) {
        s.step_from[d] |= bit(i);
        (row_of(i) % 2 == 0 ? s.step_even : s.step_odd)[d] = n - i;
      }
      if (j >= 0) {
        s.jump_from[d] |= bit(i);
        s.jump[d] = j - i;
      }
    }
  }
  return s;
}
inline constexpr Shifts kShifts = make_shifts();

// The shifts really are uniform per row parity (checked over every square).
constexpr bool shifts_are_uniform() {
  for (int i = 0; i < kNumSquares; ++i)
    for (int d = 0; d < kNumDirections; ++d) {
      const int n = kGeometry.neighbour[i][d], j = kGeometry.jump_land[i][d];
      const int even_or_odd = row_of(i) % 2 == 0 ? kShifts.step_even[d] : kShifts.step_odd[d];
      if (n >= 0 && n - i != even_or_odd) return false;
      if (j >= 0 && j - i != kShifts.jump[d]) return false;
    }
  return true;
}
static_assert(shifts_are_uniform());

// The squares that reach `targets` by one step in direction d: for each source
// row parity, shift the targets back.
constexpr Mask step_sources(Mask targets, int d) {
  return kShifts.step_from[d] & ((kEvenRows & shift(targets, -kShifts.step_even[d])) |
                                 (kOddRows & shift(targets, -kShifts.step_odd[d])));
}
constexpr int step_target(int index, int d) {
  return index + (row_of(index) % 2 == 0 ? kShifts.step_even[d] : kShifts.step_odd[d]);
}

// 180-degree rotation: square s <-> 33 - s, i.e. bit i <-> bit 31 - i.
constexpr Mask rotate(Mask mask) {
  mask = ((mask >> 1) & 0x55555555u) | ((mask & 0x55555555u) << 1);
  mask = ((mask >> 2) & 0x33333333u) | ((mask & 0x33333333u) << 2);
  mask = ((mask >> 4) & 0x0F0F0F0Fu) | ((mask & 0x0F0F0F0Fu) << 4);
  mask = ((mask >> 8) & 0x00FF00FFu) | ((mask & 0x00FF00FFu) << 8);
  return (mask >> 16) | (mask << 16);
}
static_assert(rotate(1u) == 0x80000000u && rotate(0x0000000Fu) == 0xF0000000u);

// The position on the board: three masks and the side to move. Draw-rule
// counters live in checkers::State (checkers.h).
struct Board {
  Mask black = 0;
  Mask white = 0;
  Mask kings = 0;  // subset of black | white
  std::uint8_t side = kBlack;
  friend bool operator==(const Board&, const Board&) = default;

  Mask own() const { return side == kBlack ? black : white; }
  Mask opponent() const { return side == kBlack ? white : black; }
  Mask empty() const { return ~(black | white); }
};

// The standard start: Black on 1-12, White on 21-32, Black to move.
inline constexpr Board kStartBoard{0x00000FFFu, 0xFFF00000u, 0, kBlack};

// The colour-flipped, rotated image: Black's pieces become White's on the
// rotated squares and the other side moves.
constexpr Board flip(const Board& b) {
  return {rotate(b.white), rotate(b.black), rotate(b.kings), static_cast<std::uint8_t>(b.side ^ 1)};
}

}  // namespace tabula::checkers
