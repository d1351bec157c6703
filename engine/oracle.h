// Oracle<State>: exact values of some positions, known in advance (an endgame
// database). The search (engine/search.h) asks it at every node and uses its
// answer instead of searching below, so it plays the fastest win and the
// slowest loss inside the oracle's positions.
#pragma once

#include <optional>

namespace tabula {

template <class State>
class Oracle {
 public:
  virtual ~Oracle() = default;
  // The value of the non-terminal `state` for the player to move, if known: the
  // number of plies to the end of the game under perfect play (the winner
  // fastest, the loser slowest), positive when the player to move wins,
  // negative when it loses, 0 for a draw. Thread-compatible: const calls from
  // several threads at once are safe.
  virtual std::optional<int> probe(const State& state) const = 0;
};

}  // namespace tabula
