#include "server/accounts.h"

#include <chrono>

#include "engine/store.h"
#include "server/tokens.h"
#include "server/unix_time.h"

namespace tabula::server {
namespace {

Role role_of(std::string_view text) {
  return text == "bot" ? Role::kBot : text == "admin" ? Role::kAdmin : Role::kPlayer;
}

Account account_of(const sql::Statement& row) {
  return {std::string(row.column_text(0)), std::string(row.column_text(1)),
          role_of(row.column_text(2)), row.column_int(3)};
}

// The single account a query for id, name, role, created_at finds, if any.
Result<std::optional<Account>> find_one(sql::Database& db, const char* query,
                                        std::string_view key) {
  auto statement = sql::Statement::prepare(db, query);
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, key);
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  if (!*row) return std::optional<Account>{};
  return std::optional<Account>(account_of(**statement));
}

Result<IssuedToken> insert_account(sql::Database& db, const std::string& id,
                                   const std::string& name, Role role) {
  IssuedToken issued{{id, name, role, unix_seconds()}, new_token()};
  auto statement = sql::Statement::prepare(
      db, "INSERT INTO players(id, name, token_hash, created_at, role) VALUES(?,?,?,?,?)");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, id);
  (*statement)->bind_text(2, name);
  (*statement)->bind_text(3, sha256_hex(issued.token));
  (*statement)->bind(4, issued.account.created_at);
  (*statement)->bind_text(5, role_name(role));
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  return issued;
}

}  // namespace

std::string_view role_name(Role role) {
  switch (role) {
    case Role::kBot:
      return "bot";
    case Role::kAdmin:
      return "admin";
    case Role::kPlayer:
      break;
  }
  return "player";
}

std::optional<std::string> check_bot_name(std::string_view name) {
  if (name.empty() || name.size() > 32) {
    return "a bot name has 1 to 32 characters (got " + std::to_string(name.size()) + ")";
  }
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) return "bad bot name '" + std::string(name) + "': use letters, digits, '-', '_', '.'";
  }
  return std::nullopt;
}

Result<IssuedToken> add_bot(sql::Database& db, const std::string& name) {
  if (auto bad = check_bot_name(name)) return make_error(*bad);
  auto existing = find_bot(db, name);
  if (!existing) return make_error(existing.error());
  if (*existing) return make_error("a bot called '" + name + "' exists already in " + db.path());
  return insert_account(db, random_id('b'), name, Role::kBot);
}

Result<IssuedToken> issue_bot_token(sql::Database& db, const std::string& name) {
  auto existing = find_bot(db, name);
  if (!existing) return make_error(existing.error());
  if (!*existing) return add_bot(db, name);
  IssuedToken issued{**existing, new_token()};
  auto statement = sql::Statement::prepare(db, "UPDATE players SET token_hash = ? WHERE id = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, sha256_hex(issued.token));
  (*statement)->bind_text(2, issued.account.id);
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  return issued;
}

Result<std::vector<BotListing>> list_bots(sql::Database& db) {
  auto statement = sql::Statement::prepare(
      db,
      "SELECT p.id, p.name, p.role, p.created_at, r.rating, r.deviation, r.volatility, "
      "r.tournaments FROM players p LEFT JOIN bot_ratings r ON r.player = p.id "
      "WHERE p.role = 'bot' ORDER BY p.name");
  if (!statement) return make_error(statement.error());
  std::vector<BotListing> bots;
  while (true) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    BotListing bot{account_of(**statement), std::nullopt};
    if ((*statement)->column_int(7) > 0) {  // NULL (no rating yet) reads as 0
      bot.rating =
          BotRating{(*statement)->column_double(4), (*statement)->column_double(5),
                    (*statement)->column_double(6), static_cast<int>((*statement)->column_int(7))};
    }
    bots.push_back(std::move(bot));
  }
  return bots;
}

Result<bool> remove_bot(sql::Database& db, const std::string& name) {
  auto existing = find_bot(db, name);
  if (!existing) return make_error(existing.error());
  if (!*existing) return false;
  // The row stays (games name its id); its token is replaced by text no
  // SHA-256 digest equals, and the name is free for a new bot.
  auto statement = sql::Statement::prepare(
      db, "UPDATE players SET role = 'removed', token_hash = 'removed:' || id WHERE id = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, (*existing)->id);
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  return true;
}

Result<IssuedToken> add_admin(sql::Database& db) {
  return insert_account(db, random_id('a'), "admin", Role::kAdmin);
}

Result<std::optional<Account>> find_account(sql::Database& db, std::string_view token_hash) {
  return find_one(db,
                  "SELECT id, name, role, created_at FROM players WHERE token_hash = ? AND role "
                  "IN ('bot', 'admin')",
                  token_hash);
}

Result<std::optional<Account>> find_bot(sql::Database& db, std::string_view name) {
  return find_one(
      db, "SELECT id, name, role, created_at FROM players WHERE name = ? AND role = 'bot'", name);
}

Result<std::optional<BotRating>> load_bot_rating(sql::Database& db, std::string_view player) {
  auto statement = sql::Statement::prepare(
      db, "SELECT rating, deviation, volatility, tournaments FROM bot_ratings WHERE player = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, player);
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  if (!*row) return std::optional<BotRating>{};
  return std::optional<BotRating>(
      BotRating{(*statement)->column_double(0), (*statement)->column_double(1),
                (*statement)->column_double(2), static_cast<int>((*statement)->column_int(3))});
}

Result<bool> save_bot_rating(sql::Database& db, std::string_view player, const BotRating& rating) {
  auto statement = sql::Statement::prepare(
      db,
      "INSERT OR REPLACE INTO bot_ratings(player, rating, deviation, volatility, tournaments, "
      "updated_at) VALUES(?,?,?,?,?,?)");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, player);
  (*statement)->bind(2, rating.rating);
  (*statement)->bind(3, rating.deviation);
  (*statement)->bind(4, rating.volatility);
  (*statement)->bind(5, static_cast<std::int64_t>(rating.tournaments));
  (*statement)->bind(6, unix_seconds());
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  return true;
}

}  // namespace tabula::server
