// `tabula tournament run`: the cutechess-cli one-liner. It starts a server on
// a free loopback port (in this process, so its CPU time is this process's),
// makes the bot accounts and an admin token in the database, starts every bot
// as its own process (`--bot NAME=COMMAND` runs COMMAND with TABULA_URL and
// TABULA_TOKEN in its environment; `--builtin` runs `tabula bot run`), waits
// for them to connect, creates and starts the tournament, shows a progress
// bar, prints the standings and stops everything it started.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace tabula::cli {

// Adds `run` to the `tabula tournament` command.
void add_tournament_run(CLI::App& tournament);

// --openings for create_tournament: "ballots", "start", or a file of positions
// (the FEN tags of a PDN file, or one position per line).
nlohmann::json openings_value(const std::string& spec);

}  // namespace tabula::cli
