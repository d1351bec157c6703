// Accounts made on the command line rather than over the protocol: bots (the
// entrants of tournaments, `tabula bot add NAME`) and admins (`tabula admin
// token`, the only connections that may create, start or cancel tournaments).
// Each is a row of `players` with its role (store/accounts.h keeps them);
// like a player's, its token is 256 random bits shown once and stored only as
// its SHA-256 (server/tokens.h).
//
// These work on an AccountRepository: the CLI's own connection, so a bot
// added while the server runs can connect at once (the server looks an
// unknown token up in the database at hello).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "engine/result.h"
#include "store/accounts.h"
#include "store/records.h"

namespace tabula::server {

using store::Account;
using store::BotListing;
using store::BotRating;
using store::Role;

// The account and its token, which is shown to the user once and never stored.
struct IssuedToken {
  Account account;
  std::string token;
};

// Why `name` cannot name a bot (1-32 letters, digits, '-', '_', '.'), if it cannot.
std::optional<std::string> check_bot_name(std::string_view name);

// A new bot; an error if the name is bad or a bot already has it.
Result<IssuedToken> add_bot(store::AccountRepository& accounts, const std::string& name);
// The bot `name` with a new token (made if missing); its old token stops working.
Result<IssuedToken> issue_bot_token(store::AccountRepository& accounts, const std::string& name);
// A new admin account and its token.
Result<IssuedToken> add_admin(store::AccountRepository& accounts);

}  // namespace tabula::server
