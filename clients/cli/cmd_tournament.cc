// `tabula tournament create|start|cancel|list|status|standings|export`: protocol
// v1 requests to a running server (docs/protocol.md, "Tournaments"), and `run`
// (tournament_run.h), which brings its own server and bots.
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/tournament_export.h"
#include "clients/cli/tournament_run.h"
#include "clients/cli/tournament_view.h"
#include "clients/cli/ws_url.h"
#include "server/ws_client.h"

namespace tabula::cli {
namespace {

using nlohmann::json;

struct Connection {
  std::string url;
  std::string admin_token;
};

void add_connection_options(CLI::App& command, Connection& connection, bool admin) {
  command.add_option("--url", connection.url, "The server: ws://HOST:PORT/ws")
      ->envname("TABULA_URL")
      ->required();
  auto* token =
      command
          .add_option("--admin-token", connection.admin_token, "Admin token (tabula admin token)")
          ->envname("TABULA_ADMIN_TOKEN");
  if (admin) token->required();
}

// Connects, says hello with the admin token when there is one, sends `request`
// and returns the reply; an error reply is a RunError.
json ask(const Connection& connection, const json& request) {
  const WsUrl url = parse_ws_url(connection.url);
  const std::string what = request.value("type", "request");
  try {
    server::WsClient client(url.host, url.port, url.path, 30);
    if (!connection.admin_token.empty()) {
      expect_no_error(
          client.request({{"type", "hello"}, {"protocol", 1}, {"token", connection.admin_token}}),
          "hello with the admin token");
    }
    json reply = expect_no_error(client.request(request), what);
    reply.erase("id");
    return reply;
  } catch (const RunError&) {
    throw;
  } catch (const std::exception& e) {
    throw RunError(connection.url + ": " + what + ": " + e.what());
  }
}

void add_create(CLI::App& parent) {
  struct Options {
    Connection connection;
    std::string name, game, format = "round_robin", openings;
    std::vector<std::string> entrants;
    int rounds = 1, games_per_pair = 2, move_time_ms = 1000, concurrency = 4;
    std::int64_t clock_base_ms = 0, clock_increment_ms = 0;
    std::uint64_t seed = 1;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand("create", "Create a tournament of bots (admin)");
  add_connection_options(*command, o->connection, true);
  command->add_option("--name", o->name, "Tournament name (letters, digits, - _ .)")->required();
  command->add_option("--game", o->game, "The game")->required();
  command->add_option("--format", o->format, "round_robin, gauntlet or swiss")
      ->check(CLI::IsMember({"round_robin", "gauntlet", "swiss"}))
      ->capture_default_str();
  command->add_option("--entrant,--entrants", o->entrants, "Bot names, in seeding order")
      ->delimiter(',')
      ->required();
  command->add_option("--rounds", o->rounds, "Cycles (round robin, gauntlet) or Swiss rounds")
      ->capture_default_str();
  command->add_option("--games-per-pair", o->games_per_pair, "Games per pairing")
      ->capture_default_str();
  command
      ->add_option("--move-time-ms", o->move_time_ms,
                   "Limit per move (0 with --clock-base-ms: none)")
      ->capture_default_str();
  command->add_option("--clock-base-ms", o->clock_base_ms, "Each seat's clock (Fischer)");
  command->add_option("--clock-increment-ms", o->clock_increment_ms, "Increment per move");
  command->add_option("--concurrency", o->concurrency, "Games at once")->capture_default_str();
  command->add_option("--openings", o->openings, "ballots, start, or a FEN or PDN file");
  command->add_option("--seed", o->seed, "Openings and Swiss seeding")->capture_default_str();
  command->add_flag("--json", o->json, "Print the tournament object");
  command->callback([o] {
    json request = {{"type", "create_tournament"},
                    {"name", o->name},
                    {"game", o->game},
                    {"format", o->format},
                    {"entrants", o->entrants},
                    {"rounds", o->rounds},
                    {"games_per_pair", o->games_per_pair},
                    {"move_time_ms", o->move_time_ms},
                    {"concurrency", o->concurrency},
                    {"seed", o->seed}};
    if (o->clock_base_ms > 0) {
      request["clock"] = {{"base_ms", o->clock_base_ms}, {"increment_ms", o->clock_increment_ms}};
    }
    if (!o->openings.empty()) request["openings"] = openings_value(o->openings);
    const json t = ask(o->connection, request);
    std::cout << (o->json ? t.dump() : "created " + tournament_summary(t)) << "\n";
  });
}

// start and cancel: the same request shape, admin only.
void add_admin_request(CLI::App& parent, const std::string& verb, const std::string& help) {
  struct Options {
    Connection connection;
    std::string name;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand(verb, help);
  add_connection_options(*command, o->connection, true);
  command->add_option("--name,NAME", o->name, "Tournament name")->required();
  command->add_flag("--json", o->json, "Print the tournament object");
  command->callback([o, verb] {
    const json t = ask(o->connection, {{"type", verb + "_tournament"}, {"name", o->name}});
    std::cout << (o->json ? t.dump() : tournament_summary(t)) << "\n";
  });
}

void add_list(CLI::App& parent) {
  struct Options {
    Connection connection;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand("list", "The server's tournaments");
  add_connection_options(*command, o->connection, false);
  command->add_flag("--json", o->json, "Print the list as JSON");
  command->callback([o] {
    const json list = ask(o->connection, {{"type", "list_tournaments"}})["tournaments"];
    if (o->json) {
      std::cout << list.dump() << "\n";
      return;
    }
    if (list.empty()) std::cout << "no tournaments\n";
    for (const json& t : list) std::cout << tournament_summary(t) << "\n";
  });
}

void add_status(CLI::App& parent) {
  struct Options {
    Connection connection;
    std::string name;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand("status", "A tournament: progress, running games, table");
  add_connection_options(*command, o->connection, false);
  command->add_option("--name,NAME", o->name, "Tournament name")->required();
  command->add_flag("--json", o->json, "Print the whole tournament object");
  command->callback([o] {
    const json t = ask(o->connection, {{"type", "tournament"}, {"name", o->name}});
    if (o->json) {
      std::cout << t.dump() << "\n";
      return;
    }
    std::cout << tournament_summary(t) << ", round " << t.value("round", 0) << " of "
              << t.value("rounds_total", 0) << "\n";
    for (const json& game : t["running"]) {
      std::cout << "  running " << game.value("game_id", "") << " round " << game.value("round", 0)
                << ": " << game["players"][0].get<std::string>() << " vs "
                << game["players"][1].get<std::string>() << ", " << game.value("moves", 0)
                << " moves\n";
    }
    print_standings(std::cout, standings_json(t));
  });
}

void add_standings(CLI::App& parent) {
  struct Options {
    Connection connection;
    std::string name, anchor;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand("standings", "A tournament's table, pairs and end reasons");
  add_connection_options(*command, o->connection, false);
  command->add_option("--name,NAME", o->name, "Tournament name")->required();
  command->add_option("--anchor", o->anchor, "NAME=RATING: fix one entrant's rating");
  command->add_flag("--json", o->json, "Print the standings as JSON");
  command->callback([o] {
    std::optional<AnchorSpec> anchor;
    if (!o->anchor.empty()) anchor = parse_anchor(o->anchor);
    const json t = ask(o->connection, {{"type", "tournament"}, {"name", o->name}});
    const json standings = standings_json(t, anchor);
    if (o->json) {
      std::cout << standings.dump() << "\n";
    } else {
      std::cout << tournament_summary(t) << "\n";
      print_standings(std::cout, standings);
    }
  });
}

void add_export(CLI::App& parent) {
  struct Options {
    Connection connection;
    std::string name, format = "pdn", output;
  };
  auto o = std::make_shared<Options>();
  auto* command = parent.add_subcommand("export", "A tournament's games as PDN, CSV or JSON");
  add_connection_options(*command, o->connection, false);
  command->add_option("--name,NAME", o->name, "Tournament name")->required();
  command->add_option("--format", o->format, "pdn (checkers), csv or json")
      ->check(CLI::IsMember({"pdn", "csv", "json"}))
      ->capture_default_str();
  command->add_option("-o,--output", o->output, "File to write (default: standard output)");
  command->callback([o] {
    const json exported = ask(o->connection, {{"type", "export_tournament"}, {"name", o->name}});
    const json t = ask(o->connection, {{"type", "tournament"}, {"name", o->name}});
    const std::string started =
        t["started_at"].is_string() ? t["started_at"].get<std::string>() : "";
    const std::string text = export_tournament_text(exported, o->format, started);
    if (o->output.empty()) {
      std::cout << text;
      return;
    }
    std::ofstream file(o->output);
    if (!(file << text)) throw RunError("export: cannot write " + o->output);
    std::cerr << exported["games"].size() << " games written to " << o->output << "\n";
  });
}

void add_tournament_command(CLI::App& app) {
  auto* tournament = app.add_subcommand(
      "tournament", "Bot tournaments: run one locally, or drive a server's (create, start, ...)");
  tournament->require_subcommand(1);
  add_tournament_run(*tournament);
  add_create(*tournament);
  add_admin_request(*tournament, "start", "Start a created tournament (admin)");
  add_admin_request(*tournament, "cancel",
                    "Cancel a tournament; running games end aborted (admin)");
  add_list(*tournament);
  add_status(*tournament);
  add_standings(*tournament);
  add_export(*tournament);
}

}  // namespace

TABULA_COMMAND(86, add_tournament_command);

}  // namespace tabula::cli
