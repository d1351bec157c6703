// The game server: one port for HTTP (the web client's files, /healthz,
// /api/games) and WebSocket upgrades on /ws speaking protocol v1
// (docs/protocol.md). This header is the server's whole public face and is
// free of Boost, so the CLI and tests compile without Beast.
//
// Lifecycle: start() binds, restores unfinished games from the database and runs
// the I/O threads; stop() is the graceful shutdown (stop accepting, a close frame
// "service restart" to every client, write every queued record, join threads),
// bounded by `shutdown_grace`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "engine/result.h"

namespace tabula::server {

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;              // 0: any free port (see Server::port)
  std::string db_path = "data/tabula.db";  // "": keep nothing (tests, benchmarks)
  int threads = 0;                         // I/O threads; 0: one per core
  std::string web_root;                    // "": the checked-in clients/web/
  std::size_t max_frame_bytes = 64 * 1024;
  double max_messages_per_second = 100;  // per connection, with a burst of as many
  int max_connections = 2000;
  int max_games_per_connection = 16;  // ongoing games one player may sit in
  double ai_movetime = 0.2;           // seconds per move of the search fallback AI
  // The AI's searches run on a pool of their own at a lower OS priority, so
  // that the I/O threads win the CPU: 0 threads = one fewer than the cores
  // (at least 1), niced by ai_nice.
  int ai_threads = 0;
  int ai_nice = 10;
  // The pool for slow requests (HTTP answers, a hello that reads accounts):
  // threads, and the requests that may wait for one (beyond: busy / 503). A
  // connection has at most one request waiting, so with the default the
  // queue is bounded by max_connections before this bound is reached.
  int work_threads = 2;
  int work_queue = 4096;
  // Plain HTTP: /api/ requests per second per client address (and the
  // burst); beyond, 429 with Retry-After. 0: no limit.
  double http_rate = 30;
  // Grid-world traces: the most learner steps a caller without a player's
  // token (Authorization: Bearer TOKEN) may ask for, and with one.
  std::int64_t trace_anonymous_steps = 50'000;
  std::int64_t trace_max_steps = 200'000;
  // Answers kept in memory (static files, traces), least recently used out.
  std::size_t http_cache_bytes = 64 << 20;
  std::string endgame_dir;        // endgame databases for the search AI; "": none
  int ai_hash_mb = 0;             // the learned AI's search table, MiB (0: its default)
  int ai_search_threads = 1;      // threads of one search of the learned AI
  bool ai_book = true;            // the learned AI plays its model's opening book
  double disconnect_grace = 5.0;  // seconds a tournament bot may be away before it forfeits
  double shutdown_grace = 3.0;    // seconds clients get to close
  // A WebSocket from which nothing comes (no message, no answer to the ping
  // sent half way) for this long is closed: Beast's suggested server timeout.
  double idle_timeout = 300.0;
  bool log = true;  // one line per connection and game on stderr
  // A server of several over one PostgreSQL (docs/deploy.md): this
  // instance's name ("": the host's name and the port) and the lease after
  // which an instance that has stopped beating is gone and its games taken.
  std::string instance;
  double lease_seconds = 3.0;
};

struct StartInfo {
  unsigned short port = 0;
  int restored_games = 0;
};

class Server {
 public:
  explicit Server(ServerOptions options);
  ~Server();  // stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds and serves on background threads; an error names the address or the
  // database that failed.
  Result<StartInfo> start();
  // The bound port (after start).
  unsigned short port() const;
  // Graceful shutdown; idempotent; must not be called from a server thread.
  void stop();
  // Blocks until SIGINT or SIGTERM, then stop().
  void run_until_signal();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// An instance's name when --instance is not given: the host's and the port
// asked for (0 for any free port: several such on one host need --instance).
std::string default_instance_name(unsigned short port);

// The checked-in web client's folder (clients/web/ of the source tree).
std::string default_web_root();

}  // namespace tabula::server
