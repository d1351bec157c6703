// `tabula bot add|list|remove|run`: the bot accounts of a server's database
// (server/accounts.h). A bot connects to `tabula serve` with the token `add`
// prints, and plays the tournament games the server gives it; `run` is a
// built-in one (clients/cli/bot_runner.h).
#include <iomanip>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "clients/cli/bot_runner.h"
#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "server/accounts.h"
#include "store/database.h"

namespace tabula::cli {
namespace {

std::unique_ptr<store::Connection> open_accounts(const std::string& db) {
  auto connection = store::open_database(db, store::Access::kWrite);
  if (!connection) throw RunError(connection.error());
  return std::move(connection).value();
}

void add_bot_add(CLI::App& bot) {
  struct Options {
    std::string db;
    std::string name;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command = bot.add_subcommand("add", "Create a bot account and print its token once");
  command->add_option("NAME", options->name, "The bot's name (letters, digits, - _ .)")->required();
  add_db_option(*command, options->db, "The server's database");
  command->add_flag("--json", options->json, "Print {\"name\",\"id\",\"token\"}");
  command->callback([options] {
    if (auto bad = server::check_bot_name(options->name)) throw UsageError(*bad);
    auto db = open_accounts(options->db);
    store::AccountRepository accounts(*db);
    auto issued = server::add_bot(accounts, options->name);
    if (!issued) throw RunError(issued.error());
    if (options->json) {
      std::cout << nlohmann::json{{"name", issued->account.name},
                                  {"id", issued->account.id},
                                  {"token", issued->token}}
                       .dump()
                << "\n";
      return;
    }
    // The token alone on stdout, so `TOKEN=$(tabula bot add NAME)` keeps it.
    std::cerr << "bot '" << issued->account.name << "' added to " << options->db
              << "; its token follows, shown this once (keep it secret):\n";
    std::cout << issued->token << "\n";
  });
}

void add_bot_list(CLI::App& bot) {
  struct Options {
    std::string db;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command = bot.add_subcommand("list", "List the bot accounts and their ratings");
  add_db_option(*command, options->db, "The server's database");
  command->add_flag("--json", options->json, "Print one JSON array");
  command->callback([options] {
    auto db = open_accounts(options->db);
    auto bots = store::AccountRepository(*db).list_bots();
    if (!bots) throw RunError(bots.error());
    if (options->json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& bot : *bots) {
        nlohmann::json row = {{"name", bot.account.name},
                              {"id", bot.account.id},
                              {"created_at", bot.account.created_at},
                              {"rating", nullptr}};
        if (bot.rating) {
          row["rating"] = {{"rating", bot.rating->rating},
                           {"deviation", bot.rating->deviation},
                           {"volatility", bot.rating->volatility},
                           {"tournaments", bot.rating->tournaments}};
        }
        out.push_back(std::move(row));
      }
      std::cout << out.dump() << "\n";
      return;
    }
    if (bots->empty()) {
      std::cout << "no bots in " << options->db << " (add one: tabula bot add NAME)\n";
      return;
    }
    std::cout << std::left << std::setw(24) << "bot" << std::setw(20) << "id"
              << "rating (Glicko-2)\n";
    for (const auto& bot : *bots) {
      std::cout << std::left << std::setw(24) << bot.account.name << std::setw(20)
                << bot.account.id;
      if (bot.rating) {
        std::cout << std::fixed << std::setprecision(0) << bot.rating->rating << " ± "
                  << 2 * bot.rating->deviation << " after " << bot.rating->tournaments
                  << " tournament" << (bot.rating->tournaments == 1 ? "" : "s");
      } else {
        std::cout << "unrated";
      }
      std::cout << "\n";
    }
  });
}

void add_bot_remove(CLI::App& bot) {
  struct Options {
    std::string db;
    std::string name;
  };
  auto options = std::make_shared<Options>();
  auto* command =
      bot.add_subcommand("remove", "Take a bot's token away (its games and results stay)");
  command->add_option("NAME", options->name, "The bot's name")->required();
  add_db_option(*command, options->db, "The server's database");
  command->callback([options] {
    auto db = open_accounts(options->db);
    auto removed = store::AccountRepository(*db).remove_bot(options->name);
    if (!removed) throw RunError(removed.error());
    if (!*removed) throw RunError("no bot called '" + options->name + "' in " + options->db);
    std::cout << "bot '" << options->name << "' removed from " << options->db << "\n";
  });
}

void add_bot_command(CLI::App& app) {
  auto* bot = app.add_subcommand(
      "bot", "Bot accounts for tournaments: add, list, remove; run a built-in bot");
  bot->require_subcommand(1);
  add_bot_add(*bot);
  add_bot_list(*bot);
  add_bot_remove(*bot);
  add_bot_run(*bot);
}

}  // namespace

TABULA_COMMAND(84, add_bot_command);

}  // namespace tabula::cli
