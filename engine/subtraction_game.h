// The subtraction game for the engine's tests: take 1, 2 or 3 counters;
// whoever takes the last one wins. Its solution is known in closed form: a pile
// of n is lost for the player to move iff n % 4 == 0 (Bouton-style analysis,
// e.g. Berlekamp, Conway & Guy, "Winning Ways", ch. 2), and the winner takes
// n % 4. It has a zero evaluation (search_test) and a one-cell encoding, the
// pile, for the value learner (ntuple_test).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "engine/game.h"
#include "engine/ntuple.h"
#include "engine/rng.h"

namespace tabula::testing {

struct Pile {
  int counters = 0;
  int player = 0;
};

class Subtraction {
 public:
  using State = Pile;
  using Moves = MoveList<3>;
  static constexpr std::string_view kName = "subtraction";
  static constexpr int kNumPlayers = 2;
  explicit Subtraction(int start) : start_(start) {}
  int num_distinct_moves() const { return 3; }
  double state_space_size() const { return 2.0 * (start_ + 1); }
  State initial_state() const { return {start_, 0}; }
  int current_player(const State& s) const { return s.player; }
  bool is_terminal(const State& s) const { return s.counters == 0; }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    for (int take = 1; take <= 3 && take <= s.counters; ++take) out.push_back(take - 1);
  }
  double apply(State& s, Move move, Rng&) const {
    s.counters -= move + 1;
    s.player ^= 1;
    return s.counters == 0 ? 1.0 : 0.0;
  }
  double result(const State& s, int player) const { return player == s.player ? -1.0 : 1.0; }
  std::string move_to_text(const State&, Move move) const { return std::to_string(move + 1); }
  Result<Move> parse_move(const State&, std::string_view) const { return make_error("unused"); }
  std::string to_text(const State& s) const { return std::to_string(s.counters); }
  Result<State> parse_state(std::string_view) const { return make_error("unused"); }
  std::string render(const State& s) const { return to_text(s); }
  std::uint64_t hash(const State& s) const {
    std::uint64_t seed = static_cast<std::uint64_t>(s.counters * 2 + s.player);
    return splitmix64(seed);
  }
  std::string key(const State& s) const { return to_text(s) + "/" + std::to_string(s.player); }
  Canonical canonical(const State& s) const { return {key(s), hash(s), 0}; }
  Move to_canonical(Move move, int) const { return move; }
  Move from_canonical(Move move, int) const { return move; }
  double evaluate(const State&) const { return 0.0; }
  // One cell, the pile: a single tuple over it is a table of V(n).
  NTupleLayout ntuple_layout() const { return {{start_ + 1}, {{0}}}; }
  void encode_cells(const State& s, std::uint8_t* cells) const {
    cells[0] = static_cast<std::uint8_t>(s.counters);
  }

 private:
  int start_;
};

}  // namespace tabula::testing
