#include "games/checkers/movegen.h"

#include <cassert>

namespace tabula::checkers {
namespace {

// Population count of two 32-bit masks at once (SWAR, Hacker's Delight 5-1):
// the portable x86-64 baseline has no POPCNT instruction, and GCC's library
// call for std::popcount took 14% of a bulk perft profile.
constexpr int popcount_pair(Mask low, Mask high) {
  std::uint64_t x = low | static_cast<std::uint64_t>(high) << 32;
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
  return static_cast<int>((x * 0x0101010101010101ULL) >> 56);
}
static_assert(popcount_pair(0xFFFFFFFFu, 0x80000001u) == 34);

// The pieces of the side to move that may go in direction d: all of them
// forward, kings only backward.
template <int Side>
Mask movers(const Board& b, int d) {
  const Mask own = Side == kBlack ? b.black : b.white;
  return is_forward(Side, d) ? own : own & b.kings;
}

// Pieces with at least one capture: the neighbour in some direction holds an
// opponent's piece and the square behind it is empty.
template <int Side>
Mask jumpers(const Board& b) {
  const Mask opp = Side == kBlack ? b.white : b.black;
  const Mask empty = b.empty();
  Mask result = 0;
  for (int d = 0; d < kNumDirections; ++d) {
    result |= movers<Side>(b, d) & kShifts.jump_from[d] & step_sources(opp, d) &
              shift(empty, -kShifts.jump[d]);
  }
  return result;
}

// Depth-first search of the jump paths of one piece. With kWrite the completed
// paths go to `out`, otherwise they are only counted.
template <int Side, bool kWrite>
class JumpSearch {
 public:
  JumpSearch(const Board& b, int from, MoveBuffer* out)
      : empty_(b.empty() | bit(from)),  // the start square is empty once the piece left
        king_((b.kings & bit(from)) != 0),
        from_(static_cast<std::uint8_t>(from)),
        out_(out) {}

  int run(Mask opp) {
    search(from_, opp, 0, 0, 0);
    return count_;
  }

 private:
  void search(int square, Mask opp, Mask captured, std::uint32_t directions, int jumps) {
    bool extended = false;
    for (int d = 0; d < kNumDirections; ++d) {
      if (!king_ && !is_forward(Side, d)) continue;
      const int land = kGeometry.jump_land[square][d];
      if (land < 0) continue;
      const Mask over = bit(kGeometry.neighbour[square][d]);
      // A captured piece is gone from `opp`, so it cannot be jumped twice. (Its
      // square is never a landing square: landings keep the parity of the start.)
      if (!(opp & over) || !(empty_ & bit(land))) continue;
      extended = true;
      const std::uint32_t next_directions = directions | static_cast<std::uint32_t>(d)
                                                             << (2 * jumps);
      if (!king_ && (bit(land) & crown_row(Side))) {
        emit(land, captured | over, next_directions, jumps + 1);  // crowning ends the move
      } else {
        search(land, opp & ~over, captured | over, next_directions, jumps + 1);
      }
    }
    if (!extended && jumps > 0) emit(square, captured, directions, jumps);
  }

  void emit(int to, Mask captured, std::uint32_t directions, int jumps) {
    if constexpr (kWrite) {
      assert(out_->size < kMaxMoves);
      if (out_->size == kMaxMoves) return;
      out_->moves[out_->size++] = {captured, directions, from_, static_cast<std::uint8_t>(to),
                                   static_cast<std::uint8_t>(jumps)};
    }
    ++count_;
  }

  const Mask empty_;
  const bool king_;
  const std::uint8_t from_;
  MoveBuffer* out_;
  int count_ = 0;
};

template <int Side>
void generate(const Board& b, MoveBuffer& out) {
  out.size = 0;
  const Mask opp = Side == kBlack ? b.white : b.black;
  if (Mask j = jumpers<Side>(b)) {
    for (; j; j &= j - 1) JumpSearch<Side, true>(b, std::countr_zero(j), &out).run(opp);
    return;
  }
  const Mask empty = b.empty();
  for (int d = 0; d < kNumDirections; ++d) {
    for (Mask m = movers<Side>(b, d) & step_sources(empty, d); m; m &= m - 1) {
      const int from = std::countr_zero(m);
      out.moves[out.size++] = {0, static_cast<std::uint32_t>(d), static_cast<std::uint8_t>(from),
                               static_cast<std::uint8_t>(step_target(from, d)), 0};
    }
  }
}

template <int Side>
int count(const Board& b) {
  const Mask opp = Side == kBlack ? b.white : b.black;
  if (Mask j = jumpers<Side>(b)) {
    int n = 0;
    for (; j; j &= j - 1) n += JumpSearch<Side, false>(b, std::countr_zero(j), nullptr).run(opp);
    return n;
  }
  const Mask empty = b.empty();
  return popcount_pair(movers<Side>(b, 0) & step_sources(empty, 0),
                       movers<Side>(b, 1) & step_sources(empty, 1)) +
         popcount_pair(movers<Side>(b, 2) & step_sources(empty, 2),
                       movers<Side>(b, 3) & step_sources(empty, 3));
}

template <int Side>
bool any_move(const Board& b) {
  if (jumpers<Side>(b)) return true;
  const Mask empty = b.empty();
  for (int d = 0; d < kNumDirections; ++d) {
    if (movers<Side>(b, d) & step_sources(empty, d)) return true;
  }
  return false;
}

template <int Side>
Board make(const Board& b, const NativeMove& move) {
  Board next = b;
  const Mask from = bit(move.from), to = bit(move.to);
  Mask& own = Side == kBlack ? next.black : next.white;
  Mask& opp = Side == kBlack ? next.white : next.black;
  own = (own & ~from) | to;  // not an xor: a king's loop may end on its start square
  opp &= ~move.captured;
  next.kings &= ~move.captured;
  if (next.kings & from) {
    next.kings = (next.kings & ~from) | to;
  } else if (to & crown_row(Side)) {
    next.kings |= to;
  }
  next.side = static_cast<std::uint8_t>(Side ^ 1);
  return next;
}

template <int Side, bool kBulk>
std::uint64_t perft_from(const Board& b, int depth) {
  if (depth == 0) return 1;
  if (kBulk && depth == 1) return static_cast<std::uint64_t>(count<Side>(b));
  MoveBuffer moves;
  generate<Side>(b, moves);
  std::uint64_t leaves = 0;
  for (int i = 0; i < moves.size; ++i) {
    leaves += perft_from<Side ^ 1, kBulk>(make<Side>(b, moves.moves[i]), depth - 1);
  }
  return leaves;
}

}  // namespace

void generate_moves(const Board& board, MoveBuffer& out) {
  board.side == kBlack ? generate<kBlack>(board, out) : generate<kWhite>(board, out);
}

int count_moves(const Board& board) {
  return board.side == kBlack ? count<kBlack>(board) : count<kWhite>(board);
}

bool has_moves(const Board& board) {
  return board.side == kBlack ? any_move<kBlack>(board) : any_move<kWhite>(board);
}

bool has_captures(const Board& board) {
  return (board.side == kBlack ? jumpers<kBlack>(board) : jumpers<kWhite>(board)) != 0;
}

Board make_move(const Board& board, const NativeMove& move) {
  return board.side == kBlack ? make<kBlack>(board, move) : make<kWhite>(board, move);
}

std::uint64_t perft(const Board& board, int depth, bool bulk) {
  if (board.side == kBlack) {
    return bulk ? perft_from<kBlack, true>(board, depth) : perft_from<kBlack, false>(board, depth);
  }
  return bulk ? perft_from<kWhite, true>(board, depth) : perft_from<kWhite, false>(board, depth);
}

}  // namespace tabula::checkers
