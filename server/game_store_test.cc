// The game store against a real SQLite file: what is written as games are played
// is what a restarted server reads back.
#include "server/game_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>

#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

namespace fs = std::filesystem;

class GameStoreTest : public ::testing::Test {
 protected:
  tabula::testing::ScratchDir dir_{"tabula_game_store_"};
  std::string path_ = dir_.file("games.db");
};

TEST_F(GameStoreTest, OngoingGamesAndPlayersSurviveAReopen) {
  {
    auto store = GameStore::open(path_);
    ASSERT_TRUE(store.ok()) << store.error();
    (*store)->save_player({"p1", "alice", "hash-a"});
    (*store)->save_player({"p2", "bob", "hash-b"});
    StoredGame open;
    open.id = "g1";
    open.game = "tictactoe";
    open.seats = {"p1", ""};
    (*store)->save_game(open);
    (*store)->set_seat("g1", 1, "p2");
    (*store)->add_move("g1", 0, "4");
    (*store)->add_move("g1", 1, "0");
    StoredGame done;
    done.id = "g2";
    done.game = "tictactoe";
    done.seats = {"p1", kAiSeat};
    done.moves = {"0", "4"};
    (*store)->save_game(done);
    (*store)->finish_game("g2", "win", 1, "resign");
    // The destructor writes everything queued.
  }
  auto store = GameStore::open(path_);
  ASSERT_TRUE(store.ok()) << store.error();
  auto players = (*store)->load_players();
  ASSERT_TRUE(players.ok()) << players.error();
  ASSERT_EQ(players->size(), 2u);
  auto games = (*store)->load_unfinished_games();
  ASSERT_TRUE(games.ok()) << games.error();
  ASSERT_EQ(games->size(), 1u);
  const StoredGame& game = games->front();
  EXPECT_EQ(game.id, "g1");
  EXPECT_EQ(game.seats[0], "p1");
  EXPECT_EQ(game.seats[1], "p2");
  EXPECT_EQ(game.moves, (std::vector<std::string>{"4", "0"}));
  EXPECT_EQ((*store)->write_failures(), 0);
}

TEST_F(GameStoreTest, FlushMakesWritesVisibleToAnotherConnection) {
  auto store = GameStore::open(path_);
  ASSERT_TRUE(store.ok());
  StoredGame game;
  game.id = "g9";
  game.game = "tictactoe";
  game.seats = {"p1", kAiSeat};
  (*store)->save_game(game);
  for (int ply = 0; ply < 5; ++ply) (*store)->add_move("g9", ply, std::to_string(ply));
  (*store)->flush();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM game_moves WHERE game_id='g9'", -1, &stmt,
                               nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), 5);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
}

// Runs `sql` on the file with SQLite itself; returns the first column of the
// first row ("" if none).
std::string raw_sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  std::string first;
  auto keep_first = [](void* out, int columns, char** values, char**) {
    auto& text = *static_cast<std::string*>(out);
    if (text.empty() && columns > 0 && values[0]) text = values[0];
    return 0;
  };
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), keep_first, &first, &error), SQLITE_OK)
      << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
  return first;
}

TEST_F(GameStoreTest, AFileFromBeforeWithoutRowidIsMigratedWithItsMoves) {
  { ASSERT_TRUE(GameStore::open(path_).ok()); }
  // The tables as the first server wrote them, with a game in progress.
  raw_sql(path_, R"sql(
    DROP TABLE game_moves;
    DROP INDEX games_ongoing;
    CREATE INDEX games_by_status ON games(status);
    CREATE TABLE game_moves (game_id TEXT NOT NULL REFERENCES games(id), ply INTEGER NOT NULL,
                             move TEXT NOT NULL, PRIMARY KEY (game_id, ply));
    INSERT INTO games(id, game, seat0, seat1, status, created_at)
      VALUES ('g1', 'tictactoe', 'p1', '@ai', 'ongoing', 1);
    INSERT INTO game_moves VALUES ('g1', 0, '4'), ('g1', 1, '0'), ('g1', 2, '8');
  )sql");
  auto store = GameStore::open(path_);
  ASSERT_TRUE(store.ok()) << store.error();
  auto games = (*store)->load_unfinished_games();
  ASSERT_TRUE(games.ok()) << games.error();
  ASSERT_EQ(games->size(), 1u);
  EXPECT_EQ(games->front().moves, (std::vector<std::string>{"4", "0", "8"}));
  store->reset();
  EXPECT_NE(raw_sql(path_, "SELECT sql FROM sqlite_master WHERE name = 'game_moves'")
                .find("WITHOUT ROWID"),
            std::string::npos);
  EXPECT_EQ(raw_sql(path_, "SELECT name FROM sqlite_master WHERE name = 'games_by_status'"), "");
  EXPECT_EQ(raw_sql(path_, "SELECT name FROM sqlite_master WHERE name LIKE 'game_moves_%'"), "");
  EXPECT_EQ(raw_sql(path_, "SELECT name FROM sqlite_master WHERE name = 'games_ongoing'"),
            "games_ongoing");
  EXPECT_EQ(raw_sql(path_, "PRAGMA integrity_check"), "ok");
}

TEST_F(GameStoreTest, AnUnopenableFileIsAnErrorNamingIt) {
  auto store = GameStore::open("/nonexistent-dir/x.db");
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.error().find("/nonexistent-dir/x.db"), std::string::npos) << store.error();
}

}  // namespace
}  // namespace tabula::server
