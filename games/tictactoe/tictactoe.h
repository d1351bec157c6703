// Tic-tac-toe.
//
// Cells are numbered 0-8 row-major from the top-left; a move is the cell number
// and its text notation is that digit ("4" is the centre). X (player 0) moves
// first. A position's text is its three rows top to bottom, `X`, `O` or `.` per
// cell, rows separated by `/`: "X.O/.X./..O"; the side to move follows from the
// piece counts. parse_state also accepts the nine cells without slashes and lower
// case.
//
// The board is two 9-bit masks. The 8 symmetries of the square (rotations and
// reflections, the dihedral group D4) are folded in the canonical key: the
// canonical image is the symmetric image with the smallest (x, o) masks.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/game.h"

namespace tabula::tictactoe {

struct State {
  std::uint16_t x = 0;  // cells held by X, bit i = cell i
  std::uint16_t o = 0;
  friend bool operator==(const State&, const State&) = default;
};

inline constexpr int kNumCells = 9;
inline constexpr int kNumSymmetries = 8;

namespace detail {

// kSymmetry[t][c]: where symmetry t sends cell c. Rotations by 0/90/180/270
// degrees, then the same after a left-right mirror.
constexpr std::array<std::array<int, kNumCells>, kNumSymmetries> make_symmetries() {
  std::array<std::array<int, kNumCells>, kNumSymmetries> table{};
  for (int t = 0; t < kNumSymmetries; ++t) {
    for (int c = 0; c < kNumCells; ++c) {
      int row = c / 3, col = c % 3;
      if (t >= 4) col = 2 - col;  // mirror first
      for (int r = 0; r < t % 4; ++r) {
        const int new_row = col, new_col = 2 - row;  // rotate 90 degrees clockwise
        row = new_row;
        col = new_col;
      }
      table[t][c] = row * 3 + col;
    }
  }
  return table;
}
inline constexpr auto kSymmetry = make_symmetries();

constexpr std::array<std::array<int, kNumCells>, kNumSymmetries> invert(
    const std::array<std::array<int, kNumCells>, kNumSymmetries>& table) {
  std::array<std::array<int, kNumCells>, kNumSymmetries> inverse{};
  for (int t = 0; t < kNumSymmetries; ++t)
    for (int c = 0; c < kNumCells; ++c) inverse[t][table[t][c]] = c;
  return inverse;
}
inline constexpr auto kInverse = invert(kSymmetry);

// kMaskImage[t][mask]: the 9-bit mask after symmetry t.
constexpr auto make_mask_images() {
  std::array<std::array<std::uint16_t, 512>, kNumSymmetries> images{};
  for (int t = 0; t < kNumSymmetries; ++t)
    for (int mask = 0; mask < 512; ++mask) {
      int image = 0;
      for (int c = 0; c < kNumCells; ++c)
        if (mask & (1 << c)) image |= 1 << kSymmetry[t][c];
      images[t][mask] = static_cast<std::uint16_t>(image);
    }
  return images;
}
inline constexpr auto kMaskImage = make_mask_images();

inline constexpr std::array<std::uint16_t, 8> kLines = {0007, 0070, 0700,  // rows
                                                        0111, 0222, 0444,  // columns
                                                        0421, 0124};       // diagonals

constexpr bool has_line(std::uint16_t mask) {
  for (std::uint16_t line : kLines)
    if ((mask & line) == line) return true;
  return false;
}

// Zobrist hash of a whole mask for each piece, precomputed per mask: hash = X ^ O.
constexpr auto make_mask_hashes(std::uint64_t seed) {
  const auto keys = zobrist_keys<kNumCells>(seed);
  std::array<std::uint64_t, 512> hashes{};
  for (int mask = 0; mask < 512; ++mask)
    for (int c = 0; c < kNumCells; ++c)
      if (mask & (1 << c)) hashes[mask] ^= keys[c];
  return hashes;
}
inline constexpr auto kHashX = make_mask_hashes(0x7F4A7C15C0FFEE01ULL);
inline constexpr auto kHashO = make_mask_hashes(0x2545F4914F6CDD1DULL);

}  // namespace detail

class TicTacToe {
 public:
  using State = tictactoe::State;
  using Moves = MoveList<kNumCells>;
  static constexpr std::string_view kName = "tictactoe";
  static constexpr int kNumPlayers = 2;

  static Result<TicTacToe> create(const GameParams& params);

  int num_distinct_moves() const { return kNumCells; }
  State initial_state() const { return {}; }
  double state_space_size() const { return 5478; }  // reachable positions (REFERENCES.md)

  int current_player(const State& s) const {
    return std::popcount(s.x) > std::popcount(s.o) ? 1 : 0;
  }
  bool winner_exists(const State& s) const {
    return detail::has_line(s.x) || detail::has_line(s.o);
  }
  bool is_terminal(const State& s) const { return (s.x | s.o) == 0777 || winner_exists(s); }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    if (is_terminal(s)) return;
    for (unsigned empty = ~(s.x | s.o) & 0777u; empty; empty &= empty - 1)
      out.push_back(std::countr_zero(empty));
  }
  double apply(State& s, Move move, Rng&) const {
    const auto bit = static_cast<std::uint16_t>(1u << move);
    std::uint16_t& mine = current_player(s) == 0 ? s.x : s.o;
    mine |= bit;
    return detail::has_line(mine) ? 1.0 : 0.0;  // a move can only win for its mover
  }
  double result(const State& s, int player) const {
    const double x_score = detail::has_line(s.x) ? 1.0 : detail::has_line(s.o) ? -1.0 : 0.0;
    return player == 0 ? x_score : -x_score;
  }

  std::string move_to_text(const State&, Move move) const { return std::to_string(move); }
  Result<Move> parse_move(const State& s, std::string_view text) const;
  std::string to_text(const State& s) const;
  Result<State> parse_state(std::string_view text) const;
  std::string render(const State& s) const;

  std::uint64_t hash(const State& s) const { return detail::kHashX[s.x] ^ detail::kHashO[s.o]; }
  std::string key(const State& s) const { return pack(s); }
  Canonical canonical(const State& s) const {
    int best = 0;
    std::uint32_t best_code = code(s);
    for (int t = 1; t < kNumSymmetries; ++t) {
      const std::uint32_t c = code(image(s, t));
      if (c < best_code) {
        best_code = c;
        best = t;
      }
    }
    const State canon = image(s, best);
    return {pack(canon), hash(canon), best};
  }
  Move to_canonical(Move move, int transform) const { return detail::kSymmetry[transform][move]; }
  Move from_canonical(Move move, int transform) const { return detail::kInverse[transform][move]; }

  static State image(const State& s, int transform) {
    return {detail::kMaskImage[transform][s.x], detail::kMaskImage[transform][s.o]};
  }

 private:
  static std::uint32_t code(const State& s) { return (std::uint32_t{s.x} << 9) | s.o; }
  // Exact key: the two masks, 18 bits, in three bytes.
  static std::string pack(const State& s) {
    const std::uint32_t c = code(s);
    return std::string{static_cast<char>(c & 0xFF), static_cast<char>((c >> 8) & 0xFF),
                       static_cast<char>(c >> 16)};
  }
};

static_assert(Game<TicTacToe>);

}  // namespace tabula::tictactoe
