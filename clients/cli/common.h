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

// Adds `--db URL` (the database: `what` says what for), the one place the
// option is declared, so that every command takes the same URL (store/url.h:
// a file, sqlite:FILE, postgresql://user@host:port/dbname; a password in it is
// a usage error). Its default, the user's database (data_paths.h,
// default_db_path()), is written into `url` now.
CLI::Option* add_db_option(CLI::App& command, std::string& url, const std::string& what);
// The check add_db_option applies, for options that name a database otherwise.
const CLI::Validator& database_url();

// The models of database `url` for agents, listings and eval, opened on first
// use (so that `--vs random` needs no database).
std::shared_ptr<store::ModelLibrary> model_library(const std::string& url);

// The --param assignments model `model` in `url` was trained with
// (RunError if there is no such model).
std::vector<std::string> stored_params(const std::string& url, const std::string& model);

// Makes the user's data folder (data_paths.h) when the subcommand `app` runs
// (or a subcommand of it) takes its database from there (--db or --models not
// given): a first `tabula train` or `tabula tournament run` has a place to
// write. Not at every start: `tabula games` writes nothing.
void make_default_folders(const CLI::App& app);

// Adds `--endgame-dir` (also spelled `--endgame`): the folder of checkers
// endgame databases, "" for none. Its default, written into `dir` now, is
// find_endgame_dir() (data_paths.h): the user's or the shipped folder, "" when
// neither has a database.
CLI::Option* add_endgame_option(CLI::App& command, std::string& dir, const std::string& what);

// Adds the `--game` option (required) and the repeatable `--param NAME=VALUE`.
void add_game_options(CLI::App& command, std::string& game, std::vector<std::string>& params);
// A value model's search options: --hash-mb, the threads of one search
// (`threads_flag`: --threads, or --search-threads where --threads means
// something else) and --no-book.
void add_search_options(CLI::App& command, int& hash_mb, int& search_threads, bool& book,
                        const std::string& threads_flag = "--threads");

// `text` without leading and trailing spaces, tabs and line ends (typed input).
std::string trim(const std::string& text);

// A game-end reason (docs/protocol.md, `state`) in words for a result line:
// "forty_move" -> "by the 40-move rule"; "" for none (the board decided).
std::string reason_in_words(const std::string& reason);

}  // namespace tabula::cli
