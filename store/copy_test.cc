// `tabula db copy` and `tabula db check` through the real binary: a SQLite
// database with every table filled (a Q-table trained, a value model's
// checkpoints and opening book, accounts, games and their moves, a finished
// tournament with ratings) copied to PostgreSQL and back gives the same rows,
// compared table by table with SQLite itself (not with the store's checksums);
// a copy into a database that is not empty writes nothing; `db check` finds
// what is wrong on either backend.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include <nlohmann/json.hpp>

#include "store/game_store.h"
#include "store/migrations.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::store {
namespace {

using tabula::testing::run_process;
using tabula::testing::tabula_binary;
using tabula::testing::TestDatabase;

// Every table of the SQLite database `db`, each row as typed text, sorted:
// what "the same tables" means.
std::string dump(const TestDatabase& db) {
  std::string out;
  for (const char* table :
       {"models", "q_values", "training_runs", "value_checkpoints", "value_books", "players",
        "games", "game_moves", "tournaments", "tournament_entrants", "tournament_games",
        "bot_ratings", "training_live"}) {
    std::vector<std::string> rows = db.rows(std::string("SELECT * FROM ") + table);
    std::sort(rows.begin(), rows.end());
    out += std::string(table) + " (" + std::to_string(rows.size()) + " rows):\n";
    for (const std::string& row : rows) out += row + "\n";
  }
  return out;
}

class DatabaseCopyTest : public ::testing::Test {
 protected:
  // A SQLite database with rows in every table, made by the commands and the
  // server's store as in use.
  void fill(const TestDatabase& db) {
    const auto train =
        run_process(tabula_binary(), {"train", "--game", "tictactoe", "--model", "ttt",
                                      "--episodes", "20000", "--db", db.url()});
    ASSERT_EQ(train.exit_code, 0) << train.err;
    const auto value =
        run_process(tabula_binary(), {"train", "--game", "checkers", "--learner", "ntuple",
                                      "--model", "v", "--episodes", "16", "--checkpoint-every", "8",
                                      "--eval-pairs", "0", "--db", db.url()});
    ASSERT_EQ(value.exit_code, 0) << value.err;
    const auto book = run_process(
        tabula_binary(), {"book", "build", "--game", "checkers", "--model", "v", "--openings",
                          TABULA_SOURCE_DIR "/data/three-move-openings.txt", "--searches", "2",
                          "--depth", "1", "--threads", "1", "--db", db.url()});
    ASSERT_EQ(book.exit_code, 0) << book.err;
    for (const char* bot : {"alpha", "beta"}) {
      ASSERT_EQ(run_process(tabula_binary(), {"bot", "add", bot, "--db", db.url()}).exit_code, 0);
    }
    auto store = GameStore::open(db.url());
    ASSERT_TRUE(store.ok()) << store.error();
    auto bots = (*store)->load_players();
    ASSERT_TRUE(bots.ok() && bots->size() == 2u);
    (*store)->save_player({"p1", "ann", "hash-ann", Role::kPlayer, 0});
    StoredGame open;
    open.id = "g1";
    open.game = "tictactoe";
    open.seats = {"p1", kAiSeat};
    (*store)->save_game(open);
    (*store)->add_move({"g1", 0, "4", std::nullopt, std::nullopt});
    TournamentRecord t;
    t.id = 1;
    t.name = "cup";
    t.game = "tictactoe";
    t.config = R"({"rounds":1})";
    t.created_at = 1000;
    t.entrants = {{(*bots)[0].name, (*bots)[0].id}, {(*bots)[1].name, (*bots)[1].id}};
    (*store)->save_tournament(t);
    SlotRecord slot;
    slot.round = 1;
    slot.second = 1;
    (*store)->save_round(1, {slot});
    StoredGame played;
    played.id = "g2";
    played.game = "tictactoe";
    played.seats = {(*bots)[0].id, (*bots)[1].id};
    played.slot = TournamentSlot{1, 1, 0, 0};
    (*store)->save_game(played);
    int ply = 0;
    for (const char* move : {"0", "3", "1", "4", "2"}) {
      (*store)->add_move(
          {"g2", ply++, move, 17 * ply, ply % 2 ? std::optional<std::int64_t>(9) : std::nullopt});
    }
    (*store)->finish_game("g2", GameStatus::kWin, 0, "", played.slot, 1001);
    (*store)->finish_tournament(1, 1002, {(*bots)[0].id, (*bots)[1].id},
                                [](const std::vector<BotRating>& before) {
                                  std::vector<BotRating> after = before;
                                  after[0].rating = 1612.34375;
                                  after[0].tournaments = after[1].tournaments = 1;
                                  return after;
                                });
  }
  tabula::testing::ScratchDir dir_{"tabula_copy_"};
};

TEST_F(DatabaseCopyTest, SqliteToPostgresToSqliteGivesTheSameTables) {
  const TestDatabase first(Backend::kSqlite, dir_, "first.db");
  fill(first);
  if (HasFatalFailure()) return;
  const TestDatabase postgres(Backend::kPostgres, dir_);
  const TestDatabase back(Backend::kSqlite, dir_, "back.db");
  const auto there =
      run_process(tabula_binary(), {"db", "copy", first.url(), postgres.url(), "--json"});
  ASSERT_EQ(there.exit_code, 0) << there.err;
  const auto report = nlohmann::json::parse(there.out);
  EXPECT_EQ(report["identical"], true);
  std::map<std::string, int> rows;
  for (const auto& table : report["tables"]) rows[table["table"]] = table["rows"];
  EXPECT_EQ(rows["q_values"], 2270);  // tic-tac-toe's learned table
  EXPECT_EQ(rows["value_checkpoints"], 3);
  EXPECT_EQ(rows["value_books"], 1);
  EXPECT_EQ(rows["game_moves"], 6);
  EXPECT_EQ(rows["bot_ratings"], 2);
  EXPECT_EQ(rows["distributed_runs"], 0);
  EXPECT_EQ(rows["training_live"], 2);  // each train command's last report
  ASSERT_EQ(rows.count("distributed_weights"), 1u);
  EXPECT_EQ(rows.at("distributed_weights"), 0);
  EXPECT_EQ(rows.size(), 18u);  // every table of the catalogue
  const auto again = run_process(tabula_binary(), {"db", "copy", postgres.url(), back.url()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(dump(back), dump(first));
  EXPECT_NE(dump(first).find("q_values (2270 rows):"), std::string::npos);
  // The copy on PostgreSQL is a database the commands use: its models play
  // and new rows get new ids.
  const auto eval =
      run_process(tabula_binary(), {"eval", "--game", "tictactoe", "--model", "ttt", "--db",
                                    postgres.url(), "--games", "10", "--json"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  const auto more = run_process(tabula_binary(), {"train", "--game", "tictactoe", "--model", "t2",
                                                  "--episodes", "100", "--db", postgres.url()});
  EXPECT_EQ(more.exit_code, 0) << more.err;
  EXPECT_EQ(postgres.query("SELECT count(DISTINCT id) FROM models"), "3");
  for (const TestDatabase* db : {&first, &postgres, &back}) {
    const auto checked = run_process(tabula_binary(), {"db", "check", db->url()});
    EXPECT_EQ(checked.exit_code, 0) << db->url() << ": " << checked.out << checked.err;
  }
}

TEST_F(DatabaseCopyTest, ACopyIntoADatabaseThatIsNotEmptyWritesNothing) {
  const TestDatabase from(Backend::kSqlite, dir_, "from.db");
  fill(from);
  if (HasFatalFailure()) return;
  const TestDatabase to(Backend::kPostgres, dir_);
  ASSERT_EQ(run_process(tabula_binary(), {"bot", "add", "only", "--db", to.url()}).exit_code, 0);
  const auto refused = run_process(tabula_binary(), {"db", "copy", from.url(), to.url()});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("is not empty"), std::string::npos) << refused.err;
  EXPECT_EQ(to.query("SELECT count(*) FROM players"), "1");
  EXPECT_EQ(to.query("SELECT count(*) FROM models"), "0");
}

class DatabaseCheckTest : public ::testing::TestWithParam<Backend> {
 protected:
  tabula::testing::ScratchDir dir_{"tabula_check_"};
  TestDatabase db_{GetParam(), dir_, "check.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, DatabaseCheckTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

TEST_P(DatabaseCheckTest, FindsOrphansGapsAndCountersThatDisagree) {
  ASSERT_EQ(run_process(tabula_binary(), {"train", "--game", "tictactoe", "--model", "m",
                                          "--episodes", "2000", "--db", db_.url()})
                .exit_code,
            0);
  const auto clean = run_process(tabula_binary(), {"db", "check", db_.url(), "--json"});
  ASSERT_EQ(clean.exit_code, 0) << clean.out << clean.err;
  EXPECT_EQ(nlohmann::json::parse(clean.out)["ok"], true);
  // A game whose second move is missing, and a Q-table row of no model.
  ASSERT_TRUE(
      db_.exec("INSERT INTO games(id, game, seat0, seat1, status, created_at) VALUES "
               "('g1', 'tictactoe', 'p', '@ai', 'ongoing', 1); "
               "INSERT INTO game_moves(game_id, ply, move) VALUES ('g1', 0, '4'), ('g1', 2, '0')"));
  if (!db_.sqlite()) {  // SQLite's foreign key refuses the orphan outright
    ASSERT_TRUE(db_.exec("INSERT INTO q_values VALUES (99, '\\x00', 0, 0.5, 1, 7)"));
  }
  ASSERT_TRUE(db_.exec("UPDATE models SET entries = entries + 1"));
  const auto found = run_process(tabula_binary(), {"db", "check", db_.url(), "--json"});
  EXPECT_EQ(found.exit_code, 1) << found.out;
  const auto report = nlohmann::json::parse(found.out.substr(0, found.out.find('\n')));
  EXPECT_EQ(report["ok"], false);
  const std::string problems = report["problems"].dump();
  EXPECT_NE(problems.find("a game whose moves have a gap: g1"), std::string::npos) << problems;
  EXPECT_NE(problems.find("entries differ from its rows: model m"), std::string::npos) << problems;
  if (!db_.sqlite()) {
    EXPECT_NE(problems.find("q_values of a missing model: model 99"), std::string::npos)
        << problems;
  }
  EXPECT_EQ(report["backend"], db_.sqlite() ? "sqlite" : "postgresql");
  EXPECT_EQ(report["schema_version"], kSchemaVersion);
}

}  // namespace
}  // namespace tabula::store
