// The tournament director (docs/protocol.md, "Tournaments"): creates, starts
// and cancels bot tournaments, pairs their rounds (engine/pairing.h), starts
// their games through the lobby up to the tournament's concurrency, records
// every result, keeps the standings (engine/standings.h) and sends them to
// subscribers, and rates the bots across tournaments with Glicko-2.
//
// Everything it owns lives on one thread of its own (a WorkQueue of one):
// requests from sessions and game ends from the lobby are posted to it, so the
// director needs no lock, and it never runs under a lobby lock. What it writes
// goes through the GameStore's queue, in order with the game records; a game's
// start and its result are written in the same transaction as its slot in
// tournament_games, so after a crash each pairing has exactly one game per
// slot: resumed from its moves by the lobby, or started if it never was.
#pragma once

#include <memory>

#include "engine/result.h"
#include "server/lobby.h"

namespace tabula::server {

class Tournaments final : public TournamentHost {
 public:
  // `lobby` and `store` (null: nothing is kept) must outlive the director.
  Tournaments(Lobby& lobby, GameStore* store);
  ~Tournaments() override;
  Tournaments(const Tournaments&) = delete;
  Tournaments& operator=(const Tournaments&) = delete;

  // Loads every tournament from the store; call before the lobby restores its
  // games (their ends may arrive at once). Returns how many are running.
  Result<int> restore();
  // Goes on with the running tournaments: call after the lobby restored its games.
  void resume();
  // Starts no more games (the server is shutting down).
  void stop();

  void handle(const std::shared_ptr<Client>& client, const protocol::Request& request,
              bool admin) override;
  void game_over(GameOver over) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tabula::server
