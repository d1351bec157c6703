// A database for one test on either backend, for the tests that run on both
// (a GoogleTest parameter of store::Backend): a SQLite file in the test's
// scratch folder, or a new database on the PostgreSQL server the run shares
// (tests/postgres_server.h). Checks read it with the backend's own client
// (SQLite's C API, psql), not through the store under test.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "store/backend.h"
#include "tests/scratch_dir.h"

namespace tabula::testing {

class TestDatabase {
 public:
  // A fresh, empty database; a failed test (GTEST_FAIL) names why not.
  TestDatabase(store::Backend backend, const ScratchDir& dir,
               const std::string& name = "tabula.db");
  // A PostgreSQL database made elsewhere (a private server's).
  explicit TestDatabase(std::string postgres_url)
      : backend_(store::Backend::kPostgres), url_(std::move(postgres_url)) {}

  store::Backend backend() const { return backend_; }
  bool sqlite() const { return backend_ == store::Backend::kSqlite; }
  // What --db takes.
  const std::string& url() const { return url_; }
  // The SQLite file ("" on PostgreSQL).
  const std::string& file() const { return file_; }

  // The first column of the first row of `sql` as text ("" when none).
  std::string query(const std::string& sql) const;
  // Every row of `sql`, its columns as text separated by '|' (SQLite: each
  // value tagged with its type, blobs in hex, reals with 17 digits; psql's
  // text otherwise), in the order the query gives.
  std::vector<std::string> rows(const std::string& sql) const;
  // Runs `sql`; false (and a test failure) when it fails.
  bool exec(const std::string& sql) const;
  // The backend's integrity check: "ok" when it finds nothing wrong.
  std::string integrity() const;

 private:
  store::Backend backend_;
  std::string url_, file_;
};

inline const std::vector<store::Backend>& both_backends() {
  static const std::vector<store::Backend> backends = {store::Backend::kSqlite,
                                                       store::Backend::kPostgres};
  return backends;
}

// "Sqlite", "Postgres": parameterised tests' names end in these.
inline std::string backend_test_name(const ::testing::TestParamInfo<store::Backend>& info) {
  return info.param == store::Backend::kSqlite ? "Sqlite" : "Postgres";
}

}  // namespace tabula::testing
