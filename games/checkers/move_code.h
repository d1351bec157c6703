// Integer move codes: how checkers moves become the dense integers of the Game
// concept (engine/game.h).
//
// A code names a start square and the direction of every step, so it is a pure
// function of the move's path and a symmetry maps codes without a position:
//   simple move:  code = 4 * from + direction                       (0 .. 127)
//   n jumps:      code = 128 + 32 * (offset(n) + index) + from
// where `index` numbers the direction sequence in mixed radix: the first jump
// has 4 directions, each later jump 3 (it cannot turn straight back over the
// piece it just took), and offset(n) counts the sequences of fewer jumps. At
// most 12 pieces can be taken, so kNumMoveCodes = 128 + 32 * offset(13)
// (34,012,288): sparse, but the Q-table stores (state, move) pairs sparsely.
//
// The one symmetry (colour flip + 180-degree rotation) sends square index i to
// 31 - i and each direction d to its opposite d ^ 3.
#pragma once

#include <array>
#include <cstdint>

#include "engine/game.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers {

inline constexpr int kNumSimpleCodes = kNumSquares * kNumDirections;

constexpr std::array<int, kMaxJumps + 2> make_path_offsets() {
  std::array<int, kMaxJumps + 2> offsets{};
  int sequences = 4;  // direction sequences of n jumps: 4 * 3^(n-1)
  for (int n = 1; n <= kMaxJumps; ++n) {
    offsets[n + 1] = offsets[n] + sequences;
    sequences *= 3;
  }
  return offsets;
}
inline constexpr auto kPathOffset =
    make_path_offsets();  // kPathOffset[n]: sequences shorter than n
inline constexpr int kNumMoveCodes = kNumSimpleCodes + kNumSquares * kPathOffset[kMaxJumps + 1];

// A move's path: start square index, number of jumps (0: a simple move) and the
// step directions, 2 bits each from bit 0.
struct Path {
  int from = 0;
  int jumps = 0;
  std::uint32_t directions = 0;
};

constexpr int direction_at(std::uint32_t directions, int j) {
  return (directions >> (2 * j)) & 3;
}

constexpr Move encode(const Path& path) {
  if (path.jumps == 0) return path.from * kNumDirections + direction_at(path.directions, 0);
  int index = direction_at(path.directions, 0);
  for (int j = 1; j < path.jumps; ++j) {
    const int back = opposite(direction_at(path.directions, j - 1));
    const int d = direction_at(path.directions, j);
    index = index * 3 + (d > back ? d - 1 : d);
  }
  return kNumSimpleCodes + (kPathOffset[path.jumps] + index) * kNumSquares + path.from;
}

// The path of a code in [0, kNumMoveCodes).
constexpr Path decode(Move code) {
  Path path;
  if (code < kNumSimpleCodes) {
    path.from = code / kNumDirections;
    path.directions = static_cast<std::uint32_t>(code % kNumDirections);
    return path;
  }
  code -= kNumSimpleCodes;
  path.from = code % kNumSquares;
  int sequence = code / kNumSquares;
  int n = 1;
  while (sequence >= kPathOffset[n + 1]) ++n;
  path.jumps = n;
  int index = sequence - kPathOffset[n];
  std::array<int, kMaxJumps> digits{};
  for (int j = n - 1; j >= 1; --j) {
    digits[j] = index % 3;
    index /= 3;
  }
  int previous = index;  // the first direction
  path.directions = static_cast<std::uint32_t>(previous);
  for (int j = 1; j < n; ++j) {
    const int back = opposite(previous);
    const int d = digits[j] >= back ? digits[j] + 1 : digits[j];
    path.directions |= static_cast<std::uint32_t>(d) << (2 * j);
    previous = d;
  }
  return path;
}

constexpr Path path_of(const NativeMove& move) {
  return {move.from, move.jumps, move.directions};
}

// The code of `code` under the colour flip + rotation (an involution).
constexpr Move flip_code(Move code) {
  Path path = decode(code);
  path.from = kNumSquares - 1 - path.from;
  const int steps = path.jumps == 0 ? 1 : path.jumps;
  for (int j = 0; j < steps; ++j) path.directions ^= 3u << (2 * j);
  return encode(path);
}

static_assert(kNumMoveCodes == 34'012'288);
static_assert(decode(encode({5, 3, 0b010111})).directions == 0b010111);
static_assert(flip_code(flip_code(kNumMoveCodes - 1)) == kNumMoveCodes - 1);

}  // namespace tabula::checkers
