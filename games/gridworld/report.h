// What the grid world shows of a Q-function: the lesson's tables (the field drawn
// once per action with each field's Q-value), the greedy arrows, and the
// comparison with value iteration behind `tabula show --game gridworld` and
// `tabula eval --game gridworld --vs value-iteration`.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/dyn_game.h"
#include "engine/model.h"
#include "engine/result.h"
#include "engine/value_iteration.h"
#include "games/gridworld/gridworld.h"

namespace tabula::gridworld {

// Q(s, a) for the robot on each field (cells in row-major order).
struct QGrid {
  std::vector<std::array<double, kNumActions>> q;
  std::vector<bool> known;  // the table has an entry for the field (always true for Q*)
};

// The greedy action of `cell`: the highest Q, the lowest action on ties (the
// learned model's tie-break, engine/model.h).
Move greedy_action(const QGrid& grid, int cell);

QGrid q_grid_from_solution(const GridWorld& game, const ValueSolution<GridWorld>& solution);
// `dyn` is the registered face of `game` (same parameters) the model was loaded for.
QGrid q_grid_from_model(const GridWorld& game, const DynGame& dyn, const LearnedModel& model);

// One table per action, "Q(s, UP)" and so on; cliffs '#', unvisited fields '.'.
std::string render_q_tables(const GridWorld& game, const QGrid& grid);
// The greedy action of every field as an arrow, K for KICK; '#' cliffs, '?' unvisited.
std::string render_greedy_arrows(const GridWorld& game, const QGrid& grid);

// The learned Q against value iteration's Q*, and the greedy policy's walk from
// every start field against the optimal policy's, both measured with the model:
// expected actions to the end of the episode (infinite if it never ends within
// the step limit) and expected discounted return.
struct StartComparison {
  std::string field;
  double steps = 0, optimal_steps = 0;
  double value = 0, optimal_value = 0;
};
struct Comparison {
  double gamma = 0;
  double max_q_error = 0;   // max over (s, a) of |Q - Q*|
  std::string worst_entry;  // where it is, e.g. "F1 UP"
  double max_abs_q_star = 0;
  // Starts where the greedy policy's expected return is within kOptimalSlack *
  // max|Q*| of V* (learned values carry noise on a slippery field; one extra
  // step on a deterministic one costs more than that), and the largest shortfall.
  static constexpr double kOptimalSlack = 0.01;
  int optimal_starts = 0;
  double max_value_loss = 0;
  std::vector<StartComparison> starts;
};
Result<Comparison> compare_with_value_iteration(const GridWorld& game, const QGrid& grid,
                                                double gamma);

nlohmann::json to_json(const Comparison& comparison);
std::string to_text(const GridWorld& game, const Comparison& comparison);

// The grid world a registered DynGame was made with (an error for another game).
Result<GridWorld> gridworld_of(const DynGame& game);

// `tabula eval --game gridworld --vs value-iteration`: loads `model` from the
// database, reads the discount it was trained with from its hyper-parameters, and
// compares. `json` selects the output format.
Result<std::string> eval_vs_value_iteration(const DynGame& game, const ModelSource& models,
                                            const std::string& model, bool json);

}  // namespace tabula::gridworld
