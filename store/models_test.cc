// The store's ground floor and the learner's repository on both backends:
// what --db takes; that the catalogue db copy uses is the schema the migrations
// make; that a checkpoint writes only the rows changed since the previous one
// (counted by a trigger the test puts on q_values, the database's own count of
// the rows written); a value model's checkpoints and opening books kept and
// read back; the schema's version, the upgrade of a version-3 database and the
// refusal of a newer one.
#include "store/models.h"

#include <gtest/gtest.h>

#include "store/catalog.h"
#include "store/database.h"
#include "store/migrations.h"
#include "store/url.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::store {
namespace {

using tabula::testing::TestDatabase;

TEST(DatabaseUrl, FilesPostgresUrlsAndKeywordStringsAndNoPasswords) {
  auto file = parse_database_url("data/tabula.db");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->backend, Backend::kSqlite);
  EXPECT_EQ(file->path, "data/tabula.db");
  auto prefixed = parse_database_url("sqlite:/tmp/x.db");
  ASSERT_TRUE(prefixed.ok());
  EXPECT_EQ(prefixed->path, "/tmp/x.db");
  EXPECT_EQ(parse_database_url("sqlite:///tmp/x.db")->path, "/tmp/x.db");
  auto url = parse_database_url("postgresql://tabula@db.example:5433/games?sslmode=require");
  ASSERT_TRUE(url.ok());
  EXPECT_EQ(url->backend, Backend::kPostgres);
  EXPECT_EQ(url->conninfo, "postgresql://tabula@db.example:5433/games?sslmode=require");
  EXPECT_EQ(parse_database_url("postgres://h/d")->backend, Backend::kPostgres);
  auto keywords = parse_database_url("host=127.0.0.1 port=5432 dbname=tabula user=tabula");
  ASSERT_TRUE(keywords.ok());
  EXPECT_EQ(keywords->backend, Backend::kPostgres);
  for (const char* secret :
       {"postgresql://tabula:hunter2@h/d", "postgresql://h/d?password=hunter2",
        "host=h password=hunter2 dbname=d", "host=h password = 'hunter 2' dbname=d"}) {
    auto refused = parse_database_url(secret);
    ASSERT_FALSE(refused.ok()) << secret;
    EXPECT_NE(refused.error().find("PGPASSWORD"), std::string::npos) << refused.error();
    EXPECT_EQ(refused.error().find("hunter"), std::string::npos) << refused.error();
  }
  // A value that merely contains the word is not a password.
  EXPECT_TRUE(parse_database_url("host=h dbname=passwords").ok());
  EXPECT_FALSE(parse_database_url("mysql://h/d").ok());
  EXPECT_FALSE(parse_database_url("sqlite:").ok());
}

class ModelsTest : public ::testing::TestWithParam<Backend> {
 protected:
  tabula::testing::ScratchDir dir_{"tabula_models_"};
  TestDatabase db_{GetParam(), dir_, "models.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, ModelsTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

// db copy moves the catalogue's columns: they must be every column of every
// table the migrations made, no more, no fewer.
TEST_P(ModelsTest, TheCatalogueIsTheSchemaTheMigrationsMake) {
  auto connection = open_database(db_.url(), Access::kWrite);
  ASSERT_TRUE(connection.ok()) << connection.error();
  EXPECT_EQ(*(*connection)->schema_version(), kSchemaVersion);
  for (const TableInfo& table : catalog()) {
    const std::string count =
        db_.sqlite() ? "SELECT count(*) FROM pragma_table_info('" + std::string(table.name) + "')"
                     : "SELECT count(*) FROM information_schema.columns WHERE table_schema = "
                       "current_schema() AND table_name = '" +
                           std::string(table.name) + "'";
    EXPECT_EQ(db_.query(count), std::to_string(table.columns.size())) << table.name;
    std::string columns;
    for (const BulkColumn& column : table.columns) {
      columns += (columns.empty() ? "" : ", ") + std::string(column.name);
    }
    EXPECT_TRUE(db_.exec("SELECT " + columns + " FROM " + table.name + " WHERE 1 = 0"))
        << table.name;
  }
}

// Rows of `table` with keys "0".."n-1", two entries each.
QTable table_of_rows(int n) {
  QTable table;
  for (int r = 0; r < n; ++r) {
    const std::string key = std::to_string(r);
    const QEntry entries[] = {{0, 1, 0.5}, {1, 2, -0.25}};
    table.insert_entries(key, static_cast<std::uint64_t>(r) * 0x9E3779B97F4A7C15ULL, entries);
  }
  return table;
}

TEST_P(ModelsTest, ACheckpointWritesOnlyTheRowsChangedSinceThePreviousOne) {
  auto sink = TrainingStore::open(db_.url());
  ASSERT_TRUE(sink.ok()) << sink.error();
  auto model = (*sink)->create_model("m", "tictactoe", "{}", "{}");
  ASSERT_TRUE(model.ok()) << model.error();
  // The database counts every row written to q_values, inserted or updated.
  ASSERT_TRUE(
      db_.exec("CREATE TABLE row_writes (n BIGINT NOT NULL); "
               "INSERT INTO row_writes VALUES (0)"));
  if (db_.sqlite()) {
    ASSERT_TRUE(
        db_.exec("CREATE TRIGGER counted_insert AFTER INSERT ON q_values BEGIN "
                 "UPDATE row_writes SET n = n + 1; END; "
                 "CREATE TRIGGER counted_update AFTER UPDATE ON q_values BEGIN "
                 "UPDATE row_writes SET n = n + 1; END"));
  } else {
    ASSERT_TRUE(
        db_.exec("CREATE FUNCTION count_row_write() RETURNS trigger AS $$ BEGIN "
                 "UPDATE row_writes SET n = n + 1; RETURN NULL; END $$ LANGUAGE plpgsql; "
                 "CREATE TRIGGER counted AFTER INSERT OR UPDATE ON q_values FOR EACH ROW "
                 "EXECUTE FUNCTION count_row_write()"));
  }
  QTable table = table_of_rows(1000);
  Checkpoint c;
  c.model_id = model->id;
  std::int64_t total = 0;
  const auto rows_written = [&] {
    EXPECT_TRUE((*sink)->save_checkpoint(c, table).ok());
    EXPECT_TRUE(table.dirty_rows().empty());
    const std::int64_t now = std::stoll(db_.query("SELECT n FROM row_writes"));
    const std::int64_t written = now - total;
    total = now;
    return written;
  };
  table.mark_all_dirty();
  EXPECT_EQ(rows_written(), 2000);  // every entry, the first time
  EXPECT_EQ(rows_written(), 0);     // nothing changed since

  // Three states learned something and two are new: only their ten entries
  // are written.
  for (int r : {7, 500, 999}) {
    table.row(r)[1].q += 1;
    ++table.row(r)[1].visits;
    table.mark_dirty(r);
  }
  const QEntry fresh[] = {{0, 1, 0.125}, {1, 0, 0.0}};
  for (const char* key : {"new-a", "new-b"}) {
    table.mark_dirty(table.insert_entries(key, std::hash<std::string_view>{}(key), fresh));
  }
  EXPECT_EQ(rows_written(), 10);
  QTable loaded;
  ASSERT_TRUE((*sink)->models()->load_table(model->id, loaded).ok());
  EXPECT_TRUE(loaded.same_values(table));  // and they are the new values
  EXPECT_EQ(db_.query("SELECT states FROM models"), "1002");
}

TEST_P(ModelsTest, ValueCheckpointsAreKeptEachWithItsWeightsAndEvaluation) {
  auto sink = TrainingStore::open(db_.url());
  ASSERT_TRUE(sink.ok()) << sink.error();
  auto model = (*sink)->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
  ASSERT_TRUE(model.ok()) << model.error();
  auto run = (*sink)->begin_run({model->id, 0, 7, 2, "self"});
  ASSERT_TRUE(run.ok()) << run.error();
  // Bytes of every value, a zero among them, as weights.
  std::string weights;
  for (int i = 0; i < 3 * 256; ++i) weights += static_cast<char>(i % 256);
  Checkpoint progress;
  progress.model_id = model->id;
  progress.run_id = *run;
  for (std::int64_t games : {0, 100, 200}) {
    progress.run_episodes = games;
    progress.metrics = "[{\"games\":" + std::to_string(games) + "}]";
    progress.status = games == 200 ? RunStatus::kFinished : RunStatus::kRunning;
    ValueCheckpoint checkpoint{games, 0.5 * static_cast<double>(games), "{}",
                               weights + std::to_string(games), 0};
    ASSERT_TRUE((*sink)->save_value_checkpoint(progress, checkpoint, 12345).ok());
  }
  ASSERT_TRUE((*sink)->set_checkpoint_evaluation(model->id, 100, R"({"vs":{}})").ok());
  const auto models = (*sink)->models();
  auto newest = models->load_value_checkpoint(model->id, std::nullopt);
  ASSERT_TRUE(newest.ok() && newest->has_value());
  EXPECT_EQ((*newest)->games, 200);
  EXPECT_EQ((*newest)->weights, weights + "200");
  EXPECT_EQ((*newest)->seconds, 100.0);
  auto middle = models->load_value_checkpoint(model->id, 100);
  ASSERT_TRUE(middle.ok() && middle->has_value());
  EXPECT_EQ((*middle)->evaluation, R"({"vs":{}})");
  EXPECT_FALSE(models->load_value_checkpoint(model->id, 150)->has_value());
  auto listed = models->list_value_checkpoints(model->id);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 3u);
  EXPECT_TRUE((*listed)[0].weights.empty());
  EXPECT_GT((*listed)[0].created_at, 1700000000);  // unix seconds
  auto info = require_model(*models, "v");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->episodes, 200);
  EXPECT_EQ(info->entries, 12345);
  auto runs = ModelLibrary::at(db_.url())->list_runs(model->id);
  ASSERT_TRUE(runs.ok() && runs->size() == 1u);
  EXPECT_EQ(runs->front().status, RunStatus::kFinished);
  EXPECT_EQ(runs->front().metrics, "[{\"games\":200}]");
  EXPECT_TRUE(runs->front().ended_at.has_value());
}

// A trainer's live row (store/training_live.h): one per run, rewritten by each
// report, read back with its model and run; the window leaves out the old.
TEST_P(ModelsTest, ALiveReportIsOneRowPerRunReadBackWithItsModelAndAge) {
  auto sink = TrainingStore::open(db_.url());
  ASSERT_TRUE(sink.ok()) << sink.error();
  auto model = (*sink)->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
  ASSERT_TRUE(model.ok()) << model.error();
  auto connection = open_database(db_.url(), Access::kWrite);
  ASSERT_TRUE(connection.ok()) << connection.error();
  TrainingLiveRepository live(**connection);
  EXPECT_FALSE(live.newest_run("v")->has_value());  // no run yet
  auto first = (*sink)->begin_run({model->id, 0, 7, 1, "self"});
  auto second = (*sink)->begin_run({model->id, 0, 7, 1, "distributed"});
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(live.newest_run("v")->value(), *second);
  EXPECT_FALSE(live.newest_run("w")->has_value());

  ASSERT_TRUE(live.report({*first, TrainingRole::kSingle, 10, 100, 5.0, 0, 0, 0}).ok());
  ASSERT_TRUE(live.report({*second, TrainingRole::kLearner, 20, 200, 7.5, 10, 2, 1}).ok());
  ASSERT_TRUE(live.report({*second, TrainingRole::kLearner, 40, 200, 12.5, 30, 3, 2}).ok());
  EXPECT_EQ(db_.query("SELECT count(*) FROM training_live"), "2");
  auto recent = ModelLibrary::at(db_.url())->live_trainings(60'000);
  ASSERT_TRUE(recent.ok()) << recent.error();
  ASSERT_EQ(recent->size(), 2u);
  const LiveTraining& learner = (*recent)[1];
  EXPECT_EQ(learner.report.run_id, *second);
  EXPECT_EQ(learner.report.role, TrainingRole::kLearner);
  EXPECT_EQ(learner.report.games, 40);
  EXPECT_EQ(learner.report.target, 200);
  EXPECT_EQ(learner.report.games_per_second, 12.5);
  EXPECT_EQ(learner.report.weights_version, 30);
  EXPECT_EQ(learner.report.workers, 3);
  EXPECT_EQ(learner.report.evaluations, 2);
  EXPECT_EQ(learner.model, "v");
  EXPECT_EQ(learner.game, "checkers");
  EXPECT_EQ(learner.model_id, model->id);
  EXPECT_EQ(learner.status, RunStatus::kRunning);
  EXPECT_GE(learner.age_ms, 0);
  EXPECT_LT(learner.age_ms, 60'000);
  EXPECT_EQ((*recent)[0].report.role, TrainingRole::kSingle);
  // A row last written a minute ago is outside a 30-second window.
  ASSERT_TRUE(db_.exec("UPDATE training_live SET updated_ms = updated_ms - 60000 WHERE run_id = " +
                       std::to_string(*first)));
  recent = ModelLibrary::at(db_.url())->live_trainings(30'000);
  ASSERT_TRUE(recent.ok());
  ASSERT_EQ(recent->size(), 1u);
  EXPECT_EQ(recent->front().report.run_id, *second);
  // The run's row goes with its model, and its live row with it.
  ASSERT_TRUE(db_.exec(std::string(db_.sqlite() ? "PRAGMA foreign_keys = ON; " : "") +
                       "DELETE FROM models"));
  EXPECT_EQ(db_.query("SELECT count(*) FROM training_live"), "0");
}

TEST_P(ModelsTest, OpeningBooksAreKeptOnePerCheckpointAndReplacedWhenBuiltAgain) {
  auto sink = TrainingStore::open(db_.url());
  ASSERT_TRUE(sink.ok()) << sink.error();
  auto model = (*sink)->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
  ASSERT_TRUE(model.ok()) << model.error();
  auto other = (*sink)->create_model("w", "checkers", "{}", R"({"learner":"ntuple"})");
  ASSERT_TRUE(other.ok()) << other.error();
  // Every byte value, zeros among them, as a book.
  std::string book;
  for (int i = 0; i < 2 * 256; ++i) book += static_cast<char>(i % 256);
  ASSERT_TRUE((*sink)->save_value_book(model->id, 100, book, 37).ok());
  ASSERT_TRUE((*sink)->save_value_book(model->id, 200, book + "200", 38).ok());
  const auto models = (*sink)->models();
  auto at_100 = models->load_value_book(model->id, 100);
  ASSERT_TRUE(at_100.ok()) << at_100.error();
  ASSERT_TRUE(at_100->has_value());
  EXPECT_EQ(**at_100, book);
  EXPECT_EQ(**models->load_value_book(model->id, 200), book + "200");
  // No book: another checkpoint, another model.
  EXPECT_FALSE(models->load_value_book(model->id, 150)->has_value());
  EXPECT_FALSE(models->load_value_book(other->id, 100)->has_value());
  // Built again, the book replaces the one before.
  ASSERT_TRUE((*sink)->save_value_book(model->id, 100, "again", 1).ok());
  EXPECT_EQ(**models->load_value_book(model->id, 100), "again");
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_books"), "2");
  EXPECT_EQ(db_.query("SELECT positions FROM value_books WHERE games = 100"), "1");
  EXPECT_EQ(db_.query("SELECT length(book) FROM value_books WHERE games = 200"),
            std::to_string(book.size() + 3));
  EXPECT_GT(std::stoll(db_.query("SELECT created_at FROM value_books WHERE games = 200")),
            1700000000);  // unix seconds
}

// A database at version 3 (this list's: no value_books yet) gains the table.
TEST_P(ModelsTest, AVersion3DatabaseIsUpgradedWithTheBooksTable) {
  {
    auto made = open_database(db_.url(), Access::kWrite);
    ASSERT_TRUE(made.ok()) << made.error();
  }
  // Version 3 as it was: without the tables and columns of steps 4 to 8.
  const std::string undo_later =
      "DROP TABLE distributed_weights; DROP TABLE training_live; "
      "DROP INDEX games_by_owner; ALTER TABLE games DROP COLUMN owner; DROP TABLE instances; "
      "DROP TABLE distributed_games; DROP TABLE distributed_workers; DROP TABLE distributed_runs; ";
  ASSERT_TRUE(
      db_.exec(undo_later +
               (db_.sqlite() ? "DROP TABLE value_books; PRAGMA user_version = 3"
                             : "DROP TABLE value_books; UPDATE tabula_schema SET version = 3")));
  auto older = open_database(db_.url(), Access::kRead);
  ASSERT_FALSE(older.ok());
  EXPECT_NE(older.error().find("schema version 3 is older"), std::string::npos) << older.error();
  auto sink = TrainingStore::open(db_.url());
  ASSERT_TRUE(sink.ok()) << sink.error();
  EXPECT_EQ(db_.query(db_.sqlite() ? "PRAGMA user_version" : "SELECT version FROM tabula_schema"),
            std::to_string(kSchemaVersion));
  auto model = (*sink)->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_TRUE((*sink)->save_value_book(model->id, 0, "book", 1).ok());
  EXPECT_EQ(**(*sink)->models()->load_value_book(model->id, 0), "book");
}

TEST_P(ModelsTest, ANewerSchemaIsRefusedAndAnOlderOneIsNotReadUntilUpgraded) {
  {
    auto made = open_database(db_.url(), Access::kWrite);
    ASSERT_TRUE(made.ok()) << made.error();
  }
  const std::string newer = std::to_string(kSchemaVersion + 1);
  ASSERT_TRUE(db_.exec(db_.sqlite() ? "PRAGMA user_version = " + newer
                                    : "UPDATE tabula_schema SET version = " + newer));
  for (Access access : {Access::kRead, Access::kWrite}) {
    auto refused = open_database(db_.url(), access);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(
        refused.error().find("schema version " + newer + " is newer than this tabula supports (" +
                             std::to_string(kSchemaVersion) + ")"),
        std::string::npos)
        << refused.error();
  }
  ASSERT_TRUE(
      db_.exec(db_.sqlite() ? "PRAGMA user_version = 2" : "UPDATE tabula_schema SET version = 2"));
  auto older = open_database(db_.url(), Access::kRead);
  ASSERT_FALSE(older.ok());
  EXPECT_NE(older.error().find("tabula db upgrade"), std::string::npos) << older.error();
}

}  // namespace
}  // namespace tabula::store
