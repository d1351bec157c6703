#include <iomanip>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"

namespace tabula::cli {

void add_solve_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command =
      app.add_subcommand("solve", "Solve a small game exactly (negamax over every position)");
  add_game_options(*command, options->game, options->params);
  command->add_flag("--json", options->json, "Print one JSON object");
  command->callback([options] {
    auto game = require_game(options->game, options->params);
    require_enumerable(*game);
    auto summary = game->solve();
    if (!summary) throw RunError(summary.error());
    if (options->json) {
      nlohmann::json out = {{"game", game->name()},
                            {"value", summary->value},
                            {"positions", summary->positions},
                            {"seconds", summary->seconds}};
      std::cout << out.dump() << "\n";
      return;
    }
    const char* verdict = summary->value > 0   ? "first player wins"
                          : summary->value < 0 ? "second player wins"
                                               : "draw";
    std::cout << game->name() << ": value " << summary->value << " (" << verdict
              << ") with perfect play\n"
              << summary->positions << " positions solved in " << std::fixed << std::setprecision(3)
              << summary->seconds << " s\n";
  });
}

TABULA_COMMAND(20, add_solve_command);

}  // namespace tabula::cli
