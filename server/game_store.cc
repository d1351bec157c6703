#include "server/game_store.h"
#include "server/unix_time.h"

#include <algorithm>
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
  created_at INTEGER NOT NULL,
  role TEXT NOT NULL DEFAULT 'player'  -- player, bot, admin; removed (a bot taken away)
);
-- A bot is found by its name (tournament entrants), so bot names are unique.
CREATE UNIQUE INDEX IF NOT EXISTS players_bot_names ON players(name) WHERE role = 'bot';
CREATE TABLE IF NOT EXISTS games (
  id TEXT PRIMARY KEY,
  game TEXT NOT NULL,
  model TEXT NOT NULL DEFAULT '',
  seat0 TEXT NOT NULL,  -- '' open, '@ai' the server's AI, else a players.id
  seat1 TEXT NOT NULL,
  status TEXT NOT NULL,  -- ongoing, win, draw, aborted
  winner INTEGER NOT NULL DEFAULT -1,  -- seat, -1 none
  reason TEXT NOT NULL DEFAULT '',
  created_at INTEGER NOT NULL,  -- unix seconds
  finished_at INTEGER,
  tournament INTEGER NOT NULL DEFAULT 0,  -- tournaments.id, 0 for a game outside one
  round INTEGER NOT NULL DEFAULT 0,
  start TEXT NOT NULL DEFAULT '',  -- the start position's text, '' for the game's own
  clock_move_ms INTEGER NOT NULL DEFAULT 0,  -- timed games (0: no limit)
  clock_base_ms INTEGER NOT NULL DEFAULT 0,
  clock_increment_ms INTEGER NOT NULL DEFAULT 0
);
-- Only unfinished games are indexed: they are what a restart loads, and a
-- finished game then costs the index a delete, not a delete and an insert.
CREATE INDEX IF NOT EXISTS games_ongoing ON games(created_at, id) WHERE status = 'ongoing';
-- WITHOUT ROWID: the key is the table, one B-tree insert per move, not two.
CREATE TABLE IF NOT EXISTS game_moves (
  game_id TEXT NOT NULL REFERENCES games(id),
  ply INTEGER NOT NULL,
  move TEXT NOT NULL,
  ms INTEGER,      -- the mover's time by the server's clock (timed games)
  bot_ms INTEGER,  -- the time the mover said it spent ("ms" of the move request)
  PRIMARY KEY (game_id, ply)
) WITHOUT ROWID;
-- Bot tournaments (server/tournaments.h). `config` is the create_tournament
-- request's settings as JSON (docs/protocol.md, "Tournaments").
CREATE TABLE IF NOT EXISTS tournaments (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  game TEXT NOT NULL,
  format TEXT NOT NULL,
  config TEXT NOT NULL,
  status TEXT NOT NULL,  -- created, running, finished, cancelled
  created_at INTEGER NOT NULL,
  started_at INTEGER,
  finished_at INTEGER
);
CREATE TABLE IF NOT EXISTS tournament_entrants (
  tournament INTEGER NOT NULL REFERENCES tournaments(id),
  entrant INTEGER NOT NULL,  -- 0, 1, ... in the order given
  player TEXT NOT NULL,      -- players.id of the bot
  name TEXT NOT NULL,
  PRIMARY KEY (tournament, entrant)
) WITHOUT ROWID;
-- One row per game of every pairing made so far (a Swiss round's rows appear
-- when it is paired; a bye is a row with second = -1). `game` is set when the
-- game starts, in the same transaction as its games row; `status` and `winner`
-- when it ends, in the same transaction as the game's result.
CREATE TABLE IF NOT EXISTS tournament_games (
  tournament INTEGER NOT NULL REFERENCES tournaments(id),
  round INTEGER NOT NULL,     -- from 1
  pairing INTEGER NOT NULL,   -- within the round
  game_index INTEGER NOT NULL,
  first INTEGER NOT NULL,     -- entrant in seat 0
  second INTEGER NOT NULL,    -- entrant in seat 1, -1 for a bye
  opening INTEGER NOT NULL,   -- index into the tournament's openings, -1 none
  game TEXT,                  -- games.id once started
  status TEXT NOT NULL DEFAULT 'pending',  -- pending, ongoing, win, draw, aborted, bye
  winner INTEGER NOT NULL DEFAULT -1,      -- seat
  reason TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (tournament, round, pairing, game_index)
) WITHOUT ROWID;
-- Glicko-2 ratings of bots across tournaments (one rating period a tournament).
CREATE TABLE IF NOT EXISTS bot_ratings (
  player TEXT PRIMARY KEY,
  rating REAL NOT NULL,
  deviation REAL NOT NULL,
  volatility REAL NOT NULL,
  tournaments INTEGER NOT NULL,
  updated_at INTEGER NOT NULL
);
)sql";

// The columns `table` has now (none if it does not exist).
Result<std::vector<std::string>> columns_of(sql::Database& db, const std::string& table) {
  auto statement = sql::Statement::prepare(db, "SELECT name FROM pragma_table_info(?)");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, table);
  std::vector<std::string> columns;
  while (true) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    columns.emplace_back((*statement)->column_text(0));
  }
  return columns;
}

// Files written by earlier servers are brought to kSchema on open, in one
// transaction: the first kept game_moves as a rowid table and indexed every
// game by status (the old table is set aside, kSchema creates the new one, the
// moves are copied across); the columns for bots and tournaments came later
// (added with their defaults, so old rows read as before).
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
  struct AddedColumn {
    const char* table;
    const char* column;
    const char* definition;
  };
  static constexpr AddedColumn kAdded[] = {
      {"players", "role", "TEXT NOT NULL DEFAULT 'player'"},
      {"games", "tournament", "INTEGER NOT NULL DEFAULT 0"},
      {"games", "round", "INTEGER NOT NULL DEFAULT 0"},
      {"games", "start", "TEXT NOT NULL DEFAULT ''"},
      {"games", "clock_move_ms", "INTEGER NOT NULL DEFAULT 0"},
      {"games", "clock_base_ms", "INTEGER NOT NULL DEFAULT 0"},
      {"games", "clock_increment_ms", "INTEGER NOT NULL DEFAULT 0"},
      {"game_moves", "ms", "INTEGER"},
      {"game_moves", "bot_ms", "INTEGER"},
  };
  std::vector<std::string> steps;
  if (old_moves) steps.push_back("ALTER TABLE game_moves RENAME TO game_moves_old");
  for (const AddedColumn& added : kAdded) {
    if (old_moves && std::string_view(added.table) == "game_moves") continue;  // made anew
    auto columns = columns_of(db, added.table);
    if (!columns) return make_error(columns.error());
    if (columns->empty()) continue;  // a new file: kSchema makes the table whole
    if (std::find(columns->begin(), columns->end(), added.column) != columns->end()) continue;
    steps.push_back(std::string("ALTER TABLE ") + added.table + " ADD COLUMN " + added.column +
                    " " + added.definition);
  }
  steps.push_back("DROP INDEX IF EXISTS games_by_status");
  steps.push_back(kSchema);
  if (old_moves) {
    steps.push_back(
        "INSERT INTO game_moves(game_id, ply, move) SELECT game_id, ply, move FROM "
        "game_moves_old; DROP TABLE game_moves_old");
  }
  auto transaction = sql::Transaction::begin(db);
  if (!transaction) return make_error(transaction.error());
  for (const std::string& step : steps) {
    if (auto done = db.exec(step); !done) return make_error(done.error());
  }
  if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  return true;
}

// How long the writer gathers writes into one transaction (see writer_loop).
constexpr auto kCommitInterval = std::chrono::milliseconds(10);

}  // namespace

Result<bool> GameStore::Statements::run(const char* text,
                                        const std::function<void(sql::Statement&)>& bind) {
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

Result<std::unique_ptr<Store>> open_server_database(const std::string& path) {
  // The learner's store opens (or creates) the file and checks it is Tabula's;
  // the server's tables live beside its own.
  auto store = Store::open(path, sql::Database::Access::kWrite);
  if (!store) return make_error(store.error());
  if (auto ok = migrate((*store)->database()); !ok) {
    return make_error("database '" + path + "': " + ok.error());
  }
  return store;
}

Result<std::unique_ptr<GameStore>> GameStore::open(const std::string& path) {
  auto store = open_server_database(path);
  if (!store) return make_error(store.error());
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
  auto statement = sql::Statement::prepare(*db_, "SELECT id, name, token_hash, role FROM players");
  if (!statement) return make_error(statement.error());
  std::vector<StoredPlayer> players;
  while (true) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    const auto& row_of = **statement;
    players.push_back({std::string(row_of.column_text(0)), std::string(row_of.column_text(1)),
                       std::string(row_of.column_text(2)), std::string(row_of.column_text(3))});
  }
  return players;
}

Result<std::vector<StoredGame>> GameStore::load_unfinished_games() {
  std::lock_guard lock(db_mutex_);
  auto games = sql::Statement::prepare(
      *db_,
      "SELECT g.id, g.game, g.model, g.seat0, g.seat1, g.start, g.clock_move_ms, "
      "g.clock_base_ms, g.clock_increment_ms, t.id, t.name, s.round, s.pairing, s.game_index "
      "FROM games g LEFT JOIN tournaments t ON t.id = g.tournament AND g.tournament != 0 "
      "LEFT JOIN tournament_games s ON s.tournament = t.id AND s.game = g.id "
      "WHERE g.status = 'ongoing' ORDER BY g.created_at, g.id");
  if (!games) return make_error(games.error());
  auto moves = sql::Statement::prepare(
      *db_, "SELECT ply, move, ms FROM game_moves WHERE game_id = ? ORDER BY ply");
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
    game.start = row_of.column_text(5);
    game.clock = {row_of.column_int(6), row_of.column_int(7), row_of.column_int(8)};
    if (row_of.column_int(9) != 0) {
      game.slot = TournamentSlot{row_of.column_int(9), static_cast<int>(row_of.column_int(11)),
                                 static_cast<int>(row_of.column_int(12)),
                                 static_cast<int>(row_of.column_int(13))};
      game.tournament_name = row_of.column_text(10);
    }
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
      game.move_ms.push_back((*moves)->column_int(2));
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
        "created_at, tournament, round, start, clock_move_ms, clock_base_ms, "
        "clock_increment_ms) VALUES(?,?,?,?,?,?,-1,'',?,?,?,?,?,?,?)",
        [&](sql::Statement& s) {
          s.bind_text(1, std::string_view(game.id));
          s.bind_text(2, std::string_view(game.game));
          s.bind_text(3, std::string_view(game.model));
          s.bind_text(4, game.seats[0]);
          s.bind_text(5, game.seats[1]);
          s.bind_text(6, std::string_view(game.status));
          s.bind(7, game.created_at > 0 ? game.created_at : unix_seconds());
          s.bind(8, game.slot ? game.slot->tournament : std::int64_t{0});
          s.bind(9, static_cast<std::int64_t>(game.slot ? game.slot->round : 0));
          s.bind_text(10, std::string_view(game.start));
          s.bind(11, game.clock.move_ms);
          s.bind(12, game.clock.base_ms);
          s.bind(13, game.clock.increment_ms);
        });
    if (!inserted) return inserted;
    if (game.slot) {
      auto marked = db.run(
          "UPDATE tournament_games SET game = ?, status = 'ongoing' WHERE tournament = ? AND "
          "round = ? AND pairing = ? AND game_index = ?",
          [&](sql::Statement& s) {
            s.bind_text(1, std::string_view(game.id));
            s.bind(2, game.slot->tournament);
            s.bind(3, static_cast<std::int64_t>(game.slot->round));
            s.bind(4, static_cast<std::int64_t>(game.slot->pairing));
            s.bind(5, static_cast<std::int64_t>(game.slot->index));
          });
      if (!marked) return marked;
    }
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

void GameStore::add_move(const std::string& game_id, int ply, const std::string& move,
                         std::optional<std::int64_t> ms, std::optional<std::int64_t> bot_ms) {
  enqueue([=](Statements& db) {
    return db.run("INSERT INTO game_moves(game_id, ply, move, ms, bot_ms) VALUES(?,?,?,?,?)",
                  [&](sql::Statement& s) {
                    s.bind_text(1, std::string_view(game_id));
                    s.bind(2, static_cast<std::int64_t>(ply));
                    s.bind_text(3, std::string_view(move));
                    ms ? s.bind(4, *ms) : s.bind_null(4);
                    bot_ms ? s.bind(5, *bot_ms) : s.bind_null(5);
                  });
  });
}

void GameStore::finish_game(const std::string& game_id, const std::string& status, int winner,
                            const std::string& reason, const std::optional<TournamentSlot>& slot,
                            std::int64_t finished_at) {
  enqueue([=](Statements& db) -> Result<bool> {
    auto finished =
        db.run("UPDATE games SET status = ?, winner = ?, reason = ?, finished_at = ? WHERE id = ?",
               [&](sql::Statement& s) {
                 s.bind_text(1, std::string_view(status));
                 s.bind(2, static_cast<std::int64_t>(winner));
                 s.bind_text(3, reason);
                 s.bind(4, finished_at > 0 ? finished_at : unix_seconds());
                 s.bind_text(5, std::string_view(game_id));
               });
    if (!finished || !slot) return finished;
    return db.run(
        "UPDATE tournament_games SET status = ?, winner = ?, reason = ? WHERE tournament = ? AND "
        "round = ? AND pairing = ? AND game_index = ?",
        [&](sql::Statement& s) {
          s.bind_text(1, std::string_view(status));
          s.bind(2, static_cast<std::int64_t>(winner));
          s.bind_text(3, reason);
          s.bind(4, slot->tournament);
          s.bind(5, static_cast<std::int64_t>(slot->round));
          s.bind(6, static_cast<std::int64_t>(slot->pairing));
          s.bind(7, static_cast<std::int64_t>(slot->index));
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
