// Where the server keeps its players, games, moves and tournaments (the
// repositories of store/accounts.h, games.h, tournaments.h) while it runs.
// Writes are queued and done by one writer thread in batched transactions (a
// group commit at most every 10 ms), so a move costs the game's owner a queue
// push and never waits for the database; flush() and the destructor write
// everything queued, which is how a graceful shutdown "finishes writing the
// records". A crash (not a shutdown) can lose the last 10 ms of moves.
//
// When the database server goes away (PostgreSQL restarting), the batch that
// failed stays queued with everything after it; the writer reconnects with
// backoff and writes them all once it is back, each write safe to repeat (a
// commit cut off halfway is written again to the same effect), so nothing
// committed is lost and nothing is written twice. Meanwhile the queue is
// bounded: past `max_queued_writes` accepting_new_games() is false and the
// server refuses new games; health() says all this for /healthz and the log.
#pragma once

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
#include <variant>
#include <vector>

#include "store/accounts.h"
#include "store/backend.h"
#include "store/cluster.h"
#include "store/games.h"
#include "store/records.h"
#include "store/tournaments.h"

namespace tabula::store {

struct GameStoreOptions {
  // Queued writes past which no new game is accepted (a move is a write).
  std::size_t max_queued_writes = 200'000;
  // Reconnect attempts wait from the first to the last, doubling.
  std::chrono::milliseconds first_retry{100}, longest_retry{1000};
  // How long the destructor waits for a lost database before giving up on
  // what is queued (and saying so).
  std::chrono::seconds shutdown_wait{10};
  // Lines for the server's log ("" -> not logged).
  std::function<void(const std::string&)> log;
};

// Rates a finished tournament's entrants: their ratings before, to after.
using RateFunction = std::function<std::vector<BotRating>(const std::vector<BotRating>&)>;

class GameStore {
 public:
  static Result<std::unique_ptr<GameStore>> open(const std::string& url,
                                                 GameStoreOptions options = {});
  ~GameStore();  // writes everything queued
  GameStore(const GameStore&) = delete;
  GameStore& operator=(const GameStore&) = delete;

  const std::string& where() const { return where_; }

  // Reads, on the writer's connection between its batches: the startup
  // loads, and lookups of accounts made by the command line while the server
  // runs. An error (Fault::kConnectionLost) while the database is away.
  Result<std::vector<Account>> load_players();
  Result<std::vector<StoredGame>> load_unfinished_games();
  // The greatest game id in the database, finished games included ("" if
  // none): new ids must not repeat one, whatever the clock did meanwhile.
  Result<std::string> max_game_id();
  // One game with its moves (another instance's, taken over); nullopt if none.
  Result<std::optional<StoredGame>> load_game(const std::string& game_id);
  Result<std::vector<StoredTournament>> load_tournaments();
  Result<std::optional<Account>> find_account(const std::string& token_hash);
  Result<std::optional<Account>> find_bot(const std::string& name);

  // Queued writes, done in order by the writer thread.
  void save_player(const Account& player);
  // A new game (its moves so far too); a tournament game's slot is marked
  // started in the same transaction, so a crash leaves both or neither.
  void save_game(const StoredGame& game);
  void set_seat(const std::string& game_id, int seat, const std::string& player);
  void add_move(StoredMove move);
  // A NOTIFY (PostgreSQL; nothing on SQLite) in the transaction of the writes
  // queued before it: the other instances hear of a change once it is
  // written. A transaction's payloads on one channel go as JSON arrays of up
  // to kNoticeBytes (`payload` must be one JSON value shorter than that).
  static constexpr std::size_t kNoticeBytes = 7000;
  // `soon`: someone waits for it (a player or watcher on another instance):
  // the writer commits at once instead of gathering writes for 10 ms.
  void notify(std::string channel, std::string payload, bool soon = false);
  // The result; a tournament game's slot gets it in the same transaction.
  // `finished_at` in unix seconds (0: when it is written).
  void finish_game(const std::string& game_id, GameStatus status, int winner,
                   const std::string& reason, const std::optional<TournamentSlot>& slot = {},
                   std::int64_t finished_at = 0);
  void save_tournament(const TournamentRecord& tournament);
  void save_tournament_status(std::int64_t id, TournamentStatus status, std::int64_t started_at,
                              std::int64_t finished_at);
  void save_round(std::int64_t tournament, std::vector<SlotRecord> slots);
  // Finishes a tournament and rates its entrants (`players`, the bots'
  // players.id) in one transaction: the ratings are read there, passed to
  // `rate`, and its result written, once, even if the write is repeated.
  void finish_tournament(std::int64_t id, std::int64_t finished_at,
                         std::vector<std::string> players, RateFunction rate);

  // Blocks until every write queued so far is committed (or, the database
  // being gone past the shutdown wait, given up).
  void flush();
  // Batches that failed for a reason other than a lost connection (each
  // logged; the first also on stderr without a log).
  std::int64_t write_failures() const;
  bool accepting_new_games() const;
  StoreHealth health() const;

 private:
  struct Repositories {
    explicit Repositories(Connection& db) : accounts(db), games(db), tournaments(db), cluster(db) {}
    AccountRepository accounts;
    GameRepository games;
    TournamentRepository tournaments;
    ClusterRepository cluster;
  };
  using Job = std::function<Result<Unit>(Repositories&)>;
  struct Notice {
    std::string channel, payload;
  };
  // A move, a notice or another write; moves go to the batch's one bulk
  // write, notices to a few NOTIFYs at its end.
  using Write = std::variant<StoredMove, Job, Notice>;

  GameStore(std::unique_ptr<Connection> connection, GameStoreOptions options);
  void enqueue(Write write);
  void writer_loop();
  // Writes `batch` in one transaction; the error if it failed.
  Result<Unit> write_batch(std::deque<Write>& batch);
  // After a lost connection: reconnects with backoff; false when stopping
  // with the database still gone.
  bool reconnect();
  template <class T>
  Result<T> read(const std::function<Result<T>(Repositories&)>& read);
  void log(const std::string& line) const;

  GameStoreOptions options_;
  std::unique_ptr<Connection> db_;
  std::string where_;
  Backend backend_;
  std::mutex db_mutex_;       // the connection: the writer's batches, the reads
  mutable std::mutex mutex_;  // the queue and counters, never held during I/O
  std::condition_variable wake_;
  std::condition_variable done_;
  std::deque<Write> queue_;
  std::size_t in_flight_ = 0;  // writes taken by the writer, not yet committed
  std::uint64_t queued_ = 0, written_ = 0;
  std::int64_t failures_ = 0, reconnects_ = 0;
  bool connected_ = true;
  bool stopping_ = false;
  bool flush_wanted_ = false;  // flush() waits: commit what is queued now
  std::chrono::steady_clock::time_point last_commit_{};
  std::chrono::steady_clock::time_point stop_deadline_{};
  std::thread writer_;
};

}  // namespace tabula::store
