// PostgreSQL through libpq (Debian's libpq-dev) rather than libpqxx: Debian 12
// has libpqxx 6.4, whose C++17 API predates the pipeline mode libpq 14 added;
// the backend needs exactly libpq's primitives (single-row mode for reading a
// million-row table without holding it, pipeline mode for a batch of writes
// in one round trip, COPY for bulk loads), so a thin RAII layer over libpq is
// less code than adapting libpqxx's, and one dependency fewer.
//
// How statements run:
//  - Parameters are written `?` in the shared SQL and numbered $1.. here;
//    numbers are sent as text, bytea as binary. Rows come back as text in
//    single-row mode, one PGresult per row, so no query holds all its rows.
//  - A statement is sent with its text (one round trip) the first time and
//    prepared on the server when it runs again (the repositories' cached
//    statements run thousands of times).
//  - Inside a transaction, run() is pipelined: queued without waiting for its
//    answer, and the answers are read at the next read, bulk write or commit,
//    where the first failure fails the transaction. A batch of the server's
//    writes thus costs one round trip, not one per row.
//  - Bulk writes stream binary COPY; an upsert goes through a temporary
//    staging table merged with one INSERT ... ON CONFLICT.
#include "store/postgres.h"

#include <libpq-fe.h>
#include <poll.h>

#include <cerrno>

#include <charconv>
#include <cstring>
#include <set>

namespace tabula::store {
namespace {

// Result column types (pg_type.oid) that read as numbers or bytes.
constexpr Oid kBoolOid = 16, kByteaOid = 17, kInt8Oid = 20, kInt2Oid = 21, kInt4Oid = 23,
              kOidOid = 26, kFloat4Oid = 700, kFloat8Oid = 701, kNumericOid = 1700;

// Pipelined statements between two reads of their answers: bounded so that
// neither side fills its socket buffer waiting for the other.
constexpr int kMaxPipelined = 512;

// pg_advisory_xact_lock's key for schema changes: "TABLSCHM".
constexpr std::int64_t kSchemaLockKey = 0x5441424C5343484D;

// The shared SQL's `?` as $1, $2, ...; quoted text and identifiers are left alone.
std::string number_parameters(std::string_view sql, int* count) {
  std::string out;
  out.reserve(sql.size() + 16);
  char quote = 0;
  *count = 0;
  for (char c : sql) {
    if (quote) {
      if (c == quote) quote = 0;
      out += c;
    } else if (c == '\'' || c == '"') {
      quote = c;
      out += c;
    } else if (c == '?') {
      out += '$' + std::to_string(++*count);
    } else {
      out += c;
    }
  }
  return out;
}

std::string one_line(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

std::string hex_decode(std::string_view text) {
  // bytea's text form: \x followed by two hex digits a byte.
  std::string bytes;
  if (text.size() < 2 || text[0] != '\\' || text[1] != 'x') return std::string(text);
  bytes.reserve((text.size() - 2) / 2);
  const auto digit = [](char c) { return c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10; };
  for (std::size_t i = 2; i + 1 < text.size(); i += 2) {
    bytes += static_cast<char>(digit(text[i]) << 4 | digit(text[i + 1]));
  }
  return bytes;
}

void put_u16(std::string& out, std::uint16_t v) {
  out += static_cast<char>(v >> 8);
  out += static_cast<char>(v & 0xFF);
}
void put_u32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xFF);
}
void put_u64(std::string& out, std::uint64_t v) {
  for (int shift = 56; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xFF);
}

class PgConnection;

class PgStatement final : public Statement {
 public:
  PgStatement(PgConnection& connection, std::string sql, int parameters)
      : connection_(connection),
        sql_(std::move(sql)),
        values_(static_cast<std::size_t>(parameters)),
        set_(static_cast<std::size_t>(parameters), false),
        binary_(static_cast<std::size_t>(parameters), false) {}
  ~PgStatement() override;

  void bind(int index, std::int64_t value) override {
    char text[24];
    const auto end = std::to_chars(text, text + sizeof text, value).ptr;
    set(index, std::string(text, end), false);
  }
  void bind(int index, double value) override {
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, value).ptr;  // shortest exact form
    set(index, std::string(text, end), false);
  }
  void bind_text(int index, std::string_view text) override {
    set(index, std::string(text), false);
  }
  void bind_blob(int index, std::string_view bytes) override {
    set(index, std::string(bytes), true);
  }
  void bind_null(int index) override {
    if (index < 1 || index > static_cast<int>(values_.size())) return;
    set_[index - 1] = false;
  }

  Result<bool> step() override;
  Result<Unit> run() override;
  void reset() override;

  ColumnType column_type(int column) const override {
    if (!row_ || PQgetisnull(row_, 0, column)) return ColumnType::kNull;
    switch (PQftype(row_, column)) {
      case kBoolOid:
      case kInt2Oid:
      case kInt4Oid:
      case kInt8Oid:
      case kOidOid:
        return ColumnType::kInt;
      case kFloat4Oid:
      case kFloat8Oid:
      case kNumericOid:
        return ColumnType::kReal;
      case kByteaOid:
        return ColumnType::kBlob;
      default:
        return ColumnType::kText;
    }
  }
  std::int64_t column_int(int column) const override {
    const std::string_view text = raw(column);
    if (text == "t") return 1;
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size()) {
      return static_cast<std::int64_t>(column_double(column));  // a numeric
    }
    return value;
  }
  double column_double(int column) const override {
    const std::string_view text = raw(column);
    double value = 0;
    std::from_chars(text.data(), text.data() + text.size(), value);
    return value;
  }
  std::string_view column_text(int column) const override { return raw(column); }
  std::string_view column_blob(int column) const override {
    if (!row_ || PQgetisnull(row_, 0, column)) return {};
    if (PQftype(row_, column) != kByteaOid) return raw(column);
    if (blobs_.size() <= static_cast<std::size_t>(column)) blobs_.resize(column + 1);
    auto& [decoded, done] = blobs_[column];
    if (!done) {
      decoded = hex_decode(raw(column));
      done = true;
    }
    return decoded;
  }

 private:
  void set(int index, std::string value, bool binary) {
    if (index < 1 || index > static_cast<int>(values_.size())) return;
    values_[index - 1] = std::move(value);
    set_[index - 1] = true;
    binary_[index - 1] = binary;
  }
  std::string_view raw(int column) const {
    if (!row_ || PQgetisnull(row_, 0, column)) return {};
    return {PQgetvalue(row_, 0, column), static_cast<std::size_t>(PQgetlength(row_, 0, column))};
  }
  // Sends the statement (text, or prepared once it has run before).
  Result<Unit> send(bool single_row);
  void clear_row() {
    if (row_) PQclear(row_);
    row_ = nullptr;
    for (auto& blob : blobs_) blob.second = false;
  }

  friend class PgConnection;
  PgConnection& connection_;
  std::string sql_;
  std::vector<std::string> values_;
  std::vector<bool> set_, binary_;
  std::string name_;  // the server-side prepared statement, once made
  int runs_ = 0;
  bool active_ = false;  // a query's rows are being read
  PGresult* row_ = nullptr;
  mutable std::vector<std::pair<std::string, bool>> blobs_;  // decoded bytea of the row
};

class PgConnection final : public Connection {
 public:
  PgConnection(PGconn* conn, std::string where, Access access)
      : conn_(conn), where_(std::move(where)), access_(access) {}
  ~PgConnection() override {
    closing_ = true;
    forget_statements();
    PQfinish(conn_);
  }

  Backend backend() const override { return Backend::kPostgres; }
  const std::string& where() const override { return where_; }
  PGconn* handle() const { return conn_; }

  // Sets the session up (after a connect or a reconnect).
  Result<Unit> start_session() {
    PQsetNoticeProcessor(
        conn_, [](void*, const char*) {}, nullptr);
    std::string setup = "SET client_min_messages = warning";
    if (access_ == Access::kRead) setup += "; SET default_transaction_read_only = on";
    return exec(setup);
  }

  // The error of a failed `result` (or of the connection), with its Fault.
  Error error(std::string_view what, const PGresult* result) const {
    const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
    const std::string code = state ? state : "";
    std::string message;
    if (result) {
      if (const char* primary = PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY)) {
        message = primary;
      }
      if (const char* detail = PQresultErrorField(result, PG_DIAG_MESSAGE_DETAIL)) {
        message += std::string(" (") + detail + ")";
      }
    }
    if (message.empty()) message = one_line(PQerrorMessage(conn_));
    Fault fault = Fault::kNone;
    if (PQstatus(conn_) == CONNECTION_BAD || code.rfind("08", 0) == 0 || code == "57P01" ||
        code == "57P02" || code == "57P03") {
      fault = Fault::kConnectionLost;
    } else if (code.rfind("23", 0) == 0) {
      fault = Fault::kConstraint;
    } else if (code == "53100") {
      fault = Fault::kFull;
    } else if (code == "40001" || code == "40P01" || code == "55P03") {
      fault = Fault::kBusy;
    } else if (code == "25006") {
      fault = Fault::kReadOnly;
    }
    return fault_error(fault, where_ + ": " + std::string(what) + ": " + message);
  }
  Error lost(std::string_view what) const { return error(what, nullptr); }

  Result<std::unique_ptr<Statement>> prepare(std::string_view sql) override {
    int parameters = 0;
    std::string numbered = number_parameters(sql, &parameters);
    return std::unique_ptr<Statement>(
        std::make_unique<PgStatement>(*this, std::move(numbered), parameters));
  }

  Result<Unit> exec(std::string_view sql) override {
    if (auto flushed = flush_pipeline(); !flushed) return flushed;
    const std::string text(sql);
    PGresult* result = PQexec(conn_, text.c_str());
    const ExecStatusType status = PQresultStatus(result);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      auto failed = error(statement_excerpt(text), result);
      PQclear(result);
      return failed;
    }
    PQclear(result);
    return Unit{};
  }

  Result<std::unique_ptr<BulkWriter>> bulk(const BulkSpec& spec) override;

  Result<Unit> begin() override {
    // Statements no longer used are deallocated on the way (no round trip).
    std::string sql;
    for (const std::string& name : doomed_) sql += "DEALLOCATE " + name + "; ";
    doomed_.clear();
    if (auto begun = exec(sql + "BEGIN"); !begun) return begun;
    in_transaction_ = true;
    return Unit{};
  }
  Result<Unit> commit() override {
    if (auto flushed = flush_pipeline(); !flushed) {
      rollback();
      return flushed;
    }
    PGresult* result = PQexec(conn_, "COMMIT");
    in_transaction_ = false;
    const bool ok = PQresultStatus(result) == PGRES_COMMAND_OK;
    // COMMIT of a transaction a failed statement aborted answers ROLLBACK.
    const bool rolled_back = ok && std::strcmp(PQcmdStatus(result), "ROLLBACK") == 0;
    Result<Unit> done = Unit{};
    if (!ok) done = error("COMMIT", result);
    if (rolled_back) done = make_error(where_ + ": COMMIT: the transaction was rolled back");
    PQclear(result);
    return done;
  }
  void rollback() override {
    (void)flush_pipeline();
    in_transaction_ = false;
    staged_.clear();  // made in the transaction, they are gone with it
    if (PQstatus(conn_) != CONNECTION_OK) return;
    PQclear(PQexec(conn_, "ROLLBACK"));
  }

  Result<int> schema_version() override {
    auto exists = has_table("tabula_schema");
    if (!exists) return exists.failure();
    if (!*exists) return 0;
    auto version = query_int(*this, "SELECT max(version) FROM tabula_schema");
    if (!version) return version.failure();
    return static_cast<int>(*version);
  }
  Result<Unit> set_schema_version(int version) override {
    return exec(
        "CREATE TABLE IF NOT EXISTS tabula_schema (version BIGINT NOT NULL); "
        "DELETE FROM tabula_schema; INSERT INTO tabula_schema VALUES (" +
        std::to_string(version) + ")");
  }
  Result<bool> has_foreign_tables() override {
    auto tables =
        query_int(*this, "SELECT count(*) FROM pg_tables WHERE schemaname = current_schema()");
    if (!tables) return tables.failure();
    auto ours = has_table("tabula_schema");
    if (!ours) return ours.failure();
    return *tables > 0 && !*ours;
  }
  Result<bool> has_table(std::string_view table) override {
    auto statement = prepare(
        "SELECT count(*) FROM pg_tables WHERE schemaname = current_schema() AND "
        "tablename = ?");
    if (!statement) return statement.failure();
    (*statement)->bind_text(1, table);
    auto row = (*statement)->step();
    if (!row) return row.failure();
    const bool found = *row && (*statement)->column_int(0) > 0;
    (*statement)->reset();
    return found;
  }
  Result<Unit> lock_schema() override {
    return exec("SELECT pg_advisory_xact_lock(" + std::to_string(kSchemaLockKey) + ")");
  }

  Result<std::vector<Notification>> wait_notifications(int timeout_ms) override {
    std::vector<Notification> heard;
    const auto take = [&] {
      while (PGnotify* notify = PQnotifies(conn_)) {
        heard.push_back({notify->relname, notify->extra ? notify->extra : ""});
        PQfreemem(notify);
      }
    };
    take();  // some may have come with the answer to a statement
    if (!heard.empty()) return heard;
    pollfd socket{PQsocket(conn_), POLLIN, 0};
    if (socket.fd < 0) return lost("waiting for notifications");
    const int ready = ::poll(&socket, 1, timeout_ms);
    if (ready < 0 && errno != EINTR) return lost("waiting for notifications");
    if (ready > 0) {
      if (PQconsumeInput(conn_) != 1) return lost("waiting for notifications");
      take();
    }
    return heard;
  }

  Result<Unit> reconnect() override {
    forget_statements();
    staged_.clear();
    doomed_.clear();  // the old session's, gone with it
    queued_.clear();
    pipelined_ = 0;
    in_pipeline_ = false;
    in_transaction_ = false;
    PQreset(conn_);
    if (PQstatus(conn_) != CONNECTION_OK) return lost("reconnecting");
    return start_session();
  }

  // --- for statements and bulk writers ---
  bool in_transaction() const { return in_transaction_; }
  // Reads the answers of every pipelined statement; the first failure.
  Result<Unit> flush_pipeline() {
    if (!in_pipeline_) return Unit{};
    Result<Unit> first = Unit{};
    if (PQpipelineSync(conn_) != 1) first = lost("pipeline");
    std::size_t answer = 0;
    for (bool synced = !first.ok(); !synced;) {
      PGresult* result = PQgetResult(conn_);
      if (!result) {
        if (PQstatus(conn_) == CONNECTION_BAD) {
          if (first) first = lost("pipeline");
          break;
        }
        continue;  // the end of one statement's answers
      }
      switch (PQresultStatus(result)) {
        case PGRES_PIPELINE_SYNC:
          synced = true;
          break;
        case PGRES_COMMAND_OK:
        case PGRES_TUPLES_OK:
        case PGRES_PIPELINE_ABORTED:
          ++answer;
          break;
        default:
          if (first) {
            first = error(answer < queued_.size() ? queued_[answer] : "a queued statement", result);
          }
          ++answer;
      }
      PQclear(result);
    }
    PQexitPipelineMode(conn_);
    in_pipeline_ = false;
    pipelined_ = 0;
    queued_.clear();
    return first;
  }
  Result<Unit> pipeline(PgStatement& statement) {
    if (!in_pipeline_) {
      if (PQenterPipelineMode(conn_) != 1) return lost("pipeline mode");
      in_pipeline_ = true;
    }
    if (auto sent = statement.send(false); !sent) return sent;
    queued(statement_excerpt(statement.sql_));
    if (++pipelined_ >= kMaxPipelined) return flush_pipeline();
    return Unit{};
  }
  // What the next answer in the pipeline is for (its error names it).
  void queued(std::string what) { queued_.push_back(std::move(what)); }
  std::string next_statement_name() { return "t" + std::to_string(++statements_); }
  // A prepared statement no longer used: deallocated at the next begin().
  void doom(std::string name) {
    if (!closing_) doomed_.push_back(std::move(name));
  }
  bool staged(const std::string& table) { return !staged_.insert(table).second; }

 private:
  PGconn* conn_;
  std::string where_;
  Access access_;
  bool in_transaction_ = false;
  bool in_pipeline_ = false;
  bool closing_ = false;
  int pipelined_ = 0;
  std::vector<std::string> queued_;  // what each pipelined answer is for
  std::uint64_t statements_ = 0;
  std::vector<std::string> doomed_;
  std::set<std::string> staged_;  // staging tables made in this session
};

PgStatement::~PgStatement() {
  reset();
  if (!name_.empty()) connection_.doom(std::move(name_));
}

Result<Unit> PgStatement::send(bool single_row) {
  PGconn* conn = connection_.handle();
  std::vector<const char*> values(values_.size());
  std::vector<int> lengths(values_.size()), formats(values_.size());
  for (std::size_t i = 0; i < values_.size(); ++i) {
    values[i] = set_[i] ? values_[i].data() : nullptr;
    lengths[i] = static_cast<int>(values_[i].size());
    formats[i] = binary_[i] ? 1 : 0;
  }
  const int n = static_cast<int>(values_.size());
  // Prepared on the server once it runs a second time; in a pipeline the
  // prepare is queued like the statements (its answer read at the sync).
  if (name_.empty() && runs_ >= 1) {
    const std::string name = connection_.next_statement_name();
    if (PQpipelineStatus(conn) != PQ_PIPELINE_OFF) {
      if (PQsendPrepare(conn, name.c_str(), sql_.c_str(), n, nullptr) != 1) {
        return connection_.lost("preparing " + statement_excerpt(sql_));
      }
      connection_.queued("preparing " + statement_excerpt(sql_));
    } else {
      PGresult* prepared = PQprepare(conn, name.c_str(), sql_.c_str(), n, nullptr);
      const bool ok = PQresultStatus(prepared) == PGRES_COMMAND_OK;
      if (!ok) {
        auto failed = connection_.error("preparing " + statement_excerpt(sql_), prepared);
        PQclear(prepared);
        return failed;
      }
      PQclear(prepared);
    }
    name_ = name;
  }
  ++runs_;
  const int sent = name_.empty() ? PQsendQueryParams(conn, sql_.c_str(), n, nullptr, values.data(),
                                                     lengths.data(), formats.data(), 0)
                                 : PQsendQueryPrepared(conn, name_.c_str(), n, values.data(),
                                                       lengths.data(), formats.data(), 0);
  if (sent != 1) return connection_.lost(statement_excerpt(sql_));
  if (single_row) PQsetSingleRowMode(conn);
  return Unit{};
}

Result<bool> PgStatement::step() {
  PGconn* conn = connection_.handle();
  if (!active_) {
    if (auto flushed = connection_.flush_pipeline(); !flushed) return flushed.failure();
    if (auto sent = send(true); !sent) return sent.failure();
    active_ = true;
  }
  clear_row();
  PGresult* result = PQgetResult(conn);
  if (!result) {
    active_ = false;
    if (PQstatus(conn) == CONNECTION_BAD) return connection_.lost(statement_excerpt(sql_));
    return false;
  }
  switch (PQresultStatus(result)) {
    case PGRES_SINGLE_TUPLE:
      row_ = result;
      return true;
    case PGRES_TUPLES_OK:
    case PGRES_COMMAND_OK:
      PQclear(result);
      while (PGresult* rest = PQgetResult(conn)) PQclear(rest);
      active_ = false;
      return false;
    default: {
      auto failed = connection_.error(statement_excerpt(sql_), result);
      PQclear(result);
      while (PGresult* rest = PQgetResult(conn)) PQclear(rest);
      active_ = false;
      return failed;
    }
  }
}

Result<Unit> PgStatement::run() {
  if (active_) reset();
  if (connection_.in_transaction()) return connection_.pipeline(*this);
  if (auto flushed = connection_.flush_pipeline(); !flushed) return flushed;
  if (auto sent = send(false); !sent) return sent;
  PGconn* conn = connection_.handle();
  Result<Unit> done = Unit{};
  while (PGresult* result = PQgetResult(conn)) {
    const ExecStatusType status = PQresultStatus(result);
    if (done && status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      done = connection_.error(statement_excerpt(sql_), result);
    }
    PQclear(result);
  }
  if (done && PQstatus(conn) == CONNECTION_BAD) done = connection_.lost(statement_excerpt(sql_));
  return done;
}

void PgStatement::reset() {
  clear_row();
  if (active_) {
    // The rest of the rows are read and dropped (every query here that stops
    // early has at most a few left).
    while (PGresult* rest = PQgetResult(connection_.handle())) PQclear(rest);
    active_ = false;
  }
  std::fill(set_.begin(), set_.end(), false);
}

// Rows streamed with COPY ... FROM STDIN (FORMAT binary); an upsert copies
// into a staging table and merges it.
class PgBulkWriter final : public BulkWriter {
 public:
  PgBulkWriter(PgConnection& connection, const BulkSpec& spec, std::string target)
      : connection_(connection), spec_(spec), target_(std::move(target)) {
    buffer_.append("PGCOPY\n\377\r\n\0", 11);
    put_u32(buffer_, 0);  // flags
    put_u32(buffer_, 0);  // header extension
    row_.reserve(256);
  }

  void add(std::int64_t value) override {
    put_u32(row_, 8);
    put_u64(row_, static_cast<std::uint64_t>(value));
    ++fields_;
  }
  void add(double value) override {
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    put_u32(row_, 8);
    put_u64(row_, bits);
    ++fields_;
  }
  void add_text(std::string_view text) override { add_bytes(text); }
  void add_blob(std::string_view bytes) override { add_bytes(bytes); }
  void add_null() override {
    put_u32(row_, 0xFFFFFFFF);
    ++fields_;
  }
  Result<Unit> end_row() override {
    put_u16(buffer_, static_cast<std::uint16_t>(fields_));
    buffer_ += row_;
    row_.clear();
    fields_ = 0;
    ++rows_;
    if (buffer_.size() >= (std::size_t{1} << 18)) return send();
    return Unit{};
  }
  Result<Unit> finish() override;

 private:
  void add_bytes(std::string_view bytes) {
    put_u32(row_, static_cast<std::uint32_t>(bytes.size()));
    row_.append(bytes.data(), bytes.size());
    ++fields_;
  }
  Result<Unit> start();
  Result<Unit> send() {
    if (!started_) {
      if (auto begun = start(); !begun) return begun;
    }
    if (PQputCopyData(connection_.handle(), buffer_.data(), static_cast<int>(buffer_.size())) !=
        1) {
      return connection_.lost("COPY " + target_);
    }
    buffer_.clear();
    return Unit{};
  }
  std::string columns() const {
    std::string list;
    for (const BulkColumn& column : spec_.columns)
      list += (list.empty() ? "" : ", ") + std::string(column.name);
    return list;
  }

  PgConnection& connection_;
  BulkSpec spec_;
  std::string target_;  // the table COPY fills: the table itself or its staging table
  std::string buffer_, row_;
  int fields_ = 0;
  std::int64_t rows_ = 0;
  bool started_ = false;
};

Result<Unit> PgBulkWriter::start() {
  started_ = true;
  PGresult* result =
      PQexec(connection_.handle(),
             ("COPY " + target_ + " (" + columns() + ") FROM STDIN (FORMAT binary)").c_str());
  const bool ok = PQresultStatus(result) == PGRES_COPY_IN;
  Result<Unit> done = Unit{};
  if (!ok) done = connection_.error("COPY " + target_, result);
  PQclear(result);
  return done;
}

Result<Unit> PgBulkWriter::finish() {
  if (rows_ == 0) return Unit{};
  put_u16(buffer_, 0xFFFF);  // the trailer
  if (auto sent = send(); !sent) return sent;
  PGconn* conn = connection_.handle();
  if (PQputCopyEnd(conn, nullptr) != 1) return connection_.lost("COPY " + target_);
  Result<Unit> done = Unit{};
  while (PGresult* result = PQgetResult(conn)) {
    if (done && PQresultStatus(result) != PGRES_COMMAND_OK) {
      done = connection_.error("COPY " + target_, result);
    }
    PQclear(result);
  }
  if (!done || target_ == spec_.table) return done;
  // Merge the staged rows into the table.
  std::string keys, updates;
  for (std::size_t i = 0; i < spec_.columns.size(); ++i) {
    const std::string name = spec_.columns[i].name;
    if (static_cast<int>(i) < spec_.key_columns) {
      keys += (keys.empty() ? "" : ", ") + name;
    } else {
      updates += (updates.empty() ? "" : ", ") + name + " = excluded." + name;
    }
  }
  std::string merge = "INSERT INTO " + spec_.table + " (" + columns() + ") SELECT " + columns() +
                      " FROM " + target_ + " ON CONFLICT ";
  merge += spec_.on_conflict == BulkSpec::OnConflict::kUpdate
               ? "(" + keys + ") DO UPDATE SET " + updates
               : std::string("DO NOTHING");
  merge += "; TRUNCATE " + target_;
  return connection_.exec(merge);
}

Result<std::unique_ptr<BulkWriter>> PgConnection::bulk(const BulkSpec& spec) {
  if (auto flushed = flush_pipeline(); !flushed) return flushed.failure();
  std::string target = spec.table;
  if (spec.on_conflict != BulkSpec::OnConflict::kFail) {
    target = "tabula_staged_" + spec.table;
    if (!staged(target)) {
      // Temporary: this session's own, emptied at each commit.
      auto made = exec("CREATE TEMPORARY TABLE IF NOT EXISTS " + target + " (LIKE " + spec.table +
                       ") ON COMMIT DELETE ROWS");
      if (!made) {
        staged_.erase(target);
        return made.failure();
      }
    }
  }
  return std::unique_ptr<BulkWriter>(std::make_unique<PgBulkWriter>(*this, spec, target));
}

}  // namespace

Result<std::unique_ptr<Connection>> open_postgres(const std::string& conninfo,
                                                  const std::string& where, Access access) {
  // The URL or keyword string as libpq's dbname (expanded), and "tabula" as
  // the session's name in pg_stat_activity unless the URL names another.
  // Before it (so the URL may say otherwise): a bounded connect, and TCP
  // keepalives that find a server gone without a word (a machine lost, a
  // network cut) in about 25 s rather than the system's two hours, so the
  // server's writer reconnects instead of waiting on a dead socket.
  const char* keywords[] = {"connect_timeout",
                            "keepalives_idle",
                            "keepalives_interval",
                            "keepalives_count",
                            "dbname",
                            "fallback_application_name",
                            nullptr};
  const char* values[] = {"10", "10", "5", "3", conninfo.c_str(), "tabula", nullptr};
  PGconn* conn = PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  if (!conn) return fault_error(Fault::kConnectionLost, where + ": cannot connect (out of memory)");
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string why = one_line(PQerrorMessage(conn));
    PQfinish(conn);
    return fault_error(Fault::kConnectionLost, where + ": cannot connect: " + why);
  }
  auto connection = std::make_unique<PgConnection>(conn, where, access);
  if (auto started = connection->start_session(); !started) return started.failure();
  return std::unique_ptr<Connection>(std::move(connection));
}

}  // namespace tabula::store
