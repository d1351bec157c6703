#include "store/accounts.h"

#include "engine/unix_time.h"

namespace tabula::store {
namespace {

constexpr const char* kAccountColumns = "id, name, token_hash, role, created_at";

Account account_of(const Statement& row) {
  return {std::string(row.column_text(0)), std::string(row.column_text(1)),
          std::string(row.column_text(2)), parse_role(row.column_text(3)).value_or(Role::kPlayer),
          row.column_int(4)};
}

Result<std::optional<Account>> find_one(Statement& statement) {
  auto row = statement.step();
  if (!row) return row.failure();
  std::optional<Account> account;
  if (*row) account = account_of(statement);
  statement.reset();
  return account;
}

// Runs `sql`, an INSERT of (id, name, token_hash, created_at, role).
Result<Unit> write_account(Connection& db, const char* sql, const Account& account) {
  auto statement = db.cached(sql);
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, account.id);
  s.bind_text(2, account.name);
  s.bind_text(3, account.token_hash);
  s.bind(4, account.created_at > 0 ? account.created_at : unix_seconds());
  s.bind_text(5, name_of(account.role));
  return s.run();
}

}  // namespace

Result<Unit> AccountRepository::insert(const Account& account) {
  return write_account(
      db_, "INSERT INTO players(id, name, token_hash, created_at, role) VALUES(?,?,?,?,?)",
      account);
}

Result<Unit> AccountRepository::save_player(const Account& account) {
  return write_account(
      db_,
      "INSERT INTO players(id, name, token_hash, created_at, role) VALUES(?,?,?,?,?) "
      "ON CONFLICT (id) DO UPDATE SET name = excluded.name, token_hash = excluded.token_hash",
      account);
}

Result<Unit> AccountRepository::set_token_hash(std::string_view id, std::string_view token_hash) {
  auto statement = db_.cached("UPDATE players SET token_hash = ? WHERE id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, token_hash);
  (*statement)->bind_text(2, id);
  return (*statement)->run();
}

Result<bool> AccountRepository::remove_bot(std::string_view name) {
  auto existing = find_bot(name);
  if (!existing) return existing.failure();
  if (!*existing) return false;
  // The row stays (games name its id); its token is replaced by text no
  // SHA-256 digest equals, and the name is free for a new bot.
  auto statement =
      db_.cached("UPDATE players SET role = 'removed', token_hash = 'removed:' || id WHERE id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, (*existing)->id);
  if (auto ran = (*statement)->run(); !ran) return ran.failure();
  return true;
}

Result<std::vector<Account>> AccountRepository::load_all() {
  auto statement = db_.prepare(std::string("SELECT ") + kAccountColumns + " FROM players");
  if (!statement) return statement.failure();
  return read_rows(**statement, account_of);
}

Result<std::optional<Account>> AccountRepository::find_by_token(std::string_view token_hash) {
  auto statement = db_.cached(
      "SELECT id, name, token_hash, role, created_at FROM players WHERE token_hash = ? AND role "
      "IN ('player', 'bot', 'admin')");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, token_hash);
  return find_one(**statement);
}

Result<std::optional<Account>> AccountRepository::find_bot(std::string_view name) {
  auto statement = db_.cached(
      "SELECT id, name, token_hash, role, created_at FROM players WHERE name = ? AND role = 'bot'");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, name);
  return find_one(**statement);
}

Result<std::vector<BotListing>> AccountRepository::list_bots() {
  auto statement = db_.prepare(
      "SELECT p.id, p.name, p.token_hash, p.role, p.created_at, r.rating, r.deviation, "
      "r.volatility, r.tournaments FROM players p LEFT JOIN bot_ratings r ON r.player = p.id "
      "WHERE p.role = 'bot' ORDER BY p.name");
  if (!statement) return statement.failure();
  return read_rows(**statement, [](const Statement& r) {
    BotListing bot{account_of(r), std::nullopt};
    if (r.column_int(8) > 0) {  // NULL (no rating yet) reads as 0
      bot.rating = BotRating{r.column_double(5), r.column_double(6), r.column_double(7),
                             static_cast<int>(r.column_int(8))};
    }
    return bot;
  });
}

Result<std::optional<BotRating>> AccountRepository::load_rating(std::string_view player) {
  auto statement = db_.cached(
      "SELECT rating, deviation, volatility, tournaments FROM bot_ratings WHERE player = ?");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, player);
  auto row = s.step();
  if (!row) return row.failure();
  std::optional<BotRating> rating;
  if (*row) {
    rating = BotRating{s.column_double(0), s.column_double(1), s.column_double(2),
                       static_cast<int>(s.column_int(3))};
  }
  s.reset();
  return rating;
}

Result<Unit> AccountRepository::save_rating(std::string_view player, const BotRating& rating) {
  auto statement = db_.cached(
      "INSERT INTO bot_ratings(player, rating, deviation, volatility, tournaments, updated_at) "
      "VALUES(?,?,?,?,?,?) ON CONFLICT (player) DO UPDATE SET rating = excluded.rating, "
      "deviation = excluded.deviation, volatility = excluded.volatility, "
      "tournaments = excluded.tournaments, updated_at = excluded.updated_at");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, player);
  s.bind(2, rating.rating);
  s.bind(3, rating.deviation);
  s.bind(4, rating.volatility);
  s.bind(5, rating.tournaments);
  s.bind(6, unix_seconds());
  return s.run();
}

}  // namespace tabula::store
