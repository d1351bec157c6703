#include "store/game_store.h"

#include <iostream>

#include "store/database.h"

namespace tabula::store {
namespace {

// How long the writer gathers writes into one transaction (see writer_loop).
constexpr auto kCommitInterval = std::chrono::milliseconds(10);

using SteadyClock = std::chrono::steady_clock;

}  // namespace

Result<std::unique_ptr<GameStore>> GameStore::open(const std::string& url,
                                                   GameStoreOptions options) {
  auto connection = open_database(url, Access::kWrite);
  if (!connection) return connection.failure();
  return std::unique_ptr<GameStore>(
      new GameStore(std::move(connection).value(), std::move(options)));
}

GameStore::GameStore(std::unique_ptr<Connection> connection, GameStoreOptions options)
    : options_(std::move(options)),
      db_(std::move(connection)),
      where_(db_->where()),
      backend_(db_->backend()) {
  writer_ = std::thread([this] { writer_loop(); });
}

GameStore::~GameStore() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    stop_deadline_ = SteadyClock::now() + options_.shutdown_wait;
  }
  wake_.notify_all();
  writer_.join();
}

void GameStore::log(const std::string& line) const {
  if (options_.log) {
    options_.log(line);
  } else {
    std::cerr << "tabula serve: " << line << "\n";
  }
}

template <class T>
Result<T> GameStore::read(const std::function<Result<T>(Repositories&)>& read) {
  {
    std::lock_guard lock(mutex_);
    if (!connected_) {
      return fault_error(Fault::kConnectionLost,
                         where_ + ": the database is unreachable (reconnecting)");
    }
  }
  std::lock_guard lock(db_mutex_);
  Repositories repositories(*db_);
  return read(repositories);
}

Result<std::vector<Account>> GameStore::load_players() {
  return read<std::vector<Account>>([](Repositories& r) { return r.accounts.load_all(); });
}

Result<std::vector<StoredGame>> GameStore::load_unfinished_games() {
  return read<std::vector<StoredGame>>([](Repositories& r) { return r.games.load_unfinished(); });
}

Result<std::optional<StoredGame>> GameStore::load_game(const std::string& game_id) {
  return read<std::optional<StoredGame>>(
      [&](Repositories& r) { return r.games.load_game(game_id); });
}

Result<std::string> GameStore::max_game_id() {
  return read<std::string>([](Repositories& r) { return r.games.max_game_id(); });
}

Result<std::vector<StoredTournament>> GameStore::load_tournaments() {
  return read<std::vector<StoredTournament>>(
      [](Repositories& r) { return r.tournaments.load_all(); });
}

Result<std::optional<Account>> GameStore::find_account(const std::string& token_hash) {
  return read<std::optional<Account>>(
      [&](Repositories& r) { return r.accounts.find_by_token(token_hash); });
}

Result<std::optional<Account>> GameStore::find_bot(const std::string& name) {
  return read<std::optional<Account>>([&](Repositories& r) { return r.accounts.find_bot(name); });
}

void GameStore::save_player(const Account& player) {
  enqueue(Job([player](Repositories& r) { return r.accounts.save_player(player); }));
}

void GameStore::save_game(const StoredGame& game) {
  enqueue(Job([game](Repositories& r) { return r.games.insert_game(game); }));
}

void GameStore::set_seat(const std::string& game_id, int seat, const std::string& player) {
  enqueue(Job([=](Repositories& r) { return r.games.set_seat(game_id, seat, player); }));
}

void GameStore::notify(std::string channel, std::string payload, bool soon) {
  if (backend_ != Backend::kPostgres) return;
  enqueue(Notice{std::move(channel), std::move(payload)});
  if (soon) {
    {
      std::lock_guard lock(mutex_);
      flush_wanted_ = true;
    }
    wake_.notify_all();
  }
}

void GameStore::add_move(StoredMove move) {
  enqueue(std::move(move));
}

void GameStore::finish_game(const std::string& game_id, GameStatus status, int winner,
                            const std::string& reason, const std::optional<TournamentSlot>& slot,
                            std::int64_t finished_at) {
  enqueue(Job([=](Repositories& r) {
    return r.games.finish_game(game_id, status, winner, reason, slot, finished_at);
  }));
}

void GameStore::save_tournament(const TournamentRecord& tournament) {
  enqueue(Job([tournament](Repositories& r) { return r.tournaments.insert(tournament); }));
}

void GameStore::save_tournament_status(std::int64_t id, TournamentStatus status,
                                       std::int64_t started_at, std::int64_t finished_at) {
  enqueue(Job([=](Repositories& r) {
    return r.tournaments.set_status(id, status, started_at, finished_at);
  }));
}

void GameStore::save_round(std::int64_t tournament, std::vector<SlotRecord> slots) {
  enqueue(Job([tournament, slots = std::move(slots)](Repositories& r) {
    return r.tournaments.insert_slots(tournament, slots);
  }));
}

void GameStore::finish_tournament(std::int64_t id, std::int64_t finished_at,
                                  std::vector<std::string> players, RateFunction rate) {
  enqueue(Job([=](Repositories& r) -> Result<Unit> {
    auto finished = r.tournaments.finish(id, finished_at);
    if (!finished) return finished.failure();
    if (!*finished) return Unit{};  // finished (and rated) by an earlier try of this write
    std::vector<BotRating> before(players.size());
    for (std::size_t i = 0; i < players.size(); ++i) {
      auto loaded = r.accounts.load_rating(players[i]);
      if (!loaded) return loaded.failure();
      if (*loaded) before[i] = **loaded;
    }
    const std::vector<BotRating> after = rate(before);
    for (std::size_t i = 0; i < players.size() && i < after.size(); ++i) {
      if (auto saved = r.accounts.save_rating(players[i], after[i]); !saved) return saved;
    }
    return Unit{};
  }));
}

void GameStore::enqueue(Write write) {
  bool was_empty;
  {
    std::lock_guard lock(mutex_);
    was_empty = queue_.empty();
    queue_.push_back(std::move(write));
    ++queued_;
  }
  // Only an empty queue has the writer asleep; otherwise it is gathering a
  // batch and takes this write with the rest (a wake per move would cost a
  // futex call for nothing).
  if (was_empty) wake_.notify_one();
}

void GameStore::flush() {
  std::unique_lock lock(mutex_);
  const std::uint64_t target = queued_;
  flush_wanted_ = true;
  wake_.notify_all();
  done_.wait(lock, [&] { return written_ >= target; });
}

std::int64_t GameStore::write_failures() const {
  std::lock_guard lock(mutex_);
  return failures_;
}

bool GameStore::accepting_new_games() const {
  std::lock_guard lock(mutex_);
  return queue_.size() + in_flight_ < options_.max_queued_writes;
}

StoreHealth GameStore::health() const {
  StoreHealth health;
  health.backend = backend_;
  {
    std::lock_guard lock(mutex_);
    health.connected = connected_;
    health.queued_writes = static_cast<std::int64_t>(queue_.size() + in_flight_);
    health.accepting_new_games = queue_.size() + in_flight_ < options_.max_queued_writes;
    health.reconnects = reconnects_;
    health.write_failures = failures_;
  }
  health.memory_bytes = db_->memory_used();
  return health;
}

Result<Unit> GameStore::write_batch(std::deque<Write>& batch) {
  std::lock_guard db_lock(db_mutex_);
  auto transaction = Transaction::begin(*db_);
  if (!transaction) return transaction.failure();
  Repositories repositories(*db_);
  std::vector<StoredMove> moves;
  std::vector<const Notice*> notices;
  // A failed write fails the batch (rolled back): after a lost connection it
  // is written again; after any other error it is dropped and counted.
  for (Write& write : batch) {
    if (auto* move = std::get_if<StoredMove>(&write)) {
      moves.push_back(*move);
    } else if (auto* notice = std::get_if<Notice>(&write)) {
      notices.push_back(notice);
    } else if (auto done = std::get<Job>(write)(repositories); !done) {
      return done;
    }
  }
  // The moves last, in one bulk write: their games are inserted above (or
  // were in an earlier batch), and nothing else reads them in between.
  if (auto added = repositories.games.add_moves(moves); !added) return added;
  // The notices in order, as few NOTIFYs as fit: delivered at the commit.
  std::string channel, joined;
  const auto send = [&]() -> Result<Unit> {
    if (joined.empty()) return Unit{};
    joined += ']';
    auto sent = repositories.cluster.notify(channel, joined);
    joined.clear();
    return sent;
  };
  for (const Notice* notice : notices) {
    if (notice->channel != channel || joined.size() + notice->payload.size() + 2 > kNoticeBytes) {
      if (auto sent = send(); !sent) return sent;
      channel = notice->channel;
    }
    joined += joined.empty() ? '[' : ',';
    joined += notice->payload;
  }
  if (auto sent = send(); !sent) return sent;
  return (*transaction)->commit();
}

bool GameStore::reconnect() {
  const auto lost_at = SteadyClock::now();
  auto wait = options_.first_retry;
  for (int attempt = 1;; ++attempt) {
    {
      std::unique_lock lock(mutex_);
      const bool stop = wake_.wait_for(
          lock, wait, [&] { return stopping_ && SteadyClock::now() >= stop_deadline_; });
      if (stop || (stopping_ && SteadyClock::now() >= stop_deadline_)) return false;
    }
    Result<Unit> again = Unit{};
    {
      std::lock_guard db_lock(db_mutex_);
      again = db_->reconnect();
    }
    if (again) {
      const double gone = std::chrono::duration<double>(SteadyClock::now() - lost_at).count();
      std::size_t queued;
      {
        std::lock_guard lock(mutex_);
        connected_ = true;
        ++reconnects_;
        queued = queue_.size() + in_flight_;
      }
      log("database " + where_ + " is back after " + std::to_string(attempt) + " attempts (" +
          std::to_string(static_cast<int>(gone * 1000)) + " ms); writing " +
          std::to_string(queued) + " queued records");
      return true;
    }
    wait = std::min(wait * 2, options_.longest_retry);
  }
}

void GameStore::writer_loop() {
  std::deque<Write> batch;  // kept across a lost connection, written again
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (batch.empty()) {
        wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty() && stopping_) return;
        // Group commit: the writes of the next few milliseconds join this
        // transaction. A commit costs page writes to the WAL (a round trip on
        // PostgreSQL) whatever it holds, so under load this turns thousands of
        // tiny commits a second into a hundred; when idle the first write
        // waits at most kCommitInterval.
        wake_.wait_until(lock, last_commit_ + kCommitInterval,
                         [&] { return stopping_ || flush_wanted_; });
      }
      flush_wanted_ = false;
      for (Write& write : queue_) batch.push_back(std::move(write));
      in_flight_ = batch.size();
      queue_.clear();
      last_commit_ = SteadyClock::now();
    }
    const auto written = write_batch(batch);
    if (!written && fault_of(written) == Fault::kConnectionLost) {
      {
        std::lock_guard lock(mutex_);
        connected_ = false;
      }
      log("database " + where_ + " is unreachable: " + written.error() +
          "; reconnecting, writes are queued (new games are refused past " +
          std::to_string(options_.max_queued_writes) + ")");
      if (reconnect()) continue;  // the same batch, and what came meanwhile
      std::lock_guard lock(mutex_);
      const std::size_t lost = batch.size() + queue_.size();
      log("gave up on database " + where_ + ": " + std::to_string(lost) +
          " queued records were not written");
      failures_ += 1;
      written_ += lost;
      in_flight_ = 0;
      queue_.clear();
      done_.notify_all();
      return;
    }
    std::lock_guard lock(mutex_);
    if (!written && failures_++ == 0) log("cannot write game records: " + written.error());
    written_ += batch.size();
    in_flight_ = 0;
    batch.clear();
    done_.notify_all();
  }
}

}  // namespace tabula::store
