#include "server/accounts.h"

#include "engine/unix_time.h"
#include "server/tokens.h"

namespace tabula::server {
namespace {

Result<IssuedToken> insert_account(store::AccountRepository& accounts, const std::string& id,
                                   const std::string& name, Role role) {
  IssuedToken issued{{id, name, "", role, unix_seconds()}, new_token()};
  issued.account.token_hash = sha256_hex(issued.token);
  if (auto inserted = accounts.insert(issued.account); !inserted) return inserted.failure();
  return issued;
}

}  // namespace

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

Result<IssuedToken> add_bot(store::AccountRepository& accounts, const std::string& name) {
  if (auto bad = check_bot_name(name)) return make_error(*bad);
  auto existing = accounts.find_bot(name);
  if (!existing) return existing.failure();
  if (*existing) {
    return make_error("a bot called '" + name + "' exists already in " + accounts.where());
  }
  return insert_account(accounts, random_id('b'), name, Role::kBot);
}

Result<IssuedToken> issue_bot_token(store::AccountRepository& accounts, const std::string& name) {
  auto existing = accounts.find_bot(name);
  if (!existing) return existing.failure();
  if (!*existing) return add_bot(accounts, name);
  IssuedToken issued{**existing, new_token()};
  issued.account.token_hash = sha256_hex(issued.token);
  if (auto set = accounts.set_token_hash(issued.account.id, issued.account.token_hash); !set) {
    return set.failure();
  }
  return issued;
}

Result<IssuedToken> add_admin(store::AccountRepository& accounts) {
  return insert_account(accounts, random_id('a'), "admin", Role::kAdmin);
}

}  // namespace tabula::server
