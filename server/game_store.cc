#include "server/game_store.h"

#include <chrono>
#include <iostream>
#include <map>
#include <vector>

#include "engine/store.h"

namespace tabula::server {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS players (
  id TEXT PRIMARY KEY,
  name TEXT NOT NULL,
  token_hash TEXT NOT NULL UNIQUE,
  created_at INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS games (
  id TEXT PRIMARY KEY,
  game TEXT NOT NULL,
  model TEXT NOT NULL DEFAULT '',
  seat0 TEXT NOT NULL,  -- '' open, '@ai' the server's AI, else a players.id
  seat1 TEXT NOT NULL,
  status TEXT NOT NULL,  -- ongoing, win, draw
  winner INTEGER NOT NULL DEFAULT -1,  -- seat, -1 none
  reason TEXT NOT NULL DEFAULT '',
  created_at INTEGER NOT NULL,  -- unix seconds
  finished_at INTEGER
);
-- Only unfinished games are indexed: they are what a restart loads, and a
-- finished game then costs the index a delete, not a delete and an insert.
CREATE INDEX IF NOT EXISTS games_ongoing ON games(created_at, id) WHERE status = 'ongoing';
-- WITHOUT ROWID: the key is the table, one B-tree insert per move, not two.
CREATE TABLE IF NOT EXISTS game_moves (
  game_id TEXT NOT NULL REFERENCES games(id),
  ply INTEGER NOT NULL,
  move TEXT NOT NULL,
  PRIMARY KEY (game_id, ply)
) WITHOUT ROWID;
)sql";

// Files written before the tables above kept game_moves as a rowid table and
// indexed every game by status. On open, in one transaction, the old table is
// set aside, kSchema creates the new one (the one definition of it), and the
// moves are copied across.
Result<bool> migrate(sql::Database& db) {
  bool old_moves = false;
  {
    auto statement = sql::Statement::prepare(
        db, "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'game_moves'");
    if (!statement) return make_error(statement.error());
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    old_moves = *row && std::string((*statement)->column_text(0)).find("WITHOUT ROWID") ==
                            std::string::npos;
  }  // finalized: a table with a live statement cannot be renamed
  auto transaction = sql::Transaction::begin(db);
  if (!transaction) return make_error(transaction.error());
  std::vector<const char*> steps = {"DROP INDEX IF EXISTS games_by_status", kSchema};
  if (old_moves) {
    steps.insert(steps.begin(), "ALTER TABLE game_moves RENAME TO game_moves_old");
    steps.push_back(
        "INSERT INTO game_moves SELECT game_id, ply, move FROM game_moves_old; "
        "DROP TABLE game_moves_old");
  }
  for (const char* step : steps) {
    if (auto done = db.exec(step); !done) return make_error(done.error());
  }
  if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  return true;
}

// How long the writer gathers writes into one transaction (see writer_loop).
constexpr auto kCommitInterval = std::chrono::milliseconds(10);

std::int64_t unix_seconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

// Statements prepared once per store (the writer thread is their only user).
class GameStore::Statements {
 public:
  explicit Statements(sql::Database& db) : db_(db) {}
  // Runs `text` with `bind` applied.
  Result<bool> run(const char* text, const std::function<void(sql::Statement&)>& bind) {
    auto& statement = cache_[text];
    if (!statement) {
      auto prepared = sql::Statement::prepare(db_, text);
      if (!prepared) return make_error(prepared.error());
      statement = std::move(prepared).value();
    }
    bind(*statement);
    auto ran = statement->run();
    if (!ran) return make_error(ran.error());
    return true;
  }

 private:
  sql::Database& db_;
  std::map<const char*, std::unique_ptr<sql::Statement>> cache_;
};

Result<std::unique_ptr<GameStore>> GameStore::open(const std::string& path) {
  // The learner's store opens (or creates) the file and checks it is Tabula's;
  // the server's tables live beside its own.
  auto store = Store::open(path, sql::Database::Access::kWrite);
  if (!store) return make_error(store.error());
  if (auto ok = migrate((*store)->database()); !ok) {
    return make_error("database '" + path + "': " + ok.error());
  }
  return std::unique_ptr<GameStore>(new GameStore(std::move(store).value()));
}

GameStore::GameStore(std::unique_ptr<Store> store)
    : store_(std::move(store)),
      db_(&store_->database()),
      statements_(std::make_unique<Statements>(*db_)) {
  writer_ = std::thread([this] { writer_loop(); });
}

GameStore::~GameStore() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  writer_.join();
}

Result<std::vector<StoredPlayer>> GameStore::load_players() {
  std::lock_guard lock(db_mutex_);  // the writer uses the same connection
  auto statement = sql::Statement::prepare(*db_, "SELECT id, name, token_hash FROM players");
  if (!statement) return make_error(statement.error());
  std::vector<StoredPlayer> players;
  while (true) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    const auto& row_of = **statement;
    players.push_back({std::string(row_of.column_text(0)), std::string(row_of.column_text(1)),
                       std::string(row_of.column_text(2))});
  }
  return players;
}

Result<std::vector<StoredGame>> GameStore::load_unfinished_games() {
  std::lock_guard lock(db_mutex_);
  auto games = sql::Statement::prepare(
      *db_,
      "SELECT id, game, model, seat0, seat1 FROM games WHERE status = 'ongoing' ORDER BY "
      "created_at, id");
  if (!games) return make_error(games.error());
  auto moves = sql::Statement::prepare(
      *db_, "SELECT ply, move FROM game_moves WHERE game_id = ? ORDER BY ply");
  if (!moves) return make_error(moves.error());
  std::vector<StoredGame> result;
  while (true) {
    auto row = (*games)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    StoredGame game;
    const auto& row_of = **games;
    game.id = row_of.column_text(0);
    game.game = row_of.column_text(1);
    game.model = row_of.column_text(2);
    game.seats = {std::string(row_of.column_text(3)), std::string(row_of.column_text(4))};
    result.push_back(std::move(game));
  }
  for (StoredGame& game : result) {
    (*moves)->bind_text(1, game.id);
    while (true) {
      auto row = (*moves)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      if ((*moves)->column_int(0) != static_cast<std::int64_t>(game.moves.size())) {
        (*moves)->reset();
        return make_error("database '" + db_->path() + "': game " + game.id +
                          " has a gap in its move list at ply " +
                          std::to_string(game.moves.size()));
      }
      game.moves.emplace_back((*moves)->column_text(1));
    }
    (*moves)->reset();
  }
  return result;
}

Result<std::string> GameStore::max_game_id() {
  std::lock_guard lock(db_mutex_);
  auto statement = sql::Statement::prepare(*db_, "SELECT MAX(id) FROM games");
  if (!statement) return make_error(statement.error());
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  return std::string(*row ? (*statement)->column_text(0) : "");
}

void GameStore::save_player(const StoredPlayer& player) {
  enqueue([player](Statements& db) {
    return db.run(
        "INSERT OR REPLACE INTO players(id, name, token_hash, created_at) VALUES(?,?,?,?)",
        [&](sql::Statement& s) {
          s.bind_text(1, std::string_view(player.id));
          s.bind_text(2, std::string_view(player.name));
          s.bind_text(3, std::string_view(player.token_hash));
          s.bind(4, unix_seconds());
        });
  });
}

void GameStore::save_game(const StoredGame& game) {
  enqueue([game](Statements& db) -> Result<bool> {
    auto inserted = db.run(
        "INSERT INTO games(id, game, model, seat0, seat1, status, winner, reason, "
        "created_at) VALUES(?,?,?,?,?,?,-1,'',?)",
        [&](sql::Statement& s) {
          s.bind_text(1, std::string_view(game.id));
          s.bind_text(2, std::string_view(game.game));
          s.bind_text(3, std::string_view(game.model));
          s.bind_text(4, game.seats[0]);
          s.bind_text(5, game.seats[1]);
          s.bind_text(6, std::string_view(game.status));
          s.bind(7, unix_seconds());
        });
    if (!inserted) return inserted;
    for (std::size_t ply = 0; ply < game.moves.size(); ++ply) {
      auto added = db.run("INSERT INTO game_moves(game_id, ply, move) VALUES(?,?,?)",
                          [&](sql::Statement& s) {
                            s.bind_text(1, std::string_view(game.id));
                            s.bind(2, static_cast<std::int64_t>(ply));
                            s.bind_text(3, std::string_view(game.moves[ply]));
                          });
      if (!added) return added;
    }
    return true;
  });
}

void GameStore::set_seat(const std::string& game_id, int seat, const std::string& value) {
  enqueue([=](Statements& db) {
    return db.run(seat == 0 ? "UPDATE games SET seat0 = ? WHERE id = ?"
                            : "UPDATE games SET seat1 = ? WHERE id = ?",
                  [&](sql::Statement& s) {
                    s.bind_text(1, value);
                    s.bind_text(2, std::string_view(game_id));
                  });
  });
}

void GameStore::add_move(const std::string& game_id, int ply, const std::string& move) {
  enqueue([=](Statements& db) {
    return db.run("INSERT INTO game_moves(game_id, ply, move) VALUES(?,?,?)",
                  [&](sql::Statement& s) {
                    s.bind_text(1, std::string_view(game_id));
                    s.bind(2, static_cast<std::int64_t>(ply));
                    s.bind_text(3, std::string_view(move));
                  });
  });
}

void GameStore::finish_game(const std::string& game_id, const std::string& status, int winner,
                            const std::string& reason) {
  enqueue([=](Statements& db) {
    return db.run(
        "UPDATE games SET status = ?, winner = ?, reason = ?, finished_at = ? WHERE id = ?",
        [&](sql::Statement& s) {
          s.bind_text(1, std::string_view(status));
          s.bind(2, static_cast<std::int64_t>(winner));
          s.bind_text(3, reason);
          s.bind(4, unix_seconds());
          s.bind_text(5, std::string_view(game_id));
        });
  });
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

void GameStore::writer_loop() {
  while (true) {
    std::deque<Write> batch;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty() && stopping_) return;
      // Group commit: the writes of the next few milliseconds join this
      // transaction. A commit costs page writes to the WAL whatever it holds,
      // so under load this turns thousands of tiny commits a second into a
      // hundred; when idle the first write waits at most kCommitInterval.
      wake_.wait_until(lock, last_commit_ + kCommitInterval,
                       [&] { return stopping_ || flush_wanted_; });
      flush_wanted_ = false;
      batch.swap(queue_);
      last_commit_ = std::chrono::steady_clock::now();
    }
    std::string failure;
    {
      std::lock_guard db_lock(db_mutex_);
      auto transaction = sql::Transaction::begin(*db_);
      if (!transaction) failure = transaction.error();
      for (Write& write : batch) {
        if (!transaction) break;
        if (auto ok = write(*statements_); !ok && failure.empty()) failure = ok.error();
      }
      if (failure.empty()) {
        if (auto committed = (*transaction)->commit(); !committed) failure = committed.error();
      }
    }
    std::lock_guard lock(mutex_);
    if (!failure.empty() && failures_++ == 0) {
      std::cerr << "tabula serve: cannot write game records: " << failure << "\n";
    }
    written_ += batch.size();
    done_.notify_all();
  }
}

}  // namespace tabula::server
