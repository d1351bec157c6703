#include "clients/cli/data_paths.h"

#include <pwd.h>
#include <unistd.h>

#include <cstdlib>

#include "games/checkers/endgame_db.h"

namespace tabula::cli {
namespace fs = std::filesystem;

namespace {

// The running program's own path (/proc/self/exe: the binary, not a symlink to it).
fs::path program_path() {
  std::error_code error;
  const fs::path path = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::path() : path;
}

bool is_folder(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error);
}

const char* environment(const char* name) {
  const char* value = std::getenv(name);
  return value && *value ? value : nullptr;
}

// The most pieces of a checkers endgame database in `dir`, 0 for none.
int endgame_pieces_in(const std::string& dir) {
  for (int pieces = 6; pieces >= 1; --pieces) {
    std::error_code error;
    if (fs::exists(fs::path(dir) / checkers::endgame_file_name(pieces), error)) return pieces;
  }
  return 0;
}

}  // namespace

fs::path shipped_data_dir() {
  if (const char* dir = environment("TABULA_DATA_DIR")) return dir;
  const fs::path program = program_path();
  if (!program.empty()) {
    const fs::path installed = program.parent_path().parent_path() / "share" / "tabula";
    if (is_folder(installed)) return installed;
  }
  return TABULA_SOURCE_DATA_DIR;
}

std::string shipped_file(const std::string& name) {
  return (shipped_data_dir() / name).string();
}

std::string shipped_web_root() {
  const fs::path data = shipped_data_dir();
  if (is_folder(data / "web")) return (data / "web").string();
  return (data.parent_path() / "clients" / "web").string();
}

fs::path user_data_dir() {
  if (const char* xdg = environment("XDG_DATA_HOME"); xdg && xdg[0] == '/') {
    return fs::path(xdg) / "tabula";
  }
  const char* home = environment("HOME");
  if (!home) {
    const passwd* entry = getpwuid(getuid());
    home = entry && entry->pw_dir ? entry->pw_dir : "/";
  }
  return fs::path(home) / ".local" / "share" / "tabula";
}

std::string default_db_path() {
  return (user_data_dir() / "tabula.db").string();
}

std::string default_endgame_dir() {
  return (user_data_dir() / "endgame").string();
}

std::vector<std::string> endgame_search_dirs() {
  return {default_endgame_dir(), (shipped_data_dir() / "endgame").string()};
}

std::string find_endgame_dir() {
  std::string best;
  int best_pieces = 0;
  for (const std::string& dir : endgame_search_dirs()) {
    if (const int pieces = endgame_pieces_in(dir); pieces > best_pieces) {
      best = dir;
      best_pieces = pieces;
    }
  }
  return best;
}

std::string endgame_search_dirs_text() {
  const auto dirs = endgame_search_dirs();
  return dirs[0] + " or " + dirs[1];
}

}  // namespace tabula::cli
