// The models Tabula ships, ready without training: the default checkers model
// (an n-tuple evaluation learned by self-play, data/checkers-ntuple.weights)
// with a few of its checkpoints, the learning ladder (NAME@GAMES: the same
// program after 0, 5,000, ... games), and the matches that measured each (its
// learning curve). data/checkers-ntuple.json says how they were made.
//
// They are installed into a database the first time a command needs them:
// `tabula serve` at start, and `tournament run`, `bot run`, `match`, `play` and
// `eval` when they are asked for a shipped model the database lacks. So the
// default model is there for every command, in any database, the same way.
#pragma once

#include <string>
#include <string_view>

namespace tabula::cli {

// Installs into `db_path` every shipped model it lacks (or whose install was
// cut short); one line on stdout for each installed. A RunError when the
// shipped files or the database cannot be read or written.
void install_shipped_models(const std::string& db_path);

// When `spec` (NAME, NAME@GAMES or model:NAME...) names a shipped model of
// `game`: install_shipped_models(db_path), the line on stderr. Nothing for other
// names and games.
void ensure_shipped_model(const std::string& db_path, std::string_view game,
                          const std::string& spec);

}  // namespace tabula::cli
