// `tabula bot run`: a built-in agent (engine/agent.h) as a tournament bot, a
// real WebSocket client of protocol v1 in its own process, tested exactly like
// an outside bot. It says hello with its token, takes the games the server
// starts for it unasked (several at once), answers every state where it is to
// move, and keeps within the clock's move_ms. It reconnects by itself when the
// connection drops (a server restart), and stops when it is killed or the
// server stays unreachable.
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "clients/cli/common.h"

namespace tabula::cli {

struct BotRunOptions {
  std::string kind = "random";  // random | minimax | alphabeta | model
  std::string model;            // kind model: the learned model's name
  std::string url;              // ws://HOST:PORT/ws
  std::string token;            // the bot's token (tabula bot add)
  std::string db;               // where the model lives (the CLI: default_db_path())
  std::string endgame;          // checkers endgames for the searches ("": none)
  double think_fraction = 0.5;  // searching kinds: share of the clock's move_ms they search
  // Searching kinds: the least time left for the round trip (the move's
  // frame, the server, scheduling) whatever the fraction: a search ends at
  // move_ms - margin_ms at the latest (docs/benchmarks.md, "Time per move").
  double margin_ms = 10;
  double movetime = 1.0;      // searching kinds' seconds per move in untimed games
  int hash_mb = 0;            // a value model's table (0: its default)
  int search_threads = 1;     // threads of one value model's search
  bool book = true;           // a value model plays its opening book
  double retry_seconds = 10;  // how long to try to reach the server before giving up
  std::uint64_t seed = 1;
  bool quiet = false;  // no line per game on stderr
};

// Plays until the server has been unreachable for retry_seconds (exit 0 after
// it played, RunError if it never connected) or refuses the token (RunError).
void run_bot(const BotRunOptions& options);

// Adds `run` to the `tabula bot` command.
void add_bot_run(CLI::App& bot);

}  // namespace tabula::cli
