#include "store/cluster.h"

#include <limits>

#include "store/database.h"
#include "store/serve_lock.h"

namespace tabula::store {

namespace {

// The first column of every row `s` gives, as text; `s` is reset after.
Result<std::vector<std::string>> texts_of_first_column(Statement& s) {
  return read_rows(s, [](const Statement& row) { return std::string(row.column_text(0)); });
}

}  // namespace

Result<std::int64_t> ClusterRepository::now_ms() {
  return database_now_ms(db_);
}

Result<std::int64_t> ClusterRepository::heartbeat(std::string_view name, std::int64_t started_ms,
                                                  bool director) {
  auto now = now_ms();
  if (!now) return now;
  auto statement = db_.cached(
      "UPDATE instances SET heartbeat_ms = ?, started_ms = ?, director = ? WHERE name = ? "
      "RETURNING number");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, *now);
  s.bind(2, started_ms);
  s.bind(3, director ? 1 : 0);
  s.bind_text(4, name);
  auto row = s.step();
  if (!row) return row.failure();
  const bool found = *row;
  s.reset();
  if (!found) {
    return make_error("instance " + std::string(name) +
                      " has no row in instances: another instance took it for gone");
  }
  return now;
}

Result<int> ClusterRepository::register_instance(std::string_view name, std::int64_t started_ms,
                                                 int numbers) {
  for (int attempt = 0; attempt < numbers; ++attempt) {
    auto now = now_ms();
    if (!now) return now.failure();
    auto mine = db_.cached("SELECT number FROM instances WHERE name = ?");
    if (!mine) return mine.failure();
    (*mine)->bind_text(1, name);
    auto row = (*mine)->step();
    if (!row) return row.failure();
    if (*row) {
      const int number = static_cast<int>((*mine)->column_int(0));
      (*mine)->reset();
      if (auto beat = heartbeat(name, started_ms, false); !beat) return beat.failure();
      return number;
    }
    (*mine)->reset();
    auto taken = db_.cached("SELECT number FROM instances ORDER BY number");
    if (!taken) return taken.failure();
    int free = 0;
    while (true) {
      auto next = (*taken)->step();
      if (!next) return next.failure();
      if (!*next || (*taken)->column_int(0) != free) break;
      ++free;
    }
    (*taken)->reset();
    if (free >= numbers) {
      return make_error("the database already has " + std::to_string(numbers) +
                        " instances of tabula serve, the most one database serves");
    }
    auto insert = db_.cached(
        "INSERT INTO instances(name, heartbeat_ms, started_ms, director, number) "
        "VALUES(?, ?, ?, 0, ?)");
    if (!insert) return insert.failure();
    Statement& s = **insert;
    s.bind_text(1, name);
    s.bind(2, *now);
    s.bind(3, started_ms);
    s.bind(4, free);
    auto ran = s.run();
    if (ran) return free;
    if (fault_of(ran) != Fault::kConstraint) return ran.failure();
    // Another instance took that number (or this name) meanwhile: again.
  }
  return make_error("cannot register instance " + std::string(name));
}

Result<bool> ClusterRepository::try_director_lock() {
  if (db_.backend() != Backend::kPostgres) return true;
  // "TBDR": the director of this database's tournaments.
  auto statement = db_.cached("SELECT pg_try_advisory_lock(1413629010)");
  if (!statement) return statement.failure();
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const bool locked = *row && (*statement)->column_text(0) == "t";
  (*statement)->reset();
  return locked;
}

Result<std::vector<InstanceRow>> ClusterRepository::instances(std::int64_t* now) {
  auto clock = now_ms();
  if (!clock) return clock.failure();
  *now = *clock;
  auto statement =
      db_.cached("SELECT name, heartbeat_ms, started_ms, director FROM instances ORDER BY name");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  return read_rows(s, [](const Statement& r) {
    return InstanceRow{std::string(r.column_text(0)), r.column_int(1), r.column_int(2),
                       r.column_int(3) != 0};
  });
}

Result<std::vector<std::string>> ClusterRepository::take_over(std::string_view from,
                                                              std::string_view to,
                                                              std::int64_t stale_before_ms) {
  auto statement = db_.cached(
      "UPDATE games SET owner = ? WHERE owner = ? AND status = 'ongoing' AND "
      "(? = '' OR EXISTS (SELECT 1 FROM instances WHERE name = ? AND heartbeat_ms < ?)) "
      "RETURNING id");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, to);
  s.bind_text(2, from);
  s.bind_text(3, from);
  s.bind_text(4, from);
  s.bind(5, stale_before_ms);
  auto ids = texts_of_first_column(s);
  if (!ids || from.empty()) return ids;
  auto forgotten = db_.cached("DELETE FROM instances WHERE name = ? AND heartbeat_ms < ?");
  if (!forgotten) return forgotten.failure();
  (*forgotten)->bind_text(1, from);
  (*forgotten)->bind(2, stale_before_ms);
  if (auto ran = (*forgotten)->run(); !ran) return ran.failure();
  return ids;
}

Result<bool> ClusterRepository::instance_has_gone(std::string_view name) {
  if (db_.backend() != Backend::kPostgres) return false;
  auto statement = db_.cached("SELECT pg_try_advisory_lock(?, hashtext(?))");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, static_cast<std::int64_t>(kServeLockKey));
  s.bind_text(2, name);
  auto row = s.step();
  if (!row) return row.failure();
  const bool free = *row && s.column_text(0) == "t";
  s.reset();
  return free;
}

Result<Unit> ClusterRepository::release_instance(std::string_view name) {
  auto statement = db_.cached("SELECT pg_advisory_unlock(?, hashtext(?))");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, static_cast<std::int64_t>(kServeLockKey));
  s.bind_text(2, name);
  auto row = s.step();
  s.reset();
  if (!row) return row.failure();
  return Unit{};
}

Result<std::vector<std::string>> ClusterRepository::owned_games(std::string_view owner) {
  auto statement =
      db_.cached("SELECT id FROM games WHERE owner = ? AND status = 'ongoing' ORDER BY id");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, owner);
  return texts_of_first_column(s);
}

Result<Unit> ClusterRepository::forget(std::string_view name) {
  auto statement = db_.cached("DELETE FROM instances WHERE name = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, name);
  return (*statement)->run();
}

Result<Unit> ClusterRepository::notify(std::string_view channel, std::string_view payload) {
  if (db_.backend() != Backend::kPostgres) return Unit{};
  auto statement = db_.cached("SELECT pg_notify(?, ?)");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, channel);
  s.bind_text(2, payload);
  auto row = s.step();
  s.reset();
  if (!row) return row.failure();
  return Unit{};
}

}  // namespace tabula::store
