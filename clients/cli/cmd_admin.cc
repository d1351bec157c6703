// `tabula admin token`: a new admin token for a server's database. A
// connection that says hello with it may create, start and cancel tournaments
// (docs/protocol.md, "Tournaments").
#include <iostream>
#include <memory>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "server/accounts.h"
#include "store/database.h"

namespace tabula::cli {
namespace {

void add_admin_command(CLI::App& app) {
  struct Options {
    std::string db;
  };
  auto options = std::make_shared<Options>();
  auto* admin = app.add_subcommand("admin", "Admin tokens: who may run tournaments");
  admin->require_subcommand(1);
  auto* token = admin->add_subcommand(
      "token", "Print a new admin token once (hello with it may create and start tournaments)");
  add_db_option(*token, options->db, "The server's database");
  token->callback([options] {
    auto db = store::open_database(options->db, store::Access::kWrite);
    if (!db) throw RunError(db.error());
    store::AccountRepository accounts(**db);
    auto issued = server::add_admin(accounts);
    if (!issued) throw RunError(issued.error());
    std::cerr << "admin token for " << options->db << " (shown this once, keep it secret):\n";
    std::cout << issued->token << "\n";
  });
}

}  // namespace

TABULA_COMMAND(85, add_admin_command);

}  // namespace tabula::cli
