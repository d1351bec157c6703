// The instances of one Tabula over one database (docs/deploy.md): their
// heartbeats, the ongoing games each owns, and the hand-over of a dead one's
// games. Times are the database's clock (milliseconds), the one clock every
// instance agrees on.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "store/backend.h"

namespace tabula::store {

struct InstanceRow {
  std::string name;
  std::int64_t heartbeat_ms = 0;  // the database's clock at its last heartbeat
  std::int64_t started_ms = 0;
  bool director = false;  // it runs the tournament director
};

class ClusterRepository {
 public:
  explicit ClusterRepository(Connection& connection) : db_(connection) {}

  // The database's clock now, in unix milliseconds.
  Result<std::int64_t> now_ms();
  // Says `name` is alive (its row made on the first call); returns the
  // database's clock then.
  // The row of `name`: its number (0 to `numbers` - 1), the one it has or
  // the lowest free, made unique by the table's key (two instances starting
  // at once: one gets the next).
  Result<int> register_instance(std::string_view name, std::int64_t started_ms, int numbers);
  // Renews the row `register_instance` made (an error if it has gone: taken
  // for dead, then it registers again).
  Result<std::int64_t> heartbeat(std::string_view name, std::int64_t started_ms, bool director);
  // The tournament director runs where this session-long advisory lock is
  // held: true if this connection holds it now (PostgreSQL; SQLite: always).
  Result<bool> try_director_lock();
  // Every instance on record, with `now_ms` the database's clock when read.
  Result<std::vector<InstanceRow>> instances(std::int64_t* now_ms);
  // Gives `to` every ongoing game of `from` if `from`'s heartbeat is still
  // older than `stale_before_ms` (checked in the same statement, so of two
  // instances taking over at once one gets the games, the other none), and
  // forgets `from`; the ids of the games taken. `from` "" (a single server's
  // games) has no row and is always taken.
  Result<std::vector<std::string>> take_over(std::string_view from, std::string_view to,
                                             std::int64_t stale_before_ms);
  // Whether the process of instance `name` has gone: its serve lock
  // (store/serve_lock.h) is free. If so this connection holds it until
  // release_instance(name), so that the instance cannot start again while its
  // games are being taken. (SQLite: false.)
  Result<bool> instance_has_gone(std::string_view name);
  Result<Unit> release_instance(std::string_view name);
  // The ongoing games `owner` owns by the database.
  Result<std::vector<std::string>> owned_games(std::string_view owner);
  // An instance that stops gracefully says so: its row goes.
  Result<Unit> forget(std::string_view name);
  // PostgreSQL's NOTIFY (delivered when the transaction commits); SQLite has
  // one server and nobody to tell: nothing.
  Result<Unit> notify(std::string_view channel, std::string_view payload);

 private:
  Connection& db_;
};

}  // namespace tabula::store
