// Where Tabula's files are, wherever it runs: from its build tree, installed
// under a prefix (`cmake --install`, the Debian package), or a prefix moved
// elsewhere. Two kinds of files:
//  - What Tabula ships (the web client, the default checkers model and its
//    checkpoints, the three-move openings, the schema): read-only, found
//    relative to the program itself, so a relocated prefix works.
//  - What the user makes (the database, endgame databases, trained models):
//    the XDG data folder, $XDG_DATA_HOME/tabula (~/.local/share/tabula), unless
//    --db / --endgame-dir say otherwise. The service gives /var/lib/tabula.
// Every default path of the `tabula` commands comes from here.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tabula::cli {

// The shipped files' folder: $TABULA_DATA_DIR when set; else PREFIX/share/tabula
// when the program is PREFIX/bin/tabula and that folder exists; else the data/
// folder of the source tree the program was built from.
std::filesystem::path shipped_data_dir();

// shipped_data_dir() / `name`.
std::string shipped_file(const std::string& name);

// The web client's folder: web/ in the shipped folder (installed), else the
// source tree's clients/web.
std::string shipped_web_root();

// $XDG_DATA_HOME/tabula when XDG_DATA_HOME is an absolute path, else
// $HOME/.local/share/tabula (the XDG Base Directory default). Not created here:
// the store makes the folder when it first writes a database there.
std::filesystem::path user_data_dir();

// The default --db: user_data_dir() / "tabula.db".
std::string default_db_path();

// Where `tabula endgame build` writes by default: user_data_dir() / "endgame".
std::string default_endgame_dir();

// The folders searched for checkers endgame databases when no --endgame-dir is
// given: the user's (default_endgame_dir()) and the shipped one's endgame/.
std::vector<std::string> endgame_search_dirs();

// Of endgame_search_dirs(), the one holding the largest database (the most
// pieces; the user's on a tie), or "" when none holds one.
std::string find_endgame_dir();

// The folders of endgame_search_dirs() in words, for "no database in ..." lines.
std::string endgame_search_dirs_text();

}  // namespace tabula::cli
