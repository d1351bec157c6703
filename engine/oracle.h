// Oracle<State>: exact values of some positions, known in advance (an endgame
// database). The search (engine/search.h) asks it at every node and uses its
// answer instead of searching below, so it plays the fastest win and the
// slowest loss inside the oracle's positions.
#pragma once

#include <concepts>
#include <memory>
#include <optional>
#include <string>

#include "engine/result.h"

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

// Optional, for a game whose search can use an oracle kept in files: its oracle
// from the directory `dir`, nullptr (not an error) when `dir` holds none; an
// error names a file that is there but bad.
template <class G>
concept HasOracle = requires(const G& game, const std::string& dir) {
  {
    game.open_oracle(dir)
    } -> std::same_as<Result<std::shared_ptr<const Oracle<typename G::State>>>>;
};

}  // namespace tabula
