// games and game_moves: every game the server hosts, and its moves under a
// unique (game, ply) key. Every write here can be run again with the same
// effect (a new game or a move that is already there is left as it is), so a
// batch whose commit was cut off by a lost connection is simply written again:
// nothing is lost and nothing is written twice.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "store/backend.h"
#include "store/records.h"

namespace tabula::store {

class GameRepository {
 public:
  explicit GameRepository(Connection& connection) : db_(connection) {}

  // Games still ongoing, with their moves in order (a restart's games).
  Result<std::vector<StoredGame>> load_unfinished();
  // One game with its moves, finished or not (another server's game, taken
  // over or caught up with); nullopt if there is none.
  Result<std::optional<StoredGame>> load_game(std::string_view game_id);
  // The greatest game id, finished games included ("" if none).
  Result<std::string> max_game_id();
  // Every move of a game, by ply.
  Result<std::vector<StoredMove>> load_moves(std::string_view game_id);

  // A new game with its moves so far; a tournament game's slot is marked
  // started by the same call (the caller's transaction holds both).
  Result<Unit> insert_game(const StoredGame& game);
  Result<Unit> set_seat(std::string_view game_id, int seat, std::string_view player);
  // The result; a tournament game's slot gets it too.
  Result<Unit> finish_game(std::string_view game_id, GameStatus status, int winner,
                           std::string_view reason, const std::optional<TournamentSlot>& slot,
                           std::int64_t finished_at);
  // Moves in one bulk write; a (game, ply) already there keeps what it has.
  Result<Unit> add_moves(std::span<const StoredMove> moves);

 private:
  // Games matching `condition` (SQL on `g`, at most one `?`: `parameter`).
  Result<std::vector<StoredGame>> load_where(std::string_view condition,
                                             std::string_view parameter);
  Connection& db_;
};

}  // namespace tabula::store
