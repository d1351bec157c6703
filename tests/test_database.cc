#include "tests/test_database.h"

#include <sqlite3.h>

#include <cstdio>

#include "tests/postgres_server.h"
#include "tests/process.h"

namespace tabula::testing {

TestDatabase::TestDatabase(store::Backend backend, const ScratchDir& dir, const std::string& name)
    : backend_(backend) {
  if (backend == store::Backend::kSqlite) {
    file_ = dir.file(name);
    url_ = file_;
    return;
  }
  auto server = PostgresServer::shared();
  if (!server) {
    ADD_FAILURE() << "no PostgreSQL for the test: " << server.error();
    return;
  }
  auto url = (*server)->create_database();
  if (!url) {
    ADD_FAILURE() << url.error();
    return;
  }
  url_ = *url;
}

namespace {

// `create`: a file that does not exist yet is made (exec); a query never makes one.
std::string sqlite_query(const std::string& path, const std::string& sql, bool* ok,
                         bool create = false) {
  sqlite3* db = nullptr;
  std::string first;
  const int flags = SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0);
  *ok = sqlite3_open_v2(path.c_str(), &db, flags, nullptr) == SQLITE_OK;
  if (!*ok && create) ADD_FAILURE() << path << ": cannot open: " << sqlite3_errmsg(db);
  auto keep_first = [](void* out, int columns, char** values, char**) {
    auto& text = *static_cast<std::string*>(out);
    if (text.empty() && columns > 0 && values[0]) text = values[0];
    return 0;
  };
  char* error = nullptr;
  if (*ok && sqlite3_exec(db, sql.c_str(), keep_first, &first, &error) != SQLITE_OK) {
    ADD_FAILURE() << path << ": " << sql << ": " << (error ? error : "");
    *ok = false;
  }
  sqlite3_free(error);
  sqlite3_close(db);
  return first;
}

std::string psql(const std::string& url, const std::string& sql, bool* ok) {
  const auto result = run_process(postgres_bindir() + "/psql", {"-X", "-A", "-t", "-q", "-v",
                                                                "ON_ERROR_STOP=1", url, "-c", sql});
  *ok = result.exit_code == 0;
  if (!*ok) ADD_FAILURE() << url << ": " << sql << ": " << result.err;
  std::string first = result.out.substr(0, result.out.find('\n'));
  const auto bar = first.find('|');
  return bar == std::string::npos ? first : first.substr(0, bar);
}

}  // namespace

std::string TestDatabase::query(const std::string& sql) const {
  bool ok = false;
  return sqlite() ? sqlite_query(file_, sql, &ok) : psql(url_, sql, &ok);
}

bool TestDatabase::exec(const std::string& sql) const {
  bool ok = false;
  if (sqlite()) {
    sqlite_query(file_, sql, &ok, /*create=*/true);
  } else {
    psql(url_, sql, &ok);
  }
  return ok;
}

std::vector<std::string> TestDatabase::rows(const std::string& sql) const {
  std::vector<std::string> out;
  if (!sqlite()) {
    const auto result =
        run_process(postgres_bindir() + "/psql",
                    {"-X", "-A", "-t", "-q", "-v", "ON_ERROR_STOP=1", url_, "-c", sql});
    if (result.exit_code != 0) ADD_FAILURE() << url_ << ": " << sql << ": " << result.err;
    std::size_t at = 0;
    while (at < result.out.size()) {
      const std::size_t end = result.out.find('\n', at);
      out.push_back(result.out.substr(at, end - at));
      if (end == std::string::npos) break;
      at = end + 1;
    }
    return out;
  }
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << file_ << ": cannot open";
    sqlite3_close(db);
    return out;
  }
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << file_ << ": " << sql << ": " << sqlite3_errmsg(db);
  }
  while (statement && sqlite3_step(statement) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(statement); ++c) {
      if (c) row += '|';
      switch (sqlite3_column_type(statement, c)) {
        case SQLITE_NULL:
          row += "null";
          break;
        case SQLITE_INTEGER:
          row += 'i';
          row += std::to_string(sqlite3_column_int64(statement, c));
          break;
        case SQLITE_FLOAT: {
          char text[40];
          std::snprintf(text, sizeof text, "r%.17g", sqlite3_column_double(statement, c));
          row += text;
          break;
        }
        case SQLITE_BLOB: {
          const auto* bytes = static_cast<const unsigned char*>(sqlite3_column_blob(statement, c));
          row += "x";
          for (int i = 0; i < sqlite3_column_bytes(statement, c); ++i) {
            static const char* digits = "0123456789abcdef";
            row += digits[bytes[i] >> 4];
            row += digits[bytes[i] & 15];
          }
          break;
        }
        default:
          row += "t";
          row += reinterpret_cast<const char*>(sqlite3_column_text(statement, c));
      }
    }
    out.push_back(std::move(row));
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return out;
}

std::string TestDatabase::integrity() const {
  if (sqlite()) return query("PRAGMA integrity_check");
  // PostgreSQL keeps no half-written transaction after a crash (its WAL);
  // what a test can check is that the server answers and the tables read.
  const std::string answer = query("SELECT count(*) FROM models");
  return answer.empty() ? "the database does not answer" : "ok";
}

}  // namespace tabula::testing
