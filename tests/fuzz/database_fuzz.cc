// SQLite files opened as Tabula's database: corrupt, truncated, a foreign
// schema, an old version. Opening either works or fails with an error, and
// every read the server and the CLI do at start either works or fails with
// an error: the models and their tables, the players, the unfinished games,
// the bots.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "engine/store.h"
#include "server/accounts.h"
#include "server/game_store.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

void read_everything(const std::string& path) {
  if (auto store = tabula::Store::open(path, tabula::sql::Database::Access::kRead); store.ok()) {
    if (auto models = (*store)->list_models(); models.ok()) {
      for (const auto& model : *models) {
        tabula::QTable table;
        (void)(*store)->load_table(model.id, table);
      }
    }
  }
  if (auto games = tabula::server::GameStore::open(path); games.ok()) {
    (void)(*games)->load_players();
    (void)(*games)->load_unfinished_games();
    (void)(*games)->max_game_id();
  }
  if (auto server = tabula::server::open_server_database(path); server.ok()) {
    (void)tabula::server::list_bots((*server)->database());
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
