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
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/result.h"

namespace tabula {
class Store;
namespace sql {
class Database;
}
}  // namespace tabula

namespace tabula::server {

struct StoredPlayer {
  std::string id;
  std::string name;
  std::string token_hash;  // SHA-256 of the resume token, hex
};

// A seat: empty = open, kAiSeat = the server's AI, else a player id.
inline constexpr const char* kAiSeat = "@ai";

struct StoredGame {
  std::string id;
  std::string game;   // registry name
  std::string model;  // the AI's model name ("" = default)
  std::array<std::string, 2> seats;
  std::string status = "ongoing";  // ongoing | win | draw
  int winner = -1;                 // -1: none
  std::string reason;
  std::vector<std::string> moves;  // in the game's text notation
};

class GameStore {
 public:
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
  void save_game(const StoredGame& game);  // a new game (its moves so far too)
  void set_seat(const std::string& game_id, int seat, const std::string& value);
  void add_move(const std::string& game_id, int ply, const std::string& move);
  void finish_game(const std::string& game_id, const std::string& status, int winner,
                   const std::string& reason);

  // Blocks until every write queued so far is committed.
  void flush();
  // Number of failed batches (each also logged to stderr once).
  std::int64_t write_failures() const;

 private:
  class Statements;
  using Write = std::function<Result<bool>(Statements&)>;
  explicit GameStore(std::unique_ptr<Store> store);
  void enqueue(Write write);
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
