#include <iostream>

#include "clients/cli/commands.h"
#include "engine/registry.h"

namespace tabula::cli {

void add_games_command(CLI::App& app) {
  auto* command = app.add_subcommand("games", "List the registered games");
  command->callback([] {
    for (const GameInfo& info : registered_games()) {
      std::cout << info.name << "\t" << info.description << "\n";
    }
  });
}

TABULA_COMMAND(10, add_games_command);

}  // namespace tabula::cli
