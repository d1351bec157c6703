// A value model's opening books (value_books, schema version 4) as a user
// meets them, through the real `tabula` binary on both backends: `tabula book
// build` stores the book of the checkpoint it searched with, the shipped
// default model is installed with the shipped book (the ground truth: the
// committed file, data/checkers-ntuple.book, and its manifest), and a SQLite
// file written by a tabula from before the store layer, which stamped its
// value_books table "version 3" (not this list's 3), is upgraded in place by
// `tabula db upgrade` with its book and its times kept.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/opening_book.h"
#include "store/migrations.h"
#include "store/models.h"
#include "tests/pre_store_schema.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::store {
namespace {

using tabula::testing::run_process;
using tabula::testing::tabula_binary;
using tabula::testing::TestDatabase;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class BooksTest : public ::testing::TestWithParam<Backend> {
 protected:
  tabula::testing::ScratchDir dir_{"tabula_books_"};
  TestDatabase db_{GetParam(), dir_, "books.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, BooksTest, ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

TEST_P(BooksTest, BookBuildStoresTheBookOfTheCheckpointItSearchedWith) {
  const auto trained =
      run_process(tabula_binary(),
                  {"train", "--game", "checkers", "--learner", "ntuple", "--model", "v", "--db",
                   db_.url(), "--episodes", "20", "--checkpoint-every", "10", "--eval-pairs", "0"});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const std::string out = dir_.file("v.book");
  const auto built =
      run_process(tabula_binary(),
                  {"book", "build", "--game", "checkers", "--model", "v@10", "--db", db_.url(),
                   "--openings", TABULA_SOURCE_DIR "/data/three-move-openings.txt", "--searches",
                   "3", "--depth", "1", "--threads", "1", "--out", out, "--json"});
  ASSERT_EQ(built.exit_code, 0) << built.err;
  const auto report = nlohmann::json::parse(built.out);
  EXPECT_EQ(report["games"], 10);
  const std::string bytes = read_bytes(out);
  auto book = OpeningBook::deserialize(bytes);
  ASSERT_TRUE(book.ok()) << book.error();
  EXPECT_EQ(report["positions"], book->size());
  EXPECT_GT(book->size(), 0u);
  // One row, for the checkpoint named, holding the bytes written to --out.
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_books"), "1");
  EXPECT_EQ(db_.query("SELECT games FROM value_books"), "10");
  EXPECT_EQ(db_.query("SELECT positions FROM value_books"), std::to_string(book->size()));
  EXPECT_EQ(db_.query("SELECT length(book) FROM value_books"), std::to_string(bytes.size()));
  auto models = ModelLibrary::open(db_.url());
  ASSERT_TRUE(models.ok()) << models.error();
  auto model = require_model(**models, "v");
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_EQ(*(*models)->load_value_book(model->id, 10), bytes);
  EXPECT_FALSE((*models)->load_value_book(model->id, 20)->has_value());
  // The checkpoint plays with its book.
  const auto match =
      run_process(tabula_binary(), {"match", "--game", "checkers", "--a", "v@10", "--b", "random",
                                    "--depth", "1", "--pairs", "1", "--db", db_.url(), "--json"});
  EXPECT_EQ(match.exit_code, 0) << match.err;
}

TEST_P(BooksTest, TheShippedModelIsInstalledWithTheShippedBook) {
  std::ifstream manifest_file(TABULA_SOURCE_DIR "/data/checkers-ntuple.json");
  const auto manifest = nlohmann::json::parse(manifest_file);
  ASSERT_TRUE(manifest.contains("book_file"));
  const std::string shipped =
      read_bytes(TABULA_SOURCE_DIR "/data/" + manifest["book_file"].get<std::string>());
  auto book = OpeningBook::deserialize(shipped);
  ASSERT_TRUE(book.ok()) << book.error();
  const std::int64_t newest = manifest["checkpoints"].back()["games"].get<std::int64_t>();
  const auto match = run_process(tabula_binary(),
                                 {"match", "--game", "checkers", "--a", "checkers", "--b", "random",
                                  "--depth", "1", "--pairs", "1", "--db", db_.url(), "--json"});
  ASSERT_EQ(match.exit_code, 0) << match.err;
  EXPECT_NE(match.err.find("Installed"), std::string::npos) << match.err;
  auto models = ModelLibrary::open(db_.url());
  ASSERT_TRUE(models.ok()) << models.error();
  auto model = require_model(**models, "checkers");
  ASSERT_TRUE(model.ok()) << model.error();
  auto stored = (*models)->load_value_book(model->id, newest);
  ASSERT_TRUE(stored.ok()) << stored.error();
  ASSERT_TRUE(stored->has_value());
  EXPECT_EQ(**stored, shipped);
  EXPECT_EQ(db_.query("SELECT positions FROM value_books"), std::to_string(book->size()));
  // Nothing is installed twice.
  const auto again = run_process(tabula_binary(),
                                 {"match", "--game", "checkers", "--a", "checkers", "--b", "random",
                                  "--depth", "1", "--pairs", "1", "--db", db_.url(), "--json"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.err.find("Installed"), std::string::npos) << again.err;
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_books"), "1");
}

// A file as the strength work's tabula wrote it (its data/schema.sql, stamped
// 3): the learner's tables with ISO 8601 times and value_books.
TEST(BooksSqliteTest, AFileStampedVersion3WithValueBooksIsUpgradedWithItsBook) {
  tabula::testing::ScratchDir dir("tabula_books_");
  const TestDatabase db(Backend::kSqlite, dir, "strength.db");
  ASSERT_TRUE(db.exec(tabula::testing::kPreStoreLearnerTables));
  ASSERT_TRUE(db.exec(R"sql(
    CREATE TABLE IF NOT EXISTS value_books (
      model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
      games INTEGER NOT NULL, positions INTEGER NOT NULL, book BLOB NOT NULL,
      created_at TEXT NOT NULL, PRIMARY KEY (model_id, games)) WITHOUT ROWID;
    INSERT INTO models VALUES (1, 'v', 'checkers', '{}', '{"learner":"ntuple"}', 10, 0, 3,
      '2026-12-01T10:00:00Z', '2026-12-02T10:00:00Z');
    INSERT INTO value_checkpoints VALUES (1, 10, 1.5, x'54424e54', '{}', '2026-12-02T10:00:00Z');
    INSERT INTO value_books VALUES (1, 10, 2, x'00ff00', '2026-12-02T10:00:00Z');
    PRAGMA user_version = 3;
  )sql"));
  // Read, it is older than this tabula: upgrade it first.
  const auto listed = run_process(tabula_binary(), {"models", "--db", db.url()});
  EXPECT_EQ(listed.exit_code, 1);
  EXPECT_NE(listed.err.find("tabula db upgrade"), std::string::npos) << listed.err;
  const auto upgraded = run_process(tabula_binary(), {"db", "upgrade", db.url()});
  ASSERT_EQ(upgraded.exit_code, 0) << upgraded.err;
  EXPECT_NE(upgraded.out.find("schema version " + std::to_string(kSchemaVersion) + " (was 3)"),
            std::string::npos)
      << upgraded.out;
  EXPECT_EQ(db.query("PRAGMA user_version"), std::to_string(kSchemaVersion));
  // The book and the times, now unix seconds (2026-12-02T10:00:00Z).
  EXPECT_EQ(db.rows("SELECT model_id, games, positions, book, created_at FROM value_books"),
            std::vector<std::string>{"i1|i10|i2|x00ff00|i1796205600"});
  EXPECT_EQ(db.query("SELECT updated_at FROM models"), "1796205600");
  EXPECT_EQ(db.query("SELECT created_at FROM value_checkpoints"), "1796205600");
  EXPECT_EQ(db.query("SELECT name FROM sqlite_master WHERE name LIKE 'value_books_%'"), "");
  EXPECT_EQ(db.query("PRAGMA foreign_key_check"), "");
  const auto checked = run_process(tabula_binary(), {"db", "check", db.url()});
  EXPECT_EQ(checked.exit_code, 0) << checked.out << checked.err;
  auto models = ModelLibrary::open(db.url());
  ASSERT_TRUE(models.ok()) << models.error();
  EXPECT_EQ(*(*models)->load_value_book(1, 10), std::string("\0\xff\0", 3));
  // Upgraded once: again is nothing to do.
  const auto again = run_process(tabula_binary(), {"db", "upgrade", db.url()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("(already)"), std::string::npos) << again.out;
}

}  // namespace
}  // namespace tabula::store
