// The bitboard move generator of English draughts and its perft.
//
// Rules implemented (ACF/WCDF): men step and capture diagonally forward, kings
// one square in every diagonal direction; capturing is mandatory, any capture may
// be chosen, a jump sequence continues to the end, and a man reaching the far row
// is crowned and stops there even in mid-sequence. A king's sequence may pass its
// own start square (empty once it left). Every distinct jump path is its own move
// (two paths capturing the same pieces and ending on the same square differ in
// notation), the convention of the published perft tables.
//
// Moves are written into a caller's fixed buffer; nothing allocates.
#pragma once

#include <cstdint>

#include "games/checkers/board.h"

namespace tabula::checkers {

// A move as the generator produces it. `directions` holds the step directions of
// the path, 2 bits each from bit 0 (one entry for a simple move); `jumps` is 0
// for a simple move. Trivial (no member initialisers), so a MoveBuffer costs
// nothing to set up.
struct NativeMove {
  Mask captured;
  std::uint32_t directions;
  std::uint8_t from;  // square index 0-31
  std::uint8_t to;
  std::uint8_t jumps;
  friend bool operator==(const NativeMove&, const NativeMove&) = default;
};

// At most 12 pieces can be captured, so a path has at most 12 jumps.
inline constexpr int kMaxJumps = 12;
// A generous bound on the legal moves of any position: 12 kings make at most 48
// simple moves, and jump paths are trails over at most 12 captured pieces; a
// hill-climbing search over positions found no more than 42 moves (34 capture
// paths). The generator asserts it and never writes past it.
inline constexpr int kMaxMoves = 1024;

struct MoveBuffer {
  NativeMove moves[kMaxMoves];
  int size = 0;
};

// Every legal move of the side to move in `board`, in a fixed order: captures
// (if any, and then only captures) by start square, then direction; else simple
// moves by direction, then start square.
void generate_moves(const Board& board, MoveBuffer& out);
// The number of legal moves, without writing them (bulk counting).
int count_moves(const Board& board);
// True iff the side to move has a legal move.
bool has_moves(const Board& board);
// True iff the side to move has a capture (and so must capture).
bool has_captures(const Board& board);
// The board after `move`, which must be legal in `board`.
Board make_move(const Board& board, const NativeMove& move);
// Leaf count of the move tree to `depth` plies (board rules only: draw rules do
// not cut the tree). `bulk` counts the last ply's moves without making them.
std::uint64_t perft(const Board& board, int depth, bool bulk);

// The uncrowned men of `side`.
inline Mask men(const Board& board, int side) {
  return (side == kBlack ? board.black : board.white) & ~board.kings;
}

}  // namespace tabula::checkers
