// The server's store (store/game_store.h) against a real database on both
// backends: what is written as games are played is what a restarted server
// reads back, each write once however often it is repeated; a SQLite file from
// before the migration list is upgraded with its games; and on PostgreSQL a
// server restart under the writer loses nothing and writes nothing twice.
#include "store/game_store.h"

#include <gtest/gtest.h>

#include <thread>

#include "store/database.h"
#include "store/migrations.h"
#include "tests/postgres_server.h"
#include "tests/pre_store_schema.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::store {
namespace {

using tabula::testing::TestDatabase;

class GameStoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  tabula::testing::ScratchDir dir_{"tabula_game_store_"};
  TestDatabase db_{GetParam(), dir_, "games.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, GameStoreTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

StoredGame game_of(const std::string& id, std::array<std::string, 2> seats,
                   std::vector<std::string> moves = {}) {
  StoredGame game;
  game.id = id;
  game.game = "tictactoe";
  game.seats = std::move(seats);
  game.moves = std::move(moves);
  return game;
}

TEST_P(GameStoreTest, OngoingGamesAndPlayersSurviveAReopen) {
  {
    auto store = GameStore::open(db_.url());
    ASSERT_TRUE(store.ok()) << store.error();
    (*store)->save_player({"p1", "alice", "hash-a", Role::kPlayer, 0});
    (*store)->save_player({"p2", "bob", "hash-b", Role::kPlayer, 0});
    (*store)->save_game(game_of("g1", {"p1", ""}));
    (*store)->set_seat("g1", 1, "p2");
    (*store)->add_move({"g1", 0, "4", std::nullopt, std::nullopt});
    (*store)->add_move({"g1", 1, "0", 120, 95});
    (*store)->save_game(game_of("g2", {"p1", kAiSeat}, {"0", "4"}));
    (*store)->finish_game("g2", GameStatus::kWin, 1, "resign");
    // The destructor writes everything queued.
  }
  auto store = GameStore::open(db_.url());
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
  EXPECT_EQ(game.move_ms, (std::vector<std::int64_t>{0, 120}));
  EXPECT_EQ((*store)->write_failures(), 0);
  EXPECT_EQ(db_.query("SELECT status FROM games WHERE id = 'g2'"), "win");
  EXPECT_EQ(db_.query("SELECT bot_ms FROM game_moves WHERE game_id = 'g1' AND ply = 1"), "95");
  EXPECT_EQ(db_.query("SELECT max_id FROM (SELECT MAX(id) AS max_id FROM games) m"), "g2");
}

TEST_P(GameStoreTest, FlushMakesWritesVisibleToAnotherConnection) {
  auto store = GameStore::open(db_.url());
  ASSERT_TRUE(store.ok()) << store.error();
  (*store)->save_game(game_of("g9", {"p1", kAiSeat}));
  for (int ply = 0; ply < 5; ++ply) {
    (*store)->add_move({"g9", ply, std::to_string(ply), std::nullopt, std::nullopt});
  }
  (*store)->flush();
  EXPECT_EQ(db_.query("SELECT COUNT(*) FROM game_moves WHERE game_id = 'g9'"), "5");
}

// A write repeated (as the writer repeats a batch whose commit a lost
// connection cut off) has the effect of one: the same game, the same moves.
TEST_P(GameStoreTest, RepeatedWritesAreWrittenOnce) {
  {
    auto store = GameStore::open(db_.url());
    ASSERT_TRUE(store.ok()) << store.error();
    for (int again = 0; again < 2; ++again) {
      (*store)->save_game(game_of("g1", {"p1", kAiSeat}, {"4"}));
      (*store)->add_move({"g1", 1, "0", std::nullopt, std::nullopt});
      (*store)->add_move({"g1", 2, "8", std::nullopt, std::nullopt});
      (*store)->flush();
    }
    // A move already written keeps what it has.
    (*store)->add_move({"g1", 2, "6", std::nullopt, std::nullopt});
  }
  EXPECT_EQ(db_.query("SELECT COUNT(*) FROM games"), "1");
  EXPECT_EQ(db_.query("SELECT COUNT(*) FROM game_moves"), "3");
  EXPECT_EQ(db_.query("SELECT move FROM game_moves WHERE ply = 2"), "8");
}

TEST_P(GameStoreTest, ATournamentAndItsSlotsComeBackAsWritten) {
  {
    auto store = GameStore::open(db_.url());
    ASSERT_TRUE(store.ok()) << store.error();
    (*store)->save_player({"b1", "alpha", "h1", Role::kBot, 0});
    (*store)->save_player({"b2", "beta", "h2", Role::kBot, 0});
    TournamentRecord t;
    t.id = 7;
    t.name = "spring";
    t.game = "tictactoe";
    t.format = TournamentFormat::kSwiss;
    t.config = R"({"rounds":2})";
    t.created_at = 1000;
    t.entrants = {{"alpha", "b1"}, {"beta", "b2"}};
    (*store)->save_tournament(t);
    (*store)->save_tournament_status(7, TournamentStatus::kRunning, 1001, 0);
    SlotRecord first, bye;
    first.round = 1;
    first.first = 0;
    first.second = 1;
    bye.round = 1;
    bye.pairing = 1;
    bye.first = 1;
    bye.status = SlotStatus::kBye;
    (*store)->save_round(7, {first, bye});
    StoredGame game = game_of("g1", {"b1", "b2"});
    game.slot = TournamentSlot{7, 1, 0, 0};
    game.created_at = 1002;
    (*store)->save_game(game);
    for (int ply = 0; ply < 5; ++ply) {
      (*store)->add_move({"g1", ply, "m" + std::to_string(ply), 10 * ply, std::nullopt});
    }
    (*store)->finish_game("g1", GameStatus::kWin, 0, "", game.slot, 1003);
    // The tournament's end rates its bots once, however often it is written.
    for (int again = 0; again < 2; ++again) {
      (*store)->finish_tournament(7, 1004, {"b1", "b2"}, [](const std::vector<BotRating>& before) {
        std::vector<BotRating> after = before;
        after[0].rating += 100;
        after[0].tournaments += 1;
        after[1].tournaments += 1;
        return after;
      });
    }
  }
  auto store = GameStore::open(db_.url());
  ASSERT_TRUE(store.ok()) << store.error();
  auto loaded = (*store)->load_tournaments();
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  ASSERT_EQ(loaded->size(), 1u);
  const StoredTournament& t = loaded->front();
  EXPECT_EQ(t.record.name, "spring");
  EXPECT_EQ(t.record.format, TournamentFormat::kSwiss);
  EXPECT_EQ(t.record.status, TournamentStatus::kFinished);
  EXPECT_EQ(t.record.started_at, 1001);
  EXPECT_EQ(t.record.finished_at, 1004);
  ASSERT_EQ(t.record.entrants.size(), 2u);
  EXPECT_EQ(t.record.entrants[1].player, "b2");
  ASSERT_EQ(t.slots.size(), 2u);
  EXPECT_EQ(t.slots[0].game_id, "g1");
  EXPECT_EQ(t.slots[0].status, SlotStatus::kWin);
  EXPECT_EQ(t.slots[0].started_at, 1002);
  EXPECT_EQ(t.slots[0].finished_at, 1003);
  EXPECT_EQ(t.slots[0].moves, (std::vector<std::string>{"m0", "m1", "m2", "m3", "m4"}));
  EXPECT_EQ(t.slots[0].move_ms.back(), 40);
  EXPECT_EQ(t.slots[1].status, SlotStatus::kBye);
  EXPECT_EQ(db_.query("SELECT CAST(rating AS BIGINT) FROM bot_ratings WHERE player = 'b1'"),
            "1600");
  EXPECT_EQ(db_.query("SELECT tournaments FROM bot_ratings WHERE player = 'b2'"), "1");
  auto unfinished = (*store)->load_unfinished_games();
  ASSERT_TRUE(unfinished.ok()) << unfinished.error();
  EXPECT_TRUE(unfinished->empty());
}

// A SQLite file the first server wrote, before the one migration list: its
// moves in a rowid table, its games indexed by status. Opened, it is upgraded
// in place with its game in progress.
TEST(GameStoreSqliteTest, AFileFromBeforeWithoutRowidIsMigratedWithItsMoves) {
  tabula::testing::ScratchDir dir("tabula_game_store_");
  const TestDatabase db(Backend::kSqlite, dir, "old.db");
  // A version-2 file (the learner's tables) with the first server's tables.
  ASSERT_TRUE(db.exec(tabula::testing::kPreStoreLearnerTables));
  ASSERT_TRUE(db.exec(R"sql(
    INSERT INTO models VALUES (1, 'm', 'tictactoe', '{}', '{}', 10, 1, 1,
      '2026-12-01T10:00:00Z', '2026-12-02T10:00:00Z');
    INSERT INTO q_values VALUES (1, x'0102', 4, 0.5, 3, 77);
    INSERT INTO training_runs VALUES (1, 1, '2026-12-01T10:00:00Z', NULL, 0, 10, 1, 1, 'self',
      'running', '[]');
    CREATE TABLE players (id TEXT PRIMARY KEY, name TEXT NOT NULL, token_hash TEXT NOT NULL UNIQUE,
      created_at INTEGER NOT NULL);
    CREATE TABLE games (id TEXT PRIMARY KEY, game TEXT NOT NULL, model TEXT NOT NULL DEFAULT '',
      seat0 TEXT NOT NULL, seat1 TEXT NOT NULL, status TEXT NOT NULL,
      winner INTEGER NOT NULL DEFAULT -1, reason TEXT NOT NULL DEFAULT '',
      created_at INTEGER NOT NULL, finished_at INTEGER);
    CREATE INDEX games_by_status ON games(status);
    CREATE TABLE game_moves (game_id TEXT NOT NULL REFERENCES games(id), ply INTEGER NOT NULL,
                             move TEXT NOT NULL, PRIMARY KEY (game_id, ply));
    INSERT INTO games(id, game, seat0, seat1, status, created_at)
      VALUES ('g1', 'tictactoe', 'p1', '@ai', 'ongoing', 1);
    INSERT INTO game_moves VALUES ('g1', 0, '4'), ('g1', 1, '0'), ('g1', 2, '8');
    PRAGMA user_version = 2;
  )sql"));
  {
    auto store = GameStore::open(db.url());
    ASSERT_TRUE(store.ok()) << store.error();
    auto games = (*store)->load_unfinished_games();
    ASSERT_TRUE(games.ok()) << games.error();
    ASSERT_EQ(games->size(), 1u);
    EXPECT_EQ(games->front().moves, (std::vector<std::string>{"4", "0", "8"}));
  }
  EXPECT_EQ(db.query("PRAGMA user_version"), std::to_string(kSchemaVersion));
  EXPECT_NE(
      db.query("SELECT sql FROM sqlite_master WHERE name = 'game_moves'").find("WITHOUT ROWID"),
      std::string::npos);
  EXPECT_EQ(db.query("SELECT name FROM sqlite_master WHERE name = 'games_by_status'"), "");
  EXPECT_EQ(db.query("SELECT name FROM sqlite_master WHERE name LIKE 'game_moves_%'"), "");
  EXPECT_EQ(db.query("SELECT name FROM sqlite_master WHERE name = 'games_ongoing'"),
            "games_ongoing");
  // The learner's ISO times are unix seconds now, its rows all there.
  EXPECT_EQ(db.query("SELECT created_at FROM models"), "1796119200");
  EXPECT_EQ(db.query("SELECT typeof(updated_at) FROM models"), "integer");
  EXPECT_EQ(db.query("SELECT started_at FROM training_runs"), "1796119200");
  EXPECT_EQ(db.query("SELECT ended_at IS NULL FROM training_runs"), "1");
  EXPECT_EQ(db.query("SELECT COUNT(*) FROM q_values"), "1");
  EXPECT_EQ(db.query("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(db.query("PRAGMA foreign_key_check"), "");
}

TEST(GameStoreSqliteTest, AnUnopenableFileIsAnErrorNamingIt) {
  auto store = GameStore::open("/nonexistent-dir/x.db");
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.error().find("/nonexistent-dir/x.db"), std::string::npos) << store.error();
}

// PostgreSQL restarted under the writer (a private server: the shared one
// serves other tests): the writes queued meanwhile are written once it is
// back, the health says so while it is away, and nothing is written twice.
TEST(GameStorePostgresTest, WritesQueuedWhileTheServerRestartsAreWrittenOnceItIsBack) {
  auto server = tabula::testing::PostgresServer::start_new();
  ASSERT_TRUE(server.ok()) << server.error();
  auto url = (*server)->create_database();
  ASSERT_TRUE(url.ok()) << url.error();
  GameStoreOptions options;
  options.first_retry = std::chrono::milliseconds(20);
  options.longest_retry = std::chrono::milliseconds(200);
  options.log = [](const std::string&) {};
  auto store = GameStore::open(*url, options);
  ASSERT_TRUE(store.ok()) << store.error();
  (*store)->save_game(game_of("g1", {"p1", kAiSeat}));
  (*store)->add_move({"g1", 0, "4", std::nullopt, std::nullopt});
  (*store)->flush();
  ASSERT_TRUE((*server)->stop(/*immediate=*/true).ok());
  for (int ply = 1; ply < 6; ++ply) {
    (*store)->add_move({"g1", ply, std::to_string(ply), std::nullopt, std::nullopt});
  }
  (*store)->save_game(game_of("g2", {"p2", kAiSeat}));
  // The writer finds the server gone and says so.
  for (int i = 0; i < 200 && (*store)->health().connected; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const StoreHealth away = (*store)->health();
  EXPECT_FALSE(away.connected);
  EXPECT_GE(away.queued_writes, 6);
  EXPECT_FALSE((*store)->find_account("x").ok());  // reads fail at once, saying why
  ASSERT_TRUE((*server)->start().ok());
  (*store)->flush();
  const StoreHealth back = (*store)->health();
  EXPECT_TRUE(back.connected);
  EXPECT_EQ(back.queued_writes, 0);
  EXPECT_GE(back.reconnects, 1);
  EXPECT_EQ((*store)->write_failures(), 0);
  auto games = (*store)->load_unfinished_games();
  ASSERT_TRUE(games.ok()) << games.error();
  ASSERT_EQ(games->size(), 2u);
  EXPECT_EQ(games->front().moves, (std::vector<std::string>{"4", "1", "2", "3", "4", "5"}));
}

}  // namespace
}  // namespace tabula::store
