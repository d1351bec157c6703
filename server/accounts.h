// Accounts made on the command line rather than over the protocol: bots (the
// entrants of tournaments, `tabula bot add NAME`) and admins (`tabula admin
// token`, the only connections that may create, start or cancel tournaments).
// Each is a row of `players` with its role; like a player's, its token is 256
// random bits shown once and stored only as its SHA-256 (server/tokens.h).
//
// These are plain functions on the database connection: the CLI calls them on
// a file of its own, the server (through GameStore) on its connection, so a
// bot added while the server runs can connect at once.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/result.h"

namespace tabula::sql {
class Database;
}

namespace tabula::server {

enum class Role { kPlayer, kBot, kAdmin };
std::string_view role_name(Role role);

struct Account {
  std::string id;  // players.id: "b…" for bots, "a…" for admins
  std::string name;
  Role role = Role::kPlayer;
  std::int64_t created_at = 0;  // unix seconds
};

// A bot's Glicko-2 rating across tournaments (bot_ratings), if it has one.
struct BotRating {
  double rating = 1500, deviation = 350, volatility = 0.06;
  int tournaments = 0;
};

struct BotListing {
  Account account;
  std::optional<BotRating> rating;
};

// The account and its token, which is shown to the user once and never stored.
struct IssuedToken {
  Account account;
  std::string token;
};

// Why `name` cannot name a bot (1-32 letters, digits, '-', '_', '.'), if it cannot.
std::optional<std::string> check_bot_name(std::string_view name);

// A new bot; an error if the name is bad or a bot already has it.
Result<IssuedToken> add_bot(sql::Database& db, const std::string& name);
// The bot `name` with a new token (made if missing); its old token stops working.
Result<IssuedToken> issue_bot_token(sql::Database& db, const std::string& name);
// Every bot, by name, with its rating.
Result<std::vector<BotListing>> list_bots(sql::Database& db);
// Takes the bot's token away (its games and results stay); false if no bot has the name.
Result<bool> remove_bot(sql::Database& db, const std::string& name);
// A new admin account and its token.
Result<IssuedToken> add_admin(sql::Database& db);

// The bot or admin whose token has this SHA-256 (players made by the server are
// not returned: the server knows those already).
Result<std::optional<Account>> find_account(sql::Database& db, std::string_view token_hash);
// The bot called `name`.
Result<std::optional<Account>> find_bot(sql::Database& db, std::string_view name);

// Bot ratings (Glicko-2, server/tournaments.cc updates them after each tournament).
Result<std::optional<BotRating>> load_bot_rating(sql::Database& db, std::string_view player);
Result<bool> save_bot_rating(sql::Database& db, std::string_view player, const BotRating& rating);

}  // namespace tabula::server
