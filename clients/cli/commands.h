// Each `tabula` subcommand adds itself to the app here; main.cc calls them in
// the order `tabula --help` lists them.
#pragma once

#include <CLI/CLI.hpp>

namespace tabula::cli {

void add_games_command(CLI::App& app);
void add_solve_command(CLI::App& app);
void add_play_command(CLI::App& app);
void add_perft_command(CLI::App& app);

}  // namespace tabula::cli
