// SQLite files opened as Tabula's database: corrupt, truncated, a foreign
// schema, an old version. Opening either works or fails with an error, and
// every read the server and the CLI do at start either works or fails with
// an error: the models and their tables, the players, the unfinished games,
// the bots.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "store/accounts.h"
#include "store/database.h"
#include "store/game_store.h"
#include "store/models.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

void read_everything(const std::string& path) {
  if (auto models = tabula::store::ModelLibrary::open(path); models.ok()) {
    if (auto listed = (*models)->list_models(); listed.ok()) {
      for (const auto& model : *listed) {
        tabula::QTable table;
        (void)(*models)->load_table(model.id, table);
      }
    }
  }
  if (auto games = tabula::store::GameStore::open(path); games.ok()) {
    (void)(*games)->load_players();
    (void)(*games)->load_unfinished_games();
    (void)(*games)->max_game_id();
    (void)(*games)->load_tournaments();
  }
  if (auto db = tabula::store::open_database(path, tabula::store::Access::kWrite); db.ok()) {
    (void)tabula::store::AccountRepository(**db).list_bots();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = tabula::fuzz::scratch_file(
      std::string_view(reinterpret_cast<const char*>(data), size), ".db");
  for (const char* suffix : {"-wal", "-shm", "-journal"}) std::filesystem::remove(path + suffix);
  read_everything(path);
  return 0;
}
