// The game interface every Tabula game implements, as a C++20 concept.
//
// A game is a small class holding its fixed parameters (board size, rule options)
// with const member functions over a State value type. Algorithms (solver, learner,
// perft, search) are templates over this concept, so the hot loops inline the
// rules; tools that pick a game by name at run time use the type-erased DynGame
// (dyn_game.h) built from the same class.
//
// Contract of each operation (s is a State produced by this game):
//   initial_state()        the standard start position.
//   current_player(s)      0 .. kNumPlayers-1; unspecified if s is terminal.
//   is_terminal(s)         true iff the game is over.
//   legal_moves(s, out)    clears out and fills it with every legal move, each a dense
//                          integer in [0, num_distinct_moves()); if s is not terminal
//                          there is at least one. Order is deterministic.
//   apply(s, m, rng)       m must be legal in s. Changes s to the successor and returns
//                          the immediate reward to the player who moved (board games:
//                          the final result from the mover's view when the move ends
//                          the game, else 0). Only stochastic games draw from rng.
//   result(s, p)           s terminal: player p's final outcome (two-player zero-sum
//                          games: +1 win, 0 draw, -1 loss; results sum to zero).
//   move_to_text(s, m)     the move in the game's notation (m legal in s).
//   parse_move(s, text)    the legal move `text` names in s, or an error naming the move
//                          and the position; never asserts on bad text.
//   to_text(s)             the state in the game's position notation; parse_state
//                          of it gives back an equal state (same key()).
//   parse_state(text)      the state, or an error saying what is wrong with text.
//   render(s)              a multi-line drawing for terminals.
//   hash(s)                deterministic 64-bit Zobrist hash of s (fixed-seed keys).
//   key(s)                 exact key: equal iff the states are equal.
//   canonical(s)           exact key with the game's symmetries folded: equal iff the
//                          states are symmetric images of one another; its hash is
//                          the Zobrist hash of the canonical image, and its transform
//                          maps moves of s into the canonical frame.
//   to_canonical(m, t) / from_canonical(m, t)
//                          move mapping through transform t; inverse of each other.
//   state_space_size()     how many positions are reachable from the start(s): exact,
//                          or an estimate of the order of magnitude (a double:
//                          checkers has about 5 x 10^20). Algorithms that visit every
//                          position (solver.h) refuse at once a game over their limit,
//                          instead of running for hours into it.
#pragma once

#include <array>
#include <cassert>
#include <concepts>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "engine/result.h"
#include "engine/rng.h"

namespace tabula {

using Move = std::int32_t;
inline constexpr Move kNoMove = -1;

// Fixed-capacity vector: move lists live on the stack, no heap allocation per node.
template <class T, int Capacity>
class FixedVector {
 public:
  static constexpr int kCapacity = Capacity;
  void clear() { size_ = 0; }
  void push_back(T value) {
    assert(size_ < Capacity);
    items_[size_++] = value;
  }
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T operator[](int i) const {
    assert(i >= 0 && i < size_);
    return items_[i];
  }
  T& operator[](int i) {
    assert(i >= 0 && i < size_);
    return items_[i];
  }
  const T* begin() const { return items_.data(); }
  const T* end() const { return items_.data() + size_; }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + size_; }

 private:
  std::array<T, Capacity> items_;
  int size_ = 0;
};

template <int Capacity>
using MoveList = FixedVector<Move, Capacity>;

// A state's key with symmetries folded. `bytes` is short (the key types of all
// Tabula games fit std::string's small-buffer, so building one does not allocate).
struct Canonical {
  std::string bytes;
  std::uint64_t hash = 0;
  int transform = 0;  // 0 is the identity
};

// Game parameters as given on the command line (`--param slip=0.2`) and stored with
// a model. Games reject unknown names and bad values with an error.
using GameParams = std::map<std::string, std::string>;

template <class G>
concept Game = requires(const G& game, typename G::State& state, const typename G::State& cstate,
                        Move move, Rng& rng, int player, std::string_view text,
                        typename G::Moves& moves) {
  typename G::State;
  typename G::Moves;  // a MoveList<N> big enough for any position
  { G::kName } -> std::convertible_to<std::string_view>;
  { G::kNumPlayers } -> std::convertible_to<int>;
  requires std::copyable<typename G::State>;
  { game.num_distinct_moves() } -> std::convertible_to<int>;
  { game.initial_state() } -> std::same_as<typename G::State>;
  { game.current_player(cstate) } -> std::convertible_to<int>;
  { game.is_terminal(cstate) } -> std::same_as<bool>;
  {game.legal_moves(cstate, moves)};
  { game.apply(state, move, rng) } -> std::convertible_to<double>;
  { game.result(cstate, player) } -> std::convertible_to<double>;
  { game.move_to_text(cstate, move) } -> std::convertible_to<std::string>;
  { game.parse_move(cstate, text) } -> std::same_as<Result<Move>>;
  { game.to_text(cstate) } -> std::convertible_to<std::string>;
  { game.parse_state(text) } -> std::same_as<Result<typename G::State>>;
  { game.render(cstate) } -> std::convertible_to<std::string>;
  { game.hash(cstate) } -> std::same_as<std::uint64_t>;
  { game.key(cstate) } -> std::convertible_to<std::string>;
  { game.canonical(cstate) } -> std::same_as<Canonical>;
  { game.to_canonical(move, player) } -> std::same_as<Move>;
  { game.from_canonical(move, player) } -> std::same_as<Move>;
  { game.state_space_size() } -> std::convertible_to<double>;
};

// Optional: a game whose episodes start from a random state (a grid world with a
// random start field) provides `State sample_initial_state(Rng&) const`.
template <class G>
concept HasRandomStart = requires(const G& game, Rng& rng) {
  {game.sample_initial_state(rng)};
};

// Optional: a game whose rules can end it in more than one way for the same
// result names the way: `std::string_view end_reason(const State&) const` gives
// "" when the position decided it and a short name otherwise (checkers:
// "forty_move", "repetition" for its draws). Shown to players with the result.
template <class G>
concept HasEndReason = requires(const G& game, const typename G::State& state) {
  { game.end_reason(state) } -> std::convertible_to<std::string_view>;
};

// Optional: a game whose positions may be unfit for a static evaluation says
// which are fit: `bool is_quiet(const State&) const` (checkers: no capture is
// pending). The search (engine/pvs.h) searches an unquiet position on at its
// depth limit instead of evaluating it.
template <class G>
concept HasQuietness = Game<G> && requires(const G& game, const typename G::State& state) {
  { game.is_quiet(state) } -> std::same_as<bool>;
};

template <Game G>
typename G::State start_state(const G& game, Rng& rng) {
  if constexpr (HasRandomStart<G>) {
    return game.sample_initial_state(rng);
  } else {
    (void)rng;
    return game.initial_state();
  }
}

}  // namespace tabula
