// `tabula show --game gridworld --model NAME`: the learned Q-table as the
// lesson draws it, the field once per action with each field's Q-value, then
// the greedy arrows. `--optimal` shows value iteration's Q* instead (the plan
// made with the model, for comparison). Without --param the model's own game
// parameters are used.
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "engine/model.h"
#include "engine/trainer.h"
#include "games/gridworld/report.h"

namespace tabula::cli {

void add_show_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    std::string model;
    std::string db_path;
    bool optimal = false;
    double gamma = LearnerParams{}.gamma;
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand("show",
                                     "Draw a grid-world Q-table: one field per "
                                     "action with its Q-values, greedy arrows");
  add_game_options(*command, options->game, options->params);
  command->add_option("--model", options->model, "Learned model to draw");
  add_db_option(*command, options->db_path, "Database with learned models");
  command->add_flag("--optimal", options->optimal,
                    "Draw value iteration's Q* instead of a learned model");
  command->add_option("--gamma", options->gamma, "Discount for --optimal")
      ->check(CLI::Range(0.0, 1.0));
  command->callback([options] {
    if (options->model.empty() == !options->optimal) {
      throw UsageError("show needs --model NAME or --optimal (one of them)");
    }
    if (options->game != gridworld::GridWorld::kName) {
      throw UsageError("show draws grid worlds only (--game gridworld), not '" + options->game +
                       "'");
    }
    const std::vector<std::string> params = options->params.empty() && !options->optimal
                                                ? stored_params(options->db_path, options->model)
                                                : options->params;
    auto game = require_game(options->game, params);
    auto grid_world = gridworld::gridworld_of(*game);
    if (!grid_world) throw UsageError(grid_world.error());
    gridworld::QGrid grid;
    if (options->optimal) {
      auto solution = value_iteration(*grid_world, {.gamma = options->gamma});
      if (!solution) throw RunError(solution.error());
      grid = gridworld::q_grid_from_solution(*grid_world, *solution);
      std::cout << "Q* by value iteration, gamma " << options->gamma << "\n\n";
    } else {
      auto model = load_model(*model_library(options->db_path), options->model, *game);
      if (!model) throw RunError(model.error());
      grid = gridworld::q_grid_from_model(*grid_world, *game, **model);
      std::cout << "model " << options->model << "\n\n";
    }
    std::cout << gridworld::render_q_tables(*grid_world, grid)
              << gridworld::render_greedy_arrows(*grid_world, grid);
  });
}

TABULA_COMMAND(45, add_show_command);

}  // namespace tabula::cli
