// players and bot_ratings: the accounts the server makes (people, at hello)
// and the command line makes (bots, admins; server/accounts.h issues their
// tokens), and the bots' ratings across tournaments.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "store/backend.h"
#include "store/records.h"

namespace tabula::store {

class AccountRepository {
 public:
  explicit AccountRepository(Connection& connection) : db_(connection) {}
  const std::string& where() const { return db_.where(); }

  // A new account; Fault::kConstraint when its token or (a bot's) name is taken.
  Result<Unit> insert(const Account& account);
  // A person the server made, written again unchanged when replayed.
  Result<Unit> save_player(const Account& account);
  Result<Unit> set_token_hash(std::string_view id, std::string_view token_hash);
  // The bot loses its token and its name (its games and results stay);
  // false if no bot has the name.
  Result<bool> remove_bot(std::string_view name);

  // Every account (a restart's players).
  Result<std::vector<Account>> load_all();
  // The account whose token has this SHA-256 (a removed bot's is gone): a
  // bot or admin made by the command line, or a person who said hello to
  // another instance of a server of several.
  Result<std::optional<Account>> find_by_token(std::string_view token_hash);
  Result<std::optional<Account>> find_bot(std::string_view name);
  // Every bot, by name, with its rating.
  Result<std::vector<BotListing>> list_bots();

  Result<std::optional<BotRating>> load_rating(std::string_view player);
  Result<Unit> save_rating(std::string_view player, const BotRating& rating);

 private:
  Connection& db_;
};

}  // namespace tabula::store
