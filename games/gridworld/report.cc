#include "games/gridworld/report.h"

#include <cmath>
#include <cstdio>

namespace tabula::gridworld {
namespace {

// One line of column numbers, each right-aligned to `width`.
std::string column_header(const GridWorld& game, int width) {
  std::string out = "   ";
  for (int col = 1; col <= game.cols(); ++col) {
    const std::string number = std::to_string(col);
    out += std::string(width - number.size(), ' ') + number;
  }
  return out + "\n";
}

// The field drawn as rows of `cell(c)` strings, each right-aligned to `width`.
std::string draw_field(const GridWorld& game, int width,
                       const std::function<std::string(int)>& cell) {
  std::string out = column_header(game, width);
  for (int row = 0; row < game.rows(); ++row) {
    out += std::string(" ") + static_cast<char>('A' + row) + ' ';
    for (int col = 0; col < game.cols(); ++col) {
      const std::string text = cell(row * game.cols() + col);
      // Arrows are one column wide but several bytes in UTF-8.
      int shown = 0;
      for (unsigned char c : text) shown += (c & 0xC0) != 0x80;
      out += std::string(width > shown ? width - shown : 0, ' ') + text;
    }
    out += '\n';
  }
  return out;
}

std::string fixed(double value, int decimals) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

nlohmann::json finite_or_null(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

}  // namespace

Move greedy_action(const QGrid& grid, int cell) {
  Move best = 0;
  for (Move m = 1; m < kNumActions; ++m)
    if (grid.q[cell][m] > grid.q[cell][best]) best = m;
  return best;
}

QGrid q_grid_from_solution(const GridWorld& game, const ValueSolution<GridWorld>& solution) {
  QGrid grid{std::vector<std::array<double, kNumActions>>(game.num_cells()),
             std::vector<bool>(game.num_cells(), false)};
  for (const State& s : game.states()) {
    for (Move m = 0; m < kNumActions; ++m) grid.q[s.cell][m] = solution.q(game, s, m);
    grid.known[s.cell] = true;
  }
  return grid;
}

QGrid q_grid_from_model(const GridWorld& game, const DynGame& dyn, const LearnedModel& model) {
  QGrid grid{std::vector<std::array<double, kNumActions>>(game.num_cells()),
             std::vector<bool>(game.num_cells(), false)};
  for (const State& s : game.states()) {
    auto state = dyn.parse_state(game.to_text(s));
    assert(state.ok());
    grid.known[s.cell] = model.knows(**state);
    for (const MoveValue& value : model.move_values(**state)) grid.q[s.cell][value.move] = value.q;
  }
  return grid;
}

std::string render_q_tables(const GridWorld& game, const QGrid& grid) {
  std::string out;
  for (Move m = 0; m < kNumActions; ++m) {
    out += "Q(s, " + std::string(kActionNames[m]) + ")\n";
    out += draw_field(game, 7, [&](int cell) -> std::string {
      if (game.is_cliff(cell)) return "#";
      if (!grid.known[cell]) return ".";
      return fixed(grid.q[cell][m], 2);
    });
    out += '\n';
  }
  return out;
}

std::string render_greedy_arrows(const GridWorld& game, const QGrid& grid) {
  static constexpr std::array<const char*, kNumActions> kArrows = {"↑", "↓", "←", "→", "K"};
  return "greedy actions (K = KICK)\n" + draw_field(game, 3, [&](int cell) -> std::string {
           if (game.is_cliff(cell)) return "#";
           if (!grid.known[cell]) return "?";
           return kArrows[greedy_action(grid, cell)];
         });
}

Result<Comparison> compare_with_value_iteration(const GridWorld& game, const QGrid& grid,
                                                double gamma) {
  auto exact = value_iteration(game, {.gamma = gamma});
  if (!exact) return make_error("value iteration: " + exact.error());
  Comparison result;
  result.gamma = gamma;
  result.max_abs_q_star = exact->max_abs_q();
  const std::vector<State> states = game.states();
  for (const State& s : states) {
    for (Move m = 0; m < kNumActions; ++m) {
      const double error = std::abs(grid.q[s.cell][m] - exact->q(game, s, m));
      if (error > result.max_q_error || result.worst_entry.empty()) {
        result.max_q_error = error;
        result.worst_entry = game.to_text(s) + " " + std::string(kActionNames[m]);
      }
    }
  }
  const int limit = game.default_max_steps();
  auto learned = evaluate_policy(
      game, [&](const State& s) { return greedy_action(grid, s.cell); }, gamma, limit);
  auto optimal = evaluate_policy(
      game, [&](const State& s) { return exact->optimal_moves(game, s).front(); }, gamma, limit);
  if (!learned) return make_error(learned.error());
  if (!optimal) return make_error(optimal.error());
  for (std::size_t i = 0; i < states.size(); ++i) {
    StartComparison start{game.to_text(states[i]), learned->steps[i], optimal->steps[i],
                          learned->value[i], optimal->value[i]};
    const double loss = start.optimal_value - start.value;
    result.max_value_loss = std::max(result.max_value_loss, loss);
    if (loss <= Comparison::kOptimalSlack * result.max_abs_q_star) ++result.optimal_starts;
    result.starts.push_back(std::move(start));
  }
  return result;
}

nlohmann::json to_json(const Comparison& c) {
  nlohmann::json starts = nlohmann::json::array();
  for (const StartComparison& s : c.starts) {
    starts.push_back({{"start", s.field},
                      {"steps", finite_or_null(s.steps)},
                      {"optimal_steps", finite_or_null(s.optimal_steps)},
                      {"value", s.value},
                      {"optimal_value", s.optimal_value}});
  }
  return {{"vs", "value-iteration"},
          {"gamma", c.gamma},
          {"max_q_error", c.max_q_error},
          {"worst_entry", c.worst_entry},
          {"max_abs_q_star", c.max_abs_q_star},
          {"starts", c.starts.size()},
          {"optimal_starts", c.optimal_starts},
          {"max_value_loss", c.max_value_loss},
          {"paths", starts}};
}

std::string to_text(const GridWorld& game, const Comparison& c) {
  std::string out = "gridworld vs value iteration (gamma " + fixed(c.gamma, 3) +
                    "): max |Q - Q*| = " + fixed(c.max_q_error, 4) + " at " + c.worst_entry +
                    " (max |Q*| = " + fixed(c.max_abs_q_star, 2) + ")\n";
  out += "greedy policy optimal from " + std::to_string(c.optimal_starts) + " of " +
         std::to_string(c.starts.size()) + " start fields (return within 1% of max |Q*|; " +
         "largest shortfall " + fixed(c.max_value_loss, 4) + ")\n";
  out += "actions to the end of the episode from each start, learned/optimal ('-' never ends):\n";
  std::vector<std::string> cells(game.num_cells(), "#");
  for (const StartComparison& s : c.starts) {
    const auto steps = [](double n) {
      if (!std::isfinite(n)) return std::string("-");
      return std::abs(n - std::round(n)) < 1e-6 ? std::to_string(std::lround(n)) : fixed(n, 1);
    };
    cells[*game.parse_field(s.field)] = steps(s.steps) + "/" + steps(s.optimal_steps);
  }
  int width = 0;
  for (const std::string& cell : cells) width = std::max(width, static_cast<int>(cell.size()) + 2);
  return out + draw_field(game, width, [&](int cell) { return cells[cell]; });
}

Result<GridWorld> gridworld_of(const DynGame& game) {
  if (game.name() != GridWorld::kName) {
    return make_error("this needs the gridworld game, not " + std::string(game.name()));
  }
  return GridWorld::create(game.params());
}

Result<std::string> eval_vs_value_iteration(const DynGame& dyn, const ModelSource& models,
                                            const std::string& model_name, bool json) {
  auto game = gridworld_of(dyn);
  if (!game) return make_error(game.error());
  auto info = models.find_model(model_name);
  if (!info) return info.failure();
  if (!*info) return make_error(models.where() + ": no model named '" + model_name + "'");
  const auto hyper = nlohmann::json::parse((*info)->hyperparams, nullptr, false);
  if (!hyper.is_object() || !hyper.contains("gamma") || !hyper["gamma"].is_number()) {
    return make_error(models.where() + ": model '" + model_name +
                      "' has no discount (gamma) stored");
  }
  auto model = load_model(models, model_name, dyn);
  if (!model) return make_error(model.error());
  const QGrid grid = q_grid_from_model(*game, dyn, **model);
  auto comparison = compare_with_value_iteration(*game, grid, hyper["gamma"].get<double>());
  if (!comparison) return make_error(comparison.error());
  return json ? to_json(*comparison).dump() + "\n" : to_text(*game, *comparison);
}

}  // namespace tabula::gridworld
