// The endgame tests' independent check of the database: a depth-limited
// forward search over the board rules (the move generator, no database, no
// draw rules) that proves or refutes "the side to move forces a win within d
// plies" and "the side to move loses within d plies whatever it does". Results
// are cached per board as bounds (a win within d is a win within any more), so
// the many deep proofs of one signature share their subtrees. Test-only.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "games/checkers/board.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers::testing {

class ForwardSolver {
 public:
  // The side to move can force a win (the opponent left without a move) within
  // d plies.
  bool wins_within(const Board& b, int d) {
    if (d < 1) return false;
    if (const Bounds& known = at(b); d >= known.win_true)
      return true;
    else if (d <= known.win_false)
      return false;
    MoveBuffer moves;
    generate_moves(b, moves);
    bool win = false;
    for (int m = 0; m < moves.size && !win; ++m) {
      win = loses_within(make_move(b, moves.moves[m]), d - 1);
    }
    Bounds& bounds = at(b);  // again: the recursion may have grown the table
    if (win)
      bounds.win_true = std::min<std::int16_t>(bounds.win_true, static_cast<std::int16_t>(d));
    else
      bounds.win_false = std::max<std::int16_t>(bounds.win_false, static_cast<std::int16_t>(d));
    return win;
  }

  // The side to move loses within d plies whatever it plays (at once if it has
  // no move).
  bool loses_within(const Board& b, int d) {
    if (d < 0) return false;
    if (const Bounds& known = at(b); d >= known.loss_true)
      return true;
    else if (d <= known.loss_false)
      return false;
    MoveBuffer moves;
    generate_moves(b, moves);
    bool loss = true;
    for (int m = 0; m < moves.size && loss; ++m) {
      loss = wins_within(make_move(b, moves.moves[m]), d - 1);
    }
    Bounds& bounds = at(b);
    if (loss)
      bounds.loss_true = std::min<std::int16_t>(bounds.loss_true, static_cast<std::int16_t>(d));
    else
      bounds.loss_false = std::max<std::int16_t>(bounds.loss_false, static_cast<std::int16_t>(d));
    return loss;
  }

  std::size_t cached() const { return used_; }
  void clear() {
    slots_.assign(kInitialSlots, Slot{});
    used_ = 0;
  }

 private:
  struct Bounds {
    // Smallest d proven, largest d refuted (bounded by the plies a database
    // distance can have).
    std::int16_t win_true = kUnknown, win_false = -1;
    std::int16_t loss_true = kUnknown, loss_false = -1;
  };
  static constexpr std::int16_t kUnknown = 0x7FFF;
  struct Slot {
    std::uint64_t pieces = 0, kings = 0;  // pieces == 0: empty (a cached board has a piece)
    Bounds bounds;
  };
  static constexpr std::size_t kInitialSlots = std::size_t{1} << 16;

  // The bounds of `b`, inserted if new. An open-addressing table (linear
  // probing, at most half full): several times faster than std::unordered_map
  // here. References stay valid until the next insertion.
  Bounds& at(const Board& b) {
    const std::uint64_t pieces = b.black | std::uint64_t{b.white} << 32;
    const std::uint64_t kings = b.kings | std::uint64_t{b.side} << 32;
    std::uint64_t h = pieces * 0x9E3779B97F4A7C15ULL ^ (kings + 0x632BE59BD9B4E019ULL);
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 32;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = h & mask;; i = (i + 1) & mask) {
      Slot& slot = slots_[i];
      if (slot.pieces == pieces && slot.kings == kings) return slot.bounds;
      if (slot.pieces == 0) {
        if (2 * (used_ + 1) > slots_.size()) {
          grow();
          return at(b);
        }
        ++used_;
        slot.pieces = pieces;
        slot.kings = kings;
        return slot.bounds;
      }
    }
  }

  void grow() {
    std::vector<Slot> old(slots_.size() * 2);
    old.swap(slots_);
    const std::size_t mask = slots_.size() - 1;
    for (const Slot& slot : old) {
      if (slot.pieces == 0) continue;
      std::uint64_t h = slot.pieces * 0x9E3779B97F4A7C15ULL ^ (slot.kings + 0x632BE59BD9B4E019ULL);
      h ^= h >> 29;
      h *= 0xBF58476D1CE4E5B9ULL;
      h ^= h >> 32;
      std::size_t i = h & mask;
      while (slots_[i].pieces != 0) i = (i + 1) & mask;
      slots_[i] = slot;
    }
  }

  std::vector<Slot> slots_ = std::vector<Slot>(kInitialSlots);
  std::size_t used_ = 0;
};

}  // namespace tabula::checkers::testing
