// tournaments, tournament_entrants, tournament_games: the bot tournaments the
// director (server/tournaments.h) runs, in records of their own
// (store/records.h), so the store knows nothing of the director. A game's
// start and its result reach its slot through GameRepository, in the same
// transaction as the game's own row. Writes can be run again (see games.h).
#pragma once

#include <span>
#include <vector>

#include "store/backend.h"
#include "store/records.h"

namespace tabula::store {

class TournamentRepository {
 public:
  explicit TournamentRepository(Connection& connection) : db_(connection) {}

  // A new tournament and its entrants.
  Result<Unit> insert(const TournamentRecord& tournament);
  Result<Unit> set_status(std::int64_t id, TournamentStatus status, std::int64_t started_at,
                          std::int64_t finished_at);
  // Marks the tournament finished; false if it was already (a repeated write).
  Result<bool> finish(std::int64_t id, std::int64_t finished_at);
  // The slots of a round just paired (status pending, or bye).
  Result<Unit> insert_slots(std::int64_t tournament, std::span<const SlotRecord> slots);
  // Every tournament with its slots, each finished game's record with them.
  Result<std::vector<StoredTournament>> load_all();

 private:
  Connection& db_;
};

}  // namespace tabula::store
