#include "engine/evaluate.h"

#include <algorithm>
#include <unordered_set>

namespace tabula {
namespace {

void record(SeatRecord& seat, double outcome) {
  (outcome > 0 ? seat.win : outcome < 0 ? seat.loss : seat.draw)++;
}

// Counts the leaves below `state` with the policy moving for `seat` and every
// legal move tried for the other seat.
void exhaust(const DynGame& game, Agent& policy, const DynState& state, int seat, Rng& rng,
             SeatRecord& leaves) {
  if (game.is_terminal(state)) {
    record(leaves, game.result(state, seat));
    return;
  }
  if (game.current_player(state) == seat) {
    auto next = state.clone();
    game.apply(*next, policy.choose_move(state, rng), rng);
    exhaust(game, policy, *next, seat, rng, leaves);
    return;
  }
  for (Move move : game.legal_moves(state)) {
    auto next = state.clone();
    game.apply(*next, move, rng);
    exhaust(game, policy, *next, seat, rng, leaves);
  }
}

}  // namespace

MatchResult play_match(const DynGame& game, Agent& policy, Agent& opponent, std::int64_t games,
                       std::uint64_t seed, const MatchProgressFn& progress, int max_plies) {
  MatchResult result;
  result.vs = opponent.name();
  Rng rng(seed);
  const int seats = game.num_players() == 2 ? 2 : 1;
  for (int seat = 0; seat < seats; ++seat) {
    SeatRecord& record_of_seat = seat == 0 ? result.first : result.second;
    for (std::int64_t g = 0; g < games; ++g) {
      auto state = game.sample_initial_state(rng);
      double outcome = 0.0;
      int plies = 0;
      for (; !game.is_terminal(*state) && plies < max_plies; ++plies) {
        const int mover = game.current_player(*state);
        Agent& agent = seats == 1 || mover == seat ? policy : opponent;
        const double reward = game.apply(*state, agent.choose_move(*state, rng), rng);
        outcome += seats == 1 || mover == seat ? reward : -reward;
      }
      if (seats == 2) outcome = game.is_terminal(*state) ? game.result(*state, seat) : 0.0;
      record(record_of_seat, outcome);
      if (progress) progress(result);
    }
  }
  return result;
}

Result<MatchResult> play_exhaustive(const DynGame& game, Agent& policy) {
  if (game.num_players() != 2) {
    return make_error(std::string(game.name()) + ": --vs exhaustive needs a two-player game");
  }
  if (auto solver = game.make_solver(); !solver) {
    return make_error("--vs exhaustive needs a finite game tree: " + solver.error());
  }
  MatchResult result;
  result.vs = "exhaustive";
  Rng rng(0);
  exhaust(game, policy, *game.initial_state(), 0, rng, result.first);
  exhaust(game, policy, *game.initial_state(), 1, rng, result.second);
  return result;
}

Result<Optimality> measure_optimality(const DynGame& game, Agent& policy) {
  auto solver = game.make_solver();
  if (!solver)
    return make_error("--optimality needs a game the solver can solve: " + solver.error());
  Optimality optimality;
  Rng rng(0);
  std::unordered_set<std::string> seen;
  std::vector<std::unique_ptr<DynState>> stack;
  stack.push_back(game.initial_state());
  seen.insert(game.key(*stack.back()));
  while (!stack.empty()) {
    const auto state = std::move(stack.back());
    stack.pop_back();
    if (game.is_terminal(*state)) continue;
    ++optimality.positions;
    const auto best = (*solver)->optimal_moves(*state);
    if (std::find(best.begin(), best.end(), policy.choose_move(*state, rng)) != best.end()) {
      ++optimality.optimal;
    }
    for (Move move : game.legal_moves(*state)) {
      auto next = state->clone();
      game.apply(*next, move, rng);
      if (seen.insert(game.key(*next)).second) stack.push_back(std::move(next));
    }
  }
  return optimality;
}

}  // namespace tabula
