// Shared pieces of the `tabula` subcommands: error types mapped to exit codes
// (0 success, 1 failure at run time, 2 bad usage) and game lookup by name.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "engine/dyn_game.h"
#include "store/models.h"

namespace tabula::cli {

// Bad usage: unknown game, bad flag value. Exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The command could not do its job: unreadable database, failed run. Exit code 1.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The registered game `name` with `--param` assignments, or a UsageError.
std::unique_ptr<DynGame> require_game(const std::string& name,
                                      const std::vector<std::string>& params = {});

// For what visits every position of a game (`solve`, `eval --optimality` and
// `--vs exhaustive`, the `minimax` opponent): a UsageError (exit 2) at once when
// `game` is too large for that (its state_space_size()), in one line that says
// what to use instead.
void require_enumerable(const DynGame& game);

// The database of every command that takes `--db` (store/url.h: a file,
// sqlite:FILE, postgresql://user@host:port/dbname): its default, and the one
// place the option is declared, so that every command takes the same URL.
std::string default_db_url();
CLI::Option* add_db_option(CLI::App& command, std::string& url, const std::string& what);

// The models of database `url` for agents, listings and eval, opened on first
// use (so that `--vs random` needs no database).
std::shared_ptr<store::ModelLibrary> model_library(const std::string& url);

// The --param assignments model `model` in `url` was trained with
// (RunError if there is no such model).
std::vector<std::string> stored_params(const std::string& url, const std::string& model);

// Adds the `--game` option (required) and the repeatable `--param NAME=VALUE`.
void add_game_options(CLI::App& command, std::string& game, std::vector<std::string>& params);

// `text` without leading and trailing spaces, tabs and line ends (typed input).
std::string trim(const std::string& text);

// A game-end reason (docs/protocol.md, `state`) in words for a result line:
// "forty_move" -> "by the 40-move rule"; "" for none (the board decided).
std::string reason_in_words(const std::string& reason);

}  // namespace tabula::cli
