#include "store/backend.h"

namespace tabula::store {

std::string_view backend_name(Backend backend) {
  return backend == Backend::kPostgres ? "postgresql" : "sqlite";
}

Error fault_error(Fault fault, std::string message) {
  return make_error(std::move(message), static_cast<int>(fault));
}

Result<std::unique_ptr<Transaction>> Transaction::begin(Connection& connection) {
  auto begun = connection.begin();
  if (!begun) return begun.failure();
  return std::unique_ptr<Transaction>(new Transaction(connection));
}

Transaction::~Transaction() {
  if (!done_) connection_.rollback();
}

Result<Unit> Transaction::commit() {
  auto committed = connection_.commit();
  // A commit that failed has ended the transaction on PostgreSQL and may have
  // on SQLite (a full disk): the rollback in the destructor is harmless.
  if (committed) done_ = true;
  return committed;
}

std::string statement_excerpt(std::string_view sql) {
  std::string text;
  const std::string_view start = sql.substr(0, 60);
  text.reserve(start.size() + 2);
  text += '\'';
  text.append(start);
  text += '\'';
  return text;
}

Result<Statement*> Connection::cached(const char* sql) {
  for (auto& [key, statement] : cache_) {
    if (key == sql) {
      statement->reset();
      return statement.get();
    }
  }
  auto prepared = prepare(sql);
  if (!prepared) return prepared.failure();
  cache_.emplace_back(sql, std::move(prepared).value());
  return cache_.back().second.get();
}

Result<std::vector<Notification>> Connection::wait_notifications(int /*timeout_ms*/) {
  return make_error(where() + ": " + std::string(backend_name(backend())) +
                    " has no notifications (LISTEN/NOTIFY is PostgreSQL's)");
}

Result<std::int64_t> query_int(Connection& connection, std::string_view sql) {
  auto statement = connection.prepare(sql);
  if (!statement) return statement.failure();
  auto row = (*statement)->step();
  if (!row) return row.failure();
  return *row ? (*statement)->column_int(0) : 0;
}

}  // namespace tabula::store
