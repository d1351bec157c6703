// Perfect-play solver for small deterministic games: negamax over the whole game
// graph with a transposition table keyed by the exact state key, so every
// reachable position is solved once (tic-tac-toe: 5,478 positions). It is the
// ground truth the learner is measured against and the `minimax` opponent.
//
// Alpha-beta would prune, but Tabula needs the exact value of every position and
// the full set of optimal moves, which pruning does not give; with the table each
// position costs one expansion, so the full solve is already linear in the graph.
//
// Values are from the view of the player to move: max over moves of the move's
// immediate reward plus the successor's value, negated when the opponent moves
// next (the same backup the Q-learner uses, with gamma = 1).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "engine/game.h"
#include "engine/result.h"

namespace tabula {

// Games with more positions than this are refused rather than exhausting memory
// (the table holds a string key and a double per position: about 2 GB here).
inline constexpr std::int64_t kMaxSolverPositions = 20'000'000;

// Why a game of `positions` positions (its state_space_size()) is too large to
// enumerate, or nullopt if it is not.
inline std::optional<std::string> too_large_to_enumerate(double positions) {
  if (positions <= static_cast<double>(kMaxSolverPositions)) return std::nullopt;
  char size[32];
  std::snprintf(size, sizeof size, "%.1e", positions);
  return "about " + std::string(size) +
         " positions, too many to enumerate (the solver's limit is 20,000,000)";
}

template <Game G>
class Solver {
 public:
  using State = typename G::State;

  static constexpr std::int64_t kMaxPositions = kMaxSolverPositions;

  explicit Solver(const G& game) : game_(game) {}

  // Value of `state` for the player to move, or an error if the game is too
  // large (said at once when its state_space_size() is) or has cycles (grid
  // worlds: use value iteration).
  Result<double> value(const State& state) {
    if (auto refusal = too_large_to_enumerate(game_.state_space_size()))
      return make_error(*refusal);
    failure_.clear();
    const double v = solve(state);
    if (!failure_.empty()) return make_error(failure_);
    return v;
  }

  // Every legal move that achieves the value of `state`.
  Result<std::vector<Move>> optimal_moves(const State& state) {
    std::vector<Move> best;
    typename G::Moves moves;
    game_.legal_moves(state, moves);
    double best_value = -1e300;
    for (Move move : moves) {
      auto v = move_value(state, move);
      if (!v) return make_error(v.error());
      if (*v > best_value + kEpsilon) {
        best.clear();
        best_value = *v;
      }
      if (*v > best_value - kEpsilon) best.push_back(move);
    }
    return best;
  }

  // Value to the player to move of playing `move` in `state`.
  Result<double> move_value(const State& state, Move move) {
    if (auto refusal = too_large_to_enumerate(game_.state_space_size()))
      return make_error(*refusal);
    failure_.clear();
    const double v = backup(state, move);
    if (!failure_.empty()) return make_error(failure_);
    return v;
  }

  std::int64_t positions() const { return static_cast<std::int64_t>(table_.size()); }

 private:
  static constexpr double kEpsilon = 1e-9;
  static constexpr double kInProgress = 1e300;  // marks a position on the current path

  double backup(const State& state, Move move) {
    State next = state;
    const int mover = game_.current_player(state);
    const double reward = game_.apply(next, move, rng_);
    const double next_value = solve(next);  // 0 for a terminal successor
    return game_.current_player(next) == mover ? reward + next_value : reward - next_value;
  }

  double solve(const State& state) {
    if (!failure_.empty()) return 0.0;
    std::string key = game_.key(state);
    if (auto it = table_.find(key); it != table_.end()) {
      if (it->second == kInProgress) failure_ = "game has cycles; the solver needs an acyclic game";
      return it->second;
    }
    if (positions() >= kMaxPositions) {
      failure_ = "game too large to solve exhaustively (over " + std::to_string(kMaxPositions) +
                 " positions)";
      return 0.0;
    }
    // A terminal position's rewards were paid by the move into it.
    if (game_.is_terminal(state)) {
      table_.emplace(std::move(key), 0.0);
      return 0.0;
    }
    table_.emplace(key, kInProgress);
    typename G::Moves moves;
    game_.legal_moves(state, moves);
    double best = -kInProgress;
    for (Move move : moves) best = std::max(best, backup(state, move));
    table_[key] = best;
    return best;
  }

  const G& game_;
  Rng rng_{0};  // unused by deterministic games; apply() needs one
  std::unordered_map<std::string, double> table_;  // exact key -> value
  std::string failure_;
};

// Leaf count of the move tree below `state` to `depth` plies. `bulk` counts the
// moves of the last ply without making them (the usual perft speed-up). A game
// with a faster native generator provides `perft(state, depth, bulk)` itself.
template <Game G>
std::uint64_t perft(const G& game, const typename G::State& state, int depth, bool bulk) {
  if constexpr (requires { game.perft(state, depth, bulk); }) {
    return game.perft(state, depth, bulk);
  } else {
    if (depth == 0) return 1;
    if (game.is_terminal(state)) return 0;
    typename G::Moves moves;
    game.legal_moves(state, moves);
    if (bulk && depth == 1) return static_cast<std::uint64_t>(moves.size());
    Rng rng(0);
    std::uint64_t leaves = 0;
    for (Move move : moves) {
      auto next = state;
      game.apply(next, move, rng);
      leaves += perft(game, next, depth - 1, bulk);
    }
    return leaves;
  }
}

}  // namespace tabula
