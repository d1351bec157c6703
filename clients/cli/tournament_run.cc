#include "clients/cli/tournament_run.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "clients/cli/progress.h"
#include "clients/cli/shipped_models.h"
#include "clients/cli/tournament_export.h"
#include "clients/cli/tournament_view.h"
#include "clients/cli/ws_url.h"
#include "engine/model.h"
#include "engine/registry.h"
#include "engine/rng.h"
#include "server/accounts.h"
#include "server/server.h"
#include "server/ws_client.h"
#include "store/database.h"
#include "store/models.h"

extern char** environ;

namespace tabula::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct RunOptions {
  std::string game, format = "round_robin", name, db, models;
  std::string endgame, openings, export_file, export_format = "json";
  std::string bot_logs, anchor;
  std::vector<std::string> bots, builtins;
  int games_per_pair = 2, rounds = 1, move_time_ms = 1000, concurrency = 4, threads = 1;
  double disconnect_grace = 5;
  std::uint64_t seed = 1;
  bool json = false, log = false;
};

// An entrant and how its process is started.
struct Entrant {
  std::string name;
  std::string command;      // --bot: run by /bin/sh -c
  std::string kind, model;  // --builtin
  std::string token;
  pid_t pid = -1;
};

std::vector<Entrant> entrants_of(const RunOptions& o) {
  std::vector<Entrant> entrants;
  const auto unique = [&](std::string name) {
    const auto taken = [&](const std::string& n) {
      return std::any_of(entrants.begin(), entrants.end(),
                         [&](const Entrant& e) { return e.name == n; });
    };
    if (!taken(name)) return name;
    for (int i = 2;; ++i) {
      if (!taken(name + "-" + std::to_string(i))) return name + "-" + std::to_string(i);
    }
  };
  for (const std::string& spec : o.bots) {
    const auto equals = spec.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == spec.size()) {
      throw UsageError("--bot: '" + spec + "' is not NAME=COMMAND");
    }
    Entrant e;
    e.name = spec.substr(0, equals);
    e.command = spec.substr(equals + 1);
    if (auto bad = server::check_bot_name(e.name)) throw UsageError("--bot: " + *bad);
    if (unique(e.name) != e.name) throw UsageError("--bot: two bots called " + e.name);
    entrants.push_back(std::move(e));
  }
  for (const std::string& spec : o.builtins) {
    Entrant e;
    if (spec.rfind("model:", 0) == 0 && spec.size() > 6) {
      e.kind = "model";
      e.model = spec.substr(6);
      ensure_shipped_model(o.models, o.game, e.model);
      // Loaded once here so a bad name, checkpoint or game fails before any
      // bot starts, with the store's words.
      if (auto loaded = load_model(*model_library(o.models), e.model, *require_game(o.game));
          !loaded) {
        throw UsageError("--builtin " + spec + ": " + loaded.error());
      }
    } else if (spec == "random" || spec == "minimax" || spec == "alphabeta") {
      e.kind = spec;
    } else {
      throw UsageError("--builtin: '" + spec + "' is not random, minimax, alphabeta or model:NAME");
    }
    // A checkpoint NAME@GAMES plays as NAME-GAMES ('@' is not in bot names).
    std::string name = e.kind == "model" ? e.model : e.kind;
    std::replace(name.begin(), name.end(), '@', '-');
    e.name = unique(name);
    if (auto bad = server::check_bot_name(e.name)) throw UsageError("--builtin: " + *bad);
    entrants.push_back(std::move(e));
  }
  if (entrants.size() < 2)
    throw UsageError("tournament run: give at least two bots (--bot, --builtin)");
  return entrants;
}

std::string self_path() {
  std::error_code ec;
  const auto path = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw RunError("tournament run: cannot find the tabula binary: " + ec.message());
  return path.string();
}

// Starts the entrant's process in a process group of its own (so stopping it
// stops a shell's children too). Everything the child needs is built before
// fork: the server's threads are running, so the child may only exec.
pid_t spawn(const Entrant& e, const RunOptions& o, const std::string& url,
            const std::string& self) {
  std::vector<std::string> args;
  if (!e.command.empty()) {
    args = {"/bin/sh", "-c", e.command};
  } else {
    args = {self, "bot", "run", "--kind", e.kind, "--db", o.models, "--endgame", o.endgame};
    if (!e.model.empty()) args.insert(args.end(), {"--model", e.model});
  }
  std::vector<std::string> env = {"TABULA_URL=" + url, "TABULA_TOKEN=" + e.token,
                                  "TABULA_BOT=" + e.name};
  for (char** var = environ; *var; ++var) {
    const std::string text = *var;
    if (text.rfind("TABULA_URL=", 0) && text.rfind("TABULA_TOKEN=", 0) &&
        text.rfind("TABULA_BOT=", 0)) {
      env.push_back(text);
    }
  }
  std::vector<char*> argv, envp;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  for (auto& var : env) envp.push_back(var.data());
  envp.push_back(nullptr);
  const std::string log = o.bot_logs.empty() ? "/dev/null" : o.bot_logs + "/" + e.name + ".log";
  const pid_t pid = fork();
  if (pid < 0) throw RunError("tournament run: fork failed for " + e.name);
  if (pid == 0) {
    setpgid(0, 0);
    const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    if (out >= 0) {
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
    }
    if (in >= 0) dup2(in, STDIN_FILENO);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  setpgid(pid, pid);  // also here, so a kill right after fork finds the group
  return pid;
}

// Stops every bot: SIGTERM to its group, SIGKILL after a second.
void stop_bots(std::vector<Entrant>& entrants) {
  for (const Entrant& e : entrants) {
    if (e.pid > 0) kill(-e.pid, SIGTERM);
  }
  const auto deadline = Clock::now() + std::chrono::seconds(1);
  for (Entrant& e : entrants) {
    while (e.pid > 0) {
      if (waitpid(e.pid, nullptr, WNOHANG) == e.pid) {
        e.pid = -1;
      } else if (Clock::now() > deadline) {
        kill(-e.pid, SIGKILL);
        waitpid(e.pid, nullptr, 0);
        e.pid = -1;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  }
}

// Ctrl-C (SIGINT) or SIGTERM: the run stops its bots and its server before it
// exits. The bots sit in process groups of their own (so that stopping one
// stops a shell's children too), so the terminal's SIGINT does not reach them.
volatile std::sig_atomic_t interrupted = 0;
void on_interrupt(int) {
  interrupted = 1;
}
void catch_interrupts() {
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// Waits (up to 10 s) until every bot has a connection; says who is missing.
void wait_for_bots(unsigned short port, std::vector<Entrant>& entrants) {
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < deadline && !interrupted) {
    const auto health = json::parse(server::http_get(port, "/healthz").body);
    // The health request is a connection too.
    if (health.value("connections", 0) >= static_cast<int>(entrants.size()) + 1) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::cerr << "tournament run: not every bot connected within 10 s; starting anyway (a bot "
               "away longer than --disconnect-grace forfeits)\n";
  for (Entrant& e : entrants) {
    int status = 0;
    if (e.pid > 0 && waitpid(e.pid, &status, WNOHANG) == e.pid) {
      std::cerr << "  " << e.name << " exited with status "
                << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << "\n";
      e.pid = -1;
    }
  }
}

double cpu_seconds(int who) {
  rusage usage{};
  getrusage(who, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e6;
}

// `sorted` is not empty.
double percentile(const std::vector<double>& sorted, int percent) {
  return sorted[std::min(sorted.size() - 1, sorted.size() * percent / 100)];
}

// Server time minus the bot's own per move, where the bot said it (ms).
struct Overhead {
  std::size_t moves = 0;
  double mean = 0, p50 = 0, p99 = 0, max = 0;
};
Overhead clock_overhead(const json& exported) {
  std::vector<double> diffs;
  for (const json& game : exported.at("games")) {
    const json& server_ms = game.at("move_ms");
    const json& bot_ms = game.at("bot_ms");
    for (std::size_t i = 0; i < server_ms.size() && i < bot_ms.size(); ++i) {
      if (bot_ms[i].is_number())
        diffs.push_back(server_ms[i].get<double>() - bot_ms[i].get<double>());
    }
  }
  Overhead overhead;
  overhead.moves = diffs.size();
  if (diffs.empty()) return overhead;
  std::sort(diffs.begin(), diffs.end());
  for (double d : diffs) overhead.mean += d / static_cast<double>(diffs.size());
  overhead.p50 = percentile(diffs, 50);
  overhead.p99 = percentile(diffs, 99);
  overhead.max = diffs.back();
  return overhead;
}

// Each entrant's time per move by the server's clock (from sending the state to
// reading the move), against the limit: what decides a timeout. The mover of
// each move comes from replaying the game (a checkers ballot may start with
// either side to move). A move that timed out was never read, so it is not
// here: the timeouts are counted apart.
struct MoveTimes {
  std::string name;
  std::vector<double> ms;
};
std::vector<MoveTimes> move_times(const json& exported, const std::string& game_name) {
  std::map<std::string, std::vector<double>> by_entrant;
  const auto rules = require_game(game_name);
  Rng unused(0);
  for (const json& game : exported.at("games")) {
    const json& start = game.at("start");
    auto state = rules->initial_state();
    if (start.is_string()) {
      auto parsed = rules->parse_state(start.get<std::string>());
      if (!parsed) continue;
      state = std::move(parsed).value();
    }
    const json& moves = game.at("moves");
    const json& server_ms = game.at("move_ms");
    for (std::size_t i = 0; i < moves.size() && i < server_ms.size(); ++i) {
      if (rules->is_terminal(*state)) break;
      const int mover = rules->current_player(*state);
      by_entrant[game.at("players").at(mover).get<std::string>()].push_back(
          server_ms[i].get<double>());
      auto move = rules->parse_move(*state, moves[i].get<std::string>());
      if (!move) break;
      rules->apply(*state, *move, unused);
    }
  }
  std::vector<MoveTimes> times;
  for (auto& [name, ms] : by_entrant) {  // a name is there with at least one move
    std::sort(ms.begin(), ms.end());
    times.push_back({name, std::move(ms)});
  }
  return times;
}

std::string default_name() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "run-%Y%m%d-%H%M%S", std::gmtime(&now));
  return text;
}

void run(RunOptions o) {
  std::optional<AnchorSpec> anchor;
  if (!o.anchor.empty()) anchor = parse_anchor(o.anchor);
  std::vector<Entrant> entrants = entrants_of(o);
  if (o.name.empty()) o.name = default_name();
  if (!o.bot_logs.empty()) std::filesystem::create_directories(o.bot_logs);
  std::filesystem::path scratch;
  if (o.db.empty()) {
    char pattern[] = "/tmp/tabula-run-XXXXXX";
    if (!mkdtemp(pattern)) throw RunError("tournament run: cannot make a temporary directory");
    scratch = pattern;
    o.db = (scratch / "tournament.db").string();
  }
  std::string admin_token;
  {
    auto db = store::open_database(o.db, store::Access::kWrite);
    if (!db) throw RunError(db.error());
    store::AccountRepository accounts(**db);
    for (Entrant& e : entrants) {
      auto issued = server::issue_bot_token(accounts, e.name);
      if (!issued) throw RunError(issued.error());
      e.token = issued->token;
    }
    auto admin = server::add_admin(accounts);
    if (!admin) throw RunError(admin.error());
    admin_token = admin->token;
  }

  server::ServerOptions server_options;
  server_options.port = 0;
  server_options.db_path = o.db;
  server_options.threads = o.threads;
  server_options.log = o.log;
  server_options.max_messages_per_second = 1e6;  // bots answer as fast as they can
  server_options.max_games_per_connection = std::max(16, o.concurrency);
  server_options.disconnect_grace = o.disconnect_grace;
  server::Server server(server_options);
  auto started = server.start();
  if (!started) throw RunError(started.error());
  const std::string url = "ws://127.0.0.1:" + std::to_string(started->port) + "/ws";
  const std::string self = self_path();
  catch_interrupts();
  for (Entrant& e : entrants) e.pid = spawn(e, o, url, self);
  struct Cleanup {
    std::vector<Entrant>& entrants;
    ~Cleanup() { stop_bots(entrants); }
  } cleanup{entrants};
  wait_for_bots(started->port, entrants);

  server::WsClient admin(started->port, 60);
  expect_no_error(admin.request({{"type", "hello"}, {"protocol", 1}, {"token", admin_token}}),
                  "hello");
  json names = json::array();
  for (const Entrant& e : entrants) names.push_back(e.name);
  json request = {{"type", "create_tournament"},
                  {"name", o.name},
                  {"game", o.game},
                  {"format", o.format},
                  {"entrants", names},
                  {"rounds", o.rounds},
                  {"games_per_pair", o.games_per_pair},
                  {"move_time_ms", o.move_time_ms},
                  {"concurrency", o.concurrency},
                  {"seed", o.seed}};
  if (!o.openings.empty()) request["openings"] = openings_value(o.openings);
  const json created = expect_no_error(admin.request(request), "create_tournament");
  const double cpu_before = cpu_seconds(RUSAGE_SELF);
  const auto began = Clock::now();
  expect_no_error(admin.request({{"type", "start_tournament"}, {"name", o.name}}),
                  "start_tournament");
  Progress progress({.unit = "games",
                     .total = created.value("games_total", 0),
                     .label = "tournament",
                     .quiet = o.json});
  std::string status = "running";
  while (status == "running" && !interrupted) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const json list = admin.request({{"type", "list_tournaments"}});
    for (const json& t : list.at("tournaments")) {
      if (t.value("name", "") != o.name) continue;
      status = t.value("status", "");
      progress.update(t.value("games_played", 0));
    }
  }
  progress.finish();
  if (interrupted) {
    stop_bots(entrants);
    server.stop();
    throw RunError("tournament run: interrupted; tournament \"" + o.name + "\" is kept in " + o.db +
                   " as it was (tabula serve --db " + o.db + " goes on with it)");
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - began).count();
  const double server_cpu = cpu_seconds(RUSAGE_SELF) - cpu_before;
  const json t =
      expect_no_error(admin.request({{"type", "tournament"}, {"name", o.name}}), "tournament");
  const json exported =
      expect_no_error(admin.request({{"type", "export_tournament"}, {"name", o.name}}), "export");
  admin.close();
  stop_bots(entrants);
  server.stop();
  if (!o.export_file.empty()) {
    std::ofstream file(o.export_file);
    const std::string started =
        t["started_at"].is_string() ? t["started_at"].get<std::string>() : "";
    if (!(file << export_tournament_text(exported, o.export_format, started))) {
      throw RunError("tournament run: cannot write " + o.export_file);
    }
  }
  const json standings = standings_json(t, anchor);
  const int played = t.value("games_played", 0);
  const Overhead overhead = clock_overhead(exported);
  char summary[512];
  std::snprintf(summary, sizeof summary,
                "tournament run: %s, %d games in %.2f s (%.0f games/s), timeouts %d; CPU: "
                "server %.2f s, bots %.2f s; server time minus bot time per move: mean %.2f ms, "
                "median %.0f, p99 %.0f, max %.0f (%zu moves)\n",
                status.c_str(), played, seconds, played / std::max(seconds, 1e-9),
                t["reasons"].value("timeout", 0), server_cpu, cpu_seconds(RUSAGE_CHILDREN),
                overhead.mean, overhead.p50, overhead.p99, overhead.max, overhead.moves);
  std::cerr << summary;
  for (const MoveTimes& t : move_times(exported, o.game)) {
    std::snprintf(summary, sizeof summary,
                  "  %s: %zu moves, time per move p50 %.0f ms, p99 %.0f, max %.0f (limit %d ms)\n",
                  t.name.c_str(), t.ms.size(), percentile(t.ms, 50), percentile(t.ms, 99),
                  t.ms.back(), o.move_time_ms);
    std::cerr << summary;
  }
  if (o.json) {
    std::cout << standings.dump() << "\n";
  } else {
    print_standings(std::cout, standings);
  }
  if (!scratch.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(scratch, ignored);
  }
  if (status != "finished") throw RunError("tournament run: the tournament ended " + status);
}

}  // namespace

json openings_value(const std::string& spec) {
  if (spec == "ballots" || spec == "start") return spec;
  std::ifstream file(spec);
  if (!file)
    throw UsageError("--openings: '" + spec + "' is not ballots, start or a readable file");
  // A PDN file gives its FEN tags; any other file a position per line.
  json fen_tags = json::array(), lines = json::array();
  std::string line;
  while (std::getline(file, line)) {
    line = trim(line);
    if (const auto tag = line.find("[FEN \""); tag != std::string::npos) {
      const auto begin = tag + 6, end = line.find('"', begin);
      if (end != std::string::npos) fen_tags.push_back(line.substr(begin, end - begin));
    } else if (!line.empty() && line[0] != '#' && line[0] != '[') {
      lines.push_back(line);
    }
  }
  const json& positions = fen_tags.empty() ? lines : fen_tags;
  if (positions.empty()) throw UsageError("--openings: no positions in " + spec);
  return positions;
}

void add_tournament_run(CLI::App& tournament) {
  auto o = std::make_shared<RunOptions>();
  auto* command = tournament.add_subcommand(
      "run", "Run a tournament here: a server on a free loopback port, every bot its own process");
  command->add_option("--game", o->game, "The game")->required();
  command->add_option("--format", o->format, "round_robin, gauntlet or swiss")
      ->check(CLI::IsMember({"round_robin", "gauntlet", "swiss"}))
      ->capture_default_str();
  command->add_option("--bot", o->bots,
                      "NAME=COMMAND: a bot process (COMMAND finds TABULA_URL, TABULA_TOKEN)");
  command->add_option("--builtin", o->builtins, "random, minimax, alphabeta, model:NAME")
      ->delimiter(',');
  command->add_option("--games-per-pair", o->games_per_pair, "Games per pairing")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  command->add_option("--rounds", o->rounds, "Cycles (round robin, gauntlet) or Swiss rounds")
      ->check(CLI::Range(1, 10'000))
      ->capture_default_str();
  command->add_option("--move-time-ms", o->move_time_ms, "The server's limit per move")
      ->check(CLI::Range(1, 3'600'000))
      ->capture_default_str();
  command->add_option("--concurrency", o->concurrency, "Games at once")
      ->check(CLI::Range(1, 10'000))
      ->capture_default_str();
  command->add_option("--openings", o->openings, "ballots, start, or a FEN or PDN file");
  command->add_option("--seed", o->seed, "Openings and Swiss seeding")->capture_default_str();
  command->add_option("--name", o->name, "Tournament name (default run-DATE-TIME)");
  command
      ->add_option("--db", o->db,
                   "Keep accounts, games and results in this database: a SQLite file or "
                   "postgresql://user@host:port/dbname (default: a temporary SQLite file)")
      ->check(database_url());
  o->models = default_db_path();
  command
      ->add_option("--models", o->models,
                   "Database of the models for --builtin model:NAME (a --db URL)")
      ->check(database_url())
      ->capture_default_str();
  add_endgame_option(*command, o->endgame, "Checkers endgames for the built-in bots");
  command
      ->add_option("--disconnect-grace", o->disconnect_grace,
                   "Seconds a bot may be away before it forfeits")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  command->add_option("--threads", o->threads, "Server I/O threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--anchor", o->anchor, "NAME=RATING: fix one entrant's rating");
  command->add_option("--export", o->export_file, "Write the games to this file");
  command->add_option("--export-format", o->export_format, "pdn (checkers), csv or json")
      ->check(CLI::IsMember({"pdn", "csv", "json"}))
      ->capture_default_str();
  command->add_option("--bot-logs", o->bot_logs, "Folder for each bot's output (NAME.log)");
  command->add_flag("--log", o->log, "The server's log on stderr");
  command->add_flag("--json", o->json, "Print the standings as JSON (no progress bar)");
  command->callback([o] { run(*o); });
}

}  // namespace tabula::cli
