// The move generator against the published perft counts of English draughts
// from the start position (Aart Bik; OEIS A133046; every jump path counted),
// and against a plain 8x8-array generator written straight from the rules on
// random positions with kings, where the start position says little.
#include "games/checkers/movegen.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>

#include "engine/rng.h"
#include "games/checkers/notation.h"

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

// The reference: cells of an 8x8 array ('b', 'B', 'w', 'W', '.'), rows from
// Black's side, no bitboards and no shared tables; a move is its list of squares.
struct ArrayBoard {
  std::array<std::array<char, 8>, 8> cell;
  int side = kBlack;
};
using Path = std::vector<int>;

int square_number(int row, int column) {
  return row * 4 + column / 2 + 1;
}
bool inside(int row, int column) {
  return row >= 0 && row < 8 && column >= 0 && column < 8;
}
bool belongs_to(char piece, int side) {
  return side == kBlack ? (piece == 'b' || piece == 'B') : (piece == 'w' || piece == 'W');
}

ArrayBoard to_array(const Board& b) {
  ArrayBoard a;
  a.side = b.side;
  for (int row = 0; row < 8; ++row)
    for (int column = 0; column < 8; ++column) {
      a.cell[row][column] = '.';
      if ((row + column) % 2 == 0) continue;
      const Mask m = Mask{1} << (square_number(row, column) - 1);
      const bool king = b.kings & m;
      if (b.black & m) a.cell[row][column] = king ? 'B' : 'b';
      if (b.white & m) a.cell[row][column] = king ? 'W' : 'w';
    }
  return a;
}

void jumps_from(const ArrayBoard& a, int row, int column, int start_row, int start_column,
                std::array<std::array<bool, 8>, 8>& taken, Path& path, std::vector<Path>& out) {
  const char piece = a.cell[start_row][start_column];
  const bool king = piece == 'B' || piece == 'W';
  const int forward = a.side == kBlack ? 1 : -1;
  bool extended = false;
  for (int dr : {-1, 1})
    for (int dc : {-1, 1}) {
      if (!king && dr != forward) continue;
      const int over_row = row + dr, over_column = column + dc;
      const int land_row = row + 2 * dr, land_column = column + 2 * dc;
      if (!inside(land_row, land_column)) continue;
      const char over = a.cell[over_row][over_column];
      if (over == '.' || belongs_to(over, a.side) || taken[over_row][over_column]) continue;
      const bool start = land_row == start_row && land_column == start_column;
      if (a.cell[land_row][land_column] != '.' && !start) continue;
      extended = true;
      taken[over_row][over_column] = true;
      path.push_back(square_number(land_row, land_column));
      if (!king && land_row == (a.side == kBlack ? 7 : 0)) {
        out.push_back(path);  // crowned: the move ends
      } else {
        jumps_from(a, land_row, land_column, start_row, start_column, taken, path, out);
      }
      path.pop_back();
      taken[over_row][over_column] = false;
    }
  if (!extended && path.size() > 1) out.push_back(path);
}

std::vector<Path> reference_moves(const ArrayBoard& a) {
  std::vector<Path> captures, steps;
  const int forward = a.side == kBlack ? 1 : -1;
  for (int row = 0; row < 8; ++row)
    for (int column = 0; column < 8; ++column) {
      const char piece = a.cell[row][column];
      if (!belongs_to(piece, a.side)) continue;
      std::array<std::array<bool, 8>, 8> taken{};
      Path path{square_number(row, column)};
      jumps_from(a, row, column, row, column, taken, path, captures);
      for (int dr : {-1, 1})
        for (int dc : {-1, 1}) {
          if (piece != 'B' && piece != 'W' && dr != forward) continue;
          if (inside(row + dr, column + dc) && a.cell[row + dr][column + dc] == '.') {
            steps.push_back({square_number(row, column), square_number(row + dr, column + dc)});
          }
        }
    }
  std::vector<Path> moves = captures.empty() ? steps : captures;
  std::sort(moves.begin(), moves.end());
  return moves;
}

// The array after `path`: jumped pieces removed, a man crowned on the far row.
ArrayBoard reference_play(ArrayBoard a, const Path& path) {
  const auto row_of_square = [](int s) { return (s - 1) / 4; };
  const auto column_of_square = [](int s) {
    const int row = (s - 1) / 4;
    return 2 * ((s - 1) % 4) + (row % 2 == 0 ? 1 : 0);
  };
  const int from_row = row_of_square(path.front()), from_column = column_of_square(path.front());
  char piece = a.cell[from_row][from_column];
  a.cell[from_row][from_column] = '.';
  for (std::size_t i = 1; i < path.size(); ++i) {
    const int r0 = row_of_square(path[i - 1]), c0 = column_of_square(path[i - 1]);
    const int r1 = row_of_square(path[i]), c1 = column_of_square(path[i]);
    if (std::abs(r1 - r0) == 2) a.cell[(r0 + r1) / 2][(c0 + c1) / 2] = '.';
  }
  const int to_row = row_of_square(path.back()), to_column = column_of_square(path.back());
  if (piece == 'b' && to_row == 7) piece = 'B';
  if (piece == 'w' && to_row == 0) piece = 'W';
  a.cell[to_row][to_column] = piece;
  a.side ^= 1;
  return a;
}

// A random legal-looking position: up to 12 pieces a side, many kings, men
// never on the row where they would have been crowned.
Board random_board(Rng& rng) {
  Board b{0, 0, 0, static_cast<std::uint8_t>(rng.below(2))};
  for (int side : {kBlack, kWhite}) {
    const int pieces = 1 + static_cast<int>(rng.below(12));
    for (int placed = 0; placed < pieces;) {
      const int i = static_cast<int>(rng.below(32));
      if ((b.black | b.white) & bit(i)) continue;
      (side == kBlack ? b.black : b.white) |= bit(i);
      if (rng.below(5) < 2 || (bit(i) & crown_row(side))) b.kings |= bit(i);
      ++placed;
    }
  }
  return b;
}

TEST(CheckersMovegen, AgreesWithAnArrayGeneratorOnRandomPositions) {
  Rng rng(99);
  int positions_with_captures = 0, multi_jumps = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const Board b = random_board(rng);
    MoveBuffer buffer;
    generate_moves(b, buffer);
    std::vector<Path> mine;
    for (int i = 0; i < buffer.size; ++i) {
      mine.push_back(move_squares(buffer.moves[i]));
      multi_jumps += buffer.moves[i].jumps > 1;
      const ArrayBoard after = to_array(make_move(b, buffer.moves[i]));
      const ArrayBoard expected = reference_play(to_array(b), mine.back());
      ASSERT_EQ(after.cell, expected.cell)
          << board_to_fen(b) << " " << move_text(buffer.moves[i], true);
      ASSERT_EQ(after.side, expected.side);
    }
    std::sort(mine.begin(), mine.end());
    const std::vector<Path> reference = reference_moves(to_array(b));
    ASSERT_EQ(mine, reference) << board_to_fen(b);
    ASSERT_EQ(count_moves(b), static_cast<int>(reference.size())) << board_to_fen(b);
    ASSERT_EQ(has_moves(b), !reference.empty()) << board_to_fen(b);
    positions_with_captures += buffer.size > 0 && buffer.moves[0].jumps > 0;
  }
  // The sample really exercises captures and multi-jumps.
  EXPECT_GT(positions_with_captures, 5000);
  EXPECT_GT(multi_jumps, 1000);
}

}  // namespace
}  // namespace tabula::checkers
