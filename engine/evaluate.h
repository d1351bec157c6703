// Measuring a policy: matches against an agent in both seats, the exhaustive
// check against every legal reply sequence, and optimality against the solver.
// Used by `tabula eval` and the learner's tests; the policy is any Agent (the
// greedy policy of a learned model is make_agent(game, "model:NAME")).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "engine/agent.h"
#include "engine/dyn_game.h"
#include "engine/result.h"

namespace tabula {

// Outcomes of games (or leaves) from the policy's view.
struct SeatRecord {
  std::int64_t win = 0, draw = 0, loss = 0;
  std::int64_t total() const { return win + draw + loss; }
};

struct MatchResult {
  std::string vs;
  SeatRecord first;   // the policy moving first (player 0)
  SeatRecord second;  // the policy moving second (two-player games)
};

// Called after every game of a match with the results so far (a progress display).
using MatchProgressFn = std::function<void(const MatchResult& so_far)>;

// `games` games per seat of `policy` against `opponent`, each game's random
// choices from one stream seeded by `seed`. Games longer than `max_plies` count
// as draws.
MatchResult play_match(const DynGame& game, Agent& policy, Agent& opponent, std::int64_t games,
                       std::uint64_t seed, const MatchProgressFn& progress = {},
                       int max_plies = 10'000);

// The policy in each seat against every legal reply sequence of the opponent:
// every leaf of that tree counted by its result (two-player games with a finite
// tree; the policy must be deterministic).
Result<MatchResult> play_exhaustive(const DynGame& game, Agent& policy);

struct Optimality {
  std::int64_t positions = 0;  // reachable non-terminal positions (exact keys)
  std::int64_t optimal = 0;    // where the policy's move is game-theoretically optimal
  double fraction() const { return positions ? double(optimal) / double(positions) : 0.0; }
};

// Over every position reachable from the start under any play; needs a game the
// solver can solve (the error says why not).
Result<Optimality> measure_optimality(const DynGame& game, Agent& policy);

}  // namespace tabula
