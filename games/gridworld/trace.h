// A recorded Q-learning run on the grid world, for the browser page that lets a
// student watch it (GET /api/gridworld/trace). The real learner (QLearner<G>,
// engine/qlearner.h) runs; a thin wrapper around the game records every step:
// where the robot stood, the action it chose and the new Q of that (field,
// action) right after the step's update. Replaying the steps in order rebuilds
// every intermediate Q-table exactly, so the page can show values spreading back
// from the ball step by step without the server sending snapshots.
//
// JSON shape:
//   {"game": {"rows", "cols", "ball", "start", "slip", "step_cost", "cliffs": [...],
//             "fields": ["A1", ...], "actions": ["UP", ...]},
//    "learner": {"alpha", "omega", "gamma", "epsilon", "epsilon_min", "episodes", "seed"},
//    "episodes": [{"epsilon", "return", "cells": [c0, c1, ..., cn], "actions": [a0, ...],
//                  "q": [q after step 0, ...]}],      cells has one more entry than actions
//    "q_final": [[Q(cell, a) for a in actions] per cell],   the learner's table at the end
//    "q_star": [[Q*(cell, a) ...] per cell, null on cliffs]} value iteration, same gamma
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/game.h"
#include "engine/result.h"

namespace tabula::gridworld {

struct TraceOptions {
  GameParams game;  // the grid world's parameters (slip, ball, start, cliffs, ...)
  int episodes = 300;
  std::uint64_t seed = 1;
  // The textbook's learner: alpha 1, gamma 0.8; exploration from fully random
  // down to greedy (ties broken at random) over the run.
  double alpha = 1.0, omega = 0.0, gamma = 0.8, epsilon = 1.0, epsilon_min = 0.0;
  // A run longer than this many steps is refused (the server asks less of
  // callers it does not know: `tabula serve --trace-anonymous-steps`).
  std::int64_t max_steps = 200'000;
};

inline constexpr int kMaxTraceEpisodes = 5000;
inline constexpr std::int64_t kMaxTraceSteps = 200'000;  // bounds the answer (a few MB)

// The same text for options that record the same trace (every field, game
// parameters in name order): the key of the server's cache of answers.
std::string trace_key(const TraceOptions& options);

// Parses a query string ("episodes=200&seed=3&slip=0.2", with or without '?'):
// episodes, seed, alpha, omega, gamma, epsilon, epsilon_min; every other name is
// a game parameter, checked by the game.
Result<TraceOptions> parse_trace_query(std::string_view query);

Result<nlohmann::json> record_trace(const TraceOptions& options);

// parse_trace_query + record_trace, serialized: the HTTP endpoint's body.
Result<std::string> trace_json(std::string_view query);

}  // namespace tabula::gridworld
