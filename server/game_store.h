// Where the server keeps its games, their move lists and its players: tables
// `players`, `games` and `game_moves` in the project's SQLite file (beside the
// learner's models). Writes are queued and done by one writer thread in batched
// transactions (a group commit at most every 10 ms), so a move costs the game's
// owner a queue push and never waits for the disk; flush() and the destructor
// write everything queued, which is how a graceful shutdown "finishes writing
// the records". A crash (not a shutdown) can lose the last 10 ms of moves.
// Loading happens once, at startup, before the server accepts anyone.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/result.h"

#include "engine/store.h"

namespace tabula::server {

struct StoredPlayer {
  std::string id;
  std::string name;
  std::string token_hash;       // SHA-256 of the resume token, hex
  std::string role = "player";  // player | bot | admin | removed (server/accounts.h)
};

// A seat: empty = open, kAiSeat = the server's AI, else a player id.
inline constexpr const char* kAiSeat = "@ai";

// Where a tournament game sits in its tournament (a row of tournament_games).
struct TournamentSlot {
  std::int64_t tournament = 0;  // tournaments.id
  int round = 0, pairing = 0, index = 0;
};

// A timed game's clock (docs/protocol.md, `state`): 0 = none.
struct StoredClock {
  std::int64_t move_ms = 0, base_ms = 0, increment_ms = 0;
};

struct StoredGame {
  std::string id;
  std::string game;   // registry name
  std::string model;  // the AI's model name ("" = default)
  std::array<std::string, 2> seats;
  std::string status = "ongoing";  // ongoing | win | draw | aborted
  int winner = -1;                 // -1: none
  std::string reason;
  std::vector<std::string> moves;  // in the game's text notation
  // Tournament games:
  std::optional<TournamentSlot> slot;
  std::string tournament_name;  // read with the game (from tournaments), never written
  std::string start;            // the start position's text, "" for the game's own
  StoredClock clock;
  std::vector<std::int64_t> move_ms;  // each move's time by the server's clock (0: untimed)
  std::int64_t created_at = 0;        // unix seconds; 0: when it is written
};

// Opens (or creates) `path` as Tabula's database with the server's tables
// brought up to date: the one way into the file for the server and for the
// commands that manage its accounts (server/accounts.h).
Result<std::unique_ptr<Store>> open_server_database(const std::string& path);

class GameStore {
 public:
  // Statements prepared once per store (the writer thread is their only user).
  class Statements {
   public:
    explicit Statements(sql::Database& db) : db_(db) {}
    // Runs `text` (a string literal: it is the cache's key) with `bind` applied.
    Result<bool> run(const char* text, const std::function<void(sql::Statement&)>& bind);
    sql::Database& database() { return db_; }

   private:
    sql::Database& db_;
    std::map<const char*, std::unique_ptr<sql::Statement>> cache_;
  };
  // A write for the writer thread: done in order with every other write, in
  // the next group commit's transaction.
  using Write = std::function<Result<bool>(Statements&)>;

  static Result<std::unique_ptr<GameStore>> open(const std::string& path);
  ~GameStore();  // writes everything queued
  GameStore(const GameStore&) = delete;
  GameStore& operator=(const GameStore&) = delete;

  Result<std::vector<StoredPlayer>> load_players();
  // Games still ongoing, with their moves in order.
  Result<std::vector<StoredGame>> load_unfinished_games();
  // The greatest game id in the file, finished games included ("" if none):
  // new ids must not repeat one, whatever the clock did meanwhile.
  Result<std::string> max_game_id();

  // Queued writes, done in order by the writer thread.
  void save_player(const StoredPlayer& player);
  // A new game (its moves so far too); a tournament game's slot is marked
  // started in the same transaction, so a crash leaves both or neither.
  void save_game(const StoredGame& game);
  void set_seat(const std::string& game_id, int seat, const std::string& value);
  // `ms`: the mover's time by the server's clock; `bot_ms`: what the mover said.
  void add_move(const std::string& game_id, int ply, const std::string& move,
                std::optional<std::int64_t> ms = {}, std::optional<std::int64_t> bot_ms = {});
  // The result; a tournament game's slot gets it in the same transaction.
  // `finished_at` in unix seconds (0: when it is written).
  void finish_game(const std::string& game_id, const std::string& status, int winner,
                   const std::string& reason, const std::optional<TournamentSlot>& slot = {},
                   std::int64_t finished_at = 0);

  // Queues any write (tournament records, server/tournament_store.h).
  void enqueue(Write write);
  // Runs `read` on the connection now, between the writer's batches (startup
  // loads, lookups of accounts made by the command line while the server runs).
  template <class T>
  Result<T> read(const std::function<Result<T>(sql::Database&)>& read) {
    std::lock_guard lock(db_mutex_);
    return read(*db_);
  }

  // Blocks until every write queued so far is committed.
  void flush();
  // Number of failed batches (each also logged to stderr once).
  std::int64_t write_failures() const;

 private:
  explicit GameStore(std::unique_ptr<Store> store);
  void writer_loop();

  std::unique_ptr<Store> store_;
  sql::Database* db_;
  std::unique_ptr<Statements> statements_;
  std::mutex db_mutex_;       // the connection: the writer's batches, the loads
  mutable std::mutex mutex_;  // the queue and counters, never held during I/O
  std::condition_variable wake_;
  std::condition_variable done_;
  std::deque<Write> queue_;
  std::uint64_t queued_ = 0, written_ = 0;
  std::int64_t failures_ = 0;
  bool stopping_ = false;
  bool flush_wanted_ = false;  // flush() waits: commit what is queued now
  std::chrono::steady_clock::time_point last_commit_{};
  std::thread writer_;
};

}  // namespace tabula::server
