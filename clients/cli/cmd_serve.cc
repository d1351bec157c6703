// `tabula serve`: the game server (server/server.h) on one port, HTTP and
// WebSocket protocol v1. Runs until SIGINT/SIGTERM, then shuts down gracefully
// and exits 0.
#include <filesystem>
#include <iostream>
#include <memory>

#include "clients/cli/cmd_train_learned.h"
#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "clients/cli/shipped_models.h"
#include "engine/registry.h"
#include "engine/training.h"
#include "games/checkers/endgame_db.h"
#include "server/ai.h"
#include "server/cluster_events.h"
#include "server/server.h"
#include "store/url.h"

namespace tabula::cli {
namespace {

// The main job serves a ready AI: with no tic-tac-toe model in the database,
// one is trained first (the learner's defaults reach perfect play in seconds).
void train_default_model(const std::string& db_path) {
  const std::string name = server::default_model_name("tictactoe");
  auto exists = store::model_exists(db_path, name, store::Access::kWrite);
  if (!exists) throw RunError(exists.error());
  if (*exists) return;
  auto game = make_game("tictactoe");
  if (!game) throw RunError(game.error());
  TrainOptions options;
  options.model = name;
  std::cout << "No tic-tac-toe model in " << db_path << ": training '" << name << "' ("
            << options.episodes << " self-play episodes)..." << std::endl;
  auto sink = open_training_store(db_path);
  auto report = train_model(**game, options, *sink);
  if (!report) throw RunError(report.error());
  std::cout << "Trained '" << name << "': " << report->states << " states in " << report->seconds
            << " s." << std::endl;
}

// Before issue 23 the default database was data/tabula.db in the folder the
// server ran in: say how to go on with one found there.
void note_old_default_database(const std::string& db_path) {
  std::error_code ignored;
  if (std::filesystem::exists(db_path, ignored) ||
      !std::filesystem::exists("data/tabula.db", ignored)) {
    return;
  }
  std::cout << "Serving from " << db_path << "; data/tabula.db here is the database of an "
            << "older Tabula (to go on with its games: tabula serve --db data/tabula.db)."
            << std::endl;
}

// The search AI's endgame database: checked once here, so a bad file stops the
// start with its reason instead of surfacing in a game.
void check_endgame(const std::string& dir, bool chosen) {
  if (dir.empty()) {
    if (!chosen) {
      std::cout << "No checkers endgame database in " << endgame_search_dirs_text()
                << " (tabula endgame build --pieces 4 makes one in seconds)." << std::endl;
    }
    return;
  }
  auto db = checkers::EndgameDb::open_in(dir);
  if (!db) throw RunError(db.error() + " (rebuild it: tabula endgame build)");
  if (*db) {
    std::cout << "Checkers endgames: " << (*db)->path() << " (up to " << (*db)->max_pieces()
              << " pieces, played perfectly)." << std::endl;
  } else {
    std::cout << "No checkers endgame database in " << dir
              << " (tabula endgame build --pieces 4 makes one in seconds)." << std::endl;
  }
}

}  // namespace

void add_serve_command(CLI::App& app) {
  auto options = std::make_shared<server::ServerOptions>();
  auto* command = app.add_subcommand("serve", "Serve games over HTTP and WebSocket (protocol v1)");
  command->add_option("--host", options->host, "Address to bind (loopback by default)")
      ->capture_default_str();
  command->add_option("--port", options->port, "TCP port (0: any free port)")
      ->capture_default_str();
  auto* db =
      add_db_option(*command, options->db_path,
                    "Database of models, games, players and tournaments (\"\": keep nothing)");
  command->add_option("--threads", options->threads, "I/O threads (0: one per core)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  options->web_root = shipped_web_root();
  command->add_option("--web-root", options->web_root, "Folder of the web client")
      ->check(CLI::ExistingDirectory)
      ->capture_default_str();
  command->add_option("--max-frame-bytes", options->max_frame_bytes, "Largest WebSocket message")
      ->check(CLI::Range(std::size_t{256}, std::size_t{64} << 20))
      ->capture_default_str();
  command
      ->add_option("--max-rate", options->max_messages_per_second,
                   "Messages per second per connection (and the burst allowed)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  command->add_option("--max-connections", options->max_connections, "Open connections at once")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  command
      ->add_option("--max-games", options->max_games_per_connection,
                   "Ongoing games one player may sit in")
      ->check(CLI::Range(1, 100'000))
      ->capture_default_str();
  command
      ->add_option("--ai-movetime", options->ai_movetime,
                   "Seconds per move of the search AI (where there is no learned entry)")
      ->check(CLI::Range(0.001, 60.0))
      ->capture_default_str();
  // --threads is the I/O threads' here: the threads of one AI search are
  // --ai-search-threads (--ai-threads: how many searches run at once).
  add_search_options(*command, options->ai_hash_mb, options->ai_search_threads, options->ai_book,
                     "--ai-search-threads");
  command
      ->add_option("--ai-threads", options->ai_threads,
                   "Threads for the AI's searches (0: one fewer than the cores, at least 1)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  command
      ->add_option("--ai-nice", options->ai_nice,
                   "How much lower the search threads' OS priority is (nice), so that the I/O "
                   "threads win the CPU")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  command
      ->add_option("--work-threads", options->work_threads,
                   "Threads for slow requests (HTTP answers, a hello that reads accounts)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  command
      ->add_option("--work-queue", options->work_queue,
                   "Slow requests that may wait for a thread (beyond: busy, HTTP 503)")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  command
      ->add_option("--http-rate", options->http_rate,
                   "HTTP /api/ requests per second per client address, and the burst (beyond: "
                   "429 with Retry-After; 0: no limit)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  command
      ->add_option("--trace-anonymous-steps", options->trace_anonymous_steps,
                   "Most learner steps of a grid-world trace for a caller without a player's "
                   "token")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{200'000}))
      ->capture_default_str();
  command
      ->add_option("--trace-max-steps", options->trace_max_steps,
                   "Most learner steps of a grid-world trace for a caller with a player's token "
                   "(Authorization: Bearer TOKEN)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{200'000}))
      ->capture_default_str();
  command
      ->add_option("--http-cache-bytes", options->http_cache_bytes,
                   "Memory for cached HTTP answers (static files, traces), least recently used "
                   "out")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1} << 40))
      ->capture_default_str();
  command
      ->add_option("--disconnect-grace", options->disconnect_grace,
                   "Seconds a tournament bot may be disconnected before it forfeits its games")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  command
      ->add_option("--instance", options->instance,
                   "This instance's name in a server of several over one PostgreSQL "
                   "(docs/deploy.md; default: the host's name and the port)")
      ->check([](const std::string& name) { return server::cluster::instance_name_problem(name); });
  command
      ->add_option("--lease-seconds", options->lease_seconds,
                   "A server of several: seconds after which an instance that stopped beating is "
                   "gone and the others take its games over")
      ->check(CLI::Range(0.3, 600.0))
      ->capture_default_str();
  auto* endgame =
      add_endgame_option(*command, options->endgame_dir, "Checkers endgame databases for the AI");
  auto train = std::make_shared<bool>(true);
  command->add_flag("!--no-train", *train,
                    "Do not train a tic-tac-toe model (nor install the default checkers "
                    "model) when the database has none");
  command->callback([options, train, endgame, db] {
    if (db->count() == 0) note_old_default_database(options->db_path);
    if (!options->db_path.empty()) {
      auto url = store::parse_database_url(options->db_path);
      if (!url) throw UsageError(url.error());
      const auto folder = std::filesystem::path(url->path).parent_path();
      std::error_code ignored;
      if (url->backend == store::Backend::kSqlite && !folder.empty()) {
        std::filesystem::create_directories(folder, ignored);
      }
      if (*train) {
        train_default_model(options->db_path);
        install_shipped_models(options->db_path);
      }
    }
    check_endgame(options->endgame_dir, endgame->count() > 0);
    server::Server server(*options);
    auto started = server.start();
    if (!started) throw RunError(started.error());
    std::cout << "Tabula is serving: open http://" << options->host << ":" << started->port
              << "/ in a browser (WebSocket: ws://" << options->host << ":" << started->port
              << "/ws). Ctrl-C stops." << std::endl;
    server.run_until_signal();
  });
}

TABULA_COMMAND(80, add_serve_command);

}  // namespace tabula::cli
