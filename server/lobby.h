// The lobby: the one owner of the server's shared state (players, games,
// spectators) and the game API the WebSocket sessions call. A session parses a
// frame, passes the request to handle(), and the lobby answers through
// Client::send: the direct reply (with the request's "id") and the `state`
// broadcasts to both players and every spectator. No rules or learning logic
// lives in the session; no I/O happens here (send only queues a frame).
//
// Locking: mutex_ guards the maps (players, games) and each game has its own
// mutex, so a slow AI move (a search with a time bound) holds up only its own
// game. Order: a game's mutex may be held while taking mutex_, never the
// reverse. Frames for a game are queued under the game's mutex, so every client
// sees a game's states in order.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/result.h"
#include "server/ai.h"
#include "server/protocol.h"
#include "server/work_queue.h"

namespace tabula::server {

class GameStore;

// One connection as the lobby sees it.
class Client {
 public:
  virtual ~Client() = default;
  // Queues a frame for sending. Thread-safe, never blocks, never does I/O.
  virtual void send(std::shared_ptr<const std::string> frame) = 0;
  // The player this connection speaks for ("" before hello). Read and written
  // only by the lobby while it handles this connection's own requests.
  std::string player_id;
};

struct LobbyOptions {
  int max_games_per_player = 16;   // ongoing games one player may sit in at once
  int finished_games_kept = 1024;  // finished games still answered (game_over, watch)
  AiOptions ai;
};

struct LobbyStats {
  std::int64_t players = 0;
  std::int64_t games = 0;  // in memory: ongoing and recently finished
  std::int64_t ongoing = 0;
};

class Lobby {
 public:
  // `store` (may be null: nothing is persisted) must outlive the lobby.
  Lobby(LobbyOptions options, GameStore* store);
  ~Lobby();

  // Loads players and unfinished games from the store; returns how many games.
  Result<int> restore();

  // Answers one request of `client`.
  void handle(const std::shared_ptr<Client>& client, const protocol::Request& request);

  // Open and running games (list_games, GET /api/games).
  std::vector<protocol::GameSummary> list_games();
  // Registered games the server can host (two players), in registry order.
  const std::vector<std::string>& playable_games() const { return playable_; }
  LobbyStats stats();

 private:
  struct Player;
  struct Game;
  using Outbox =
      std::vector<std::pair<std::shared_ptr<Client>, std::shared_ptr<const std::string>>>;

  void hello(const std::shared_ptr<Client>& client, const protocol::Hello& hello,
             const protocol::RequestId& id);
  void new_game(const std::shared_ptr<Client>& client, const protocol::NewGame& request,
                const protocol::RequestId& id);
  void move(const std::shared_ptr<Client>& client, const protocol::MoveRequest& request,
            const protocol::RequestId& id);
  void resign(const std::shared_ptr<Client>& client, const protocol::Resign& request,
              const protocol::RequestId& id);
  void watch(const std::shared_ptr<Client>& client, const protocol::Watch& request,
             const protocol::RequestId& id);
  void join(const std::shared_ptr<Client>& client, const protocol::Join& request,
            const protocol::RequestId& id);
  void analyze(const std::shared_ptr<Client>& client, const protocol::Analyze& request,
               const protocol::RequestId& id);

  // Game ids: "g" and 16 hex digits of the creation time in milliseconds and a
  // sequence number. They sort by creation, so the game tables grow at their
  // end: random ids dirtied an index page per game, and each group commit
  // wrote every one of them to the WAL. Ids need not be secret (anyone may
  // watch a game); moving in one takes the player's seat.
  std::uint64_t next_game_number();
  static std::string game_id(std::uint64_t number);
  const DynGame* rules(const std::string& name) const;
  Result<std::shared_ptr<Ai>> ai_for(const DynGame& rules, const std::string& model);
  std::shared_ptr<Game> find_game(const std::string& game_id);
  // The game, or null after answering not_found to `request`.
  std::shared_ptr<Game> require_game(const std::shared_ptr<Client>& client,
                                     const std::string& game_id, const char* request,
                                     const protocol::RequestId& id);
  std::shared_ptr<Player> find_player(const std::string& player_id);

  // With the game's mutex held:
  protocol::StateView view(const Game& game);
  std::string apply_move(Game& game, Move move);  // returns the move's text
  // Plays the AI's moves while it is to move: at once when it answers from its
  // table, or as a job on ai_jobs_ when it must search (the move is applied when
  // the search ends, unless the game moved on meanwhile, e.g. a resignation).
  void play_ai_moves(const std::shared_ptr<Game>& game);
  void finish(Game& game, const std::string& status, int winner, const std::string& reason);
  // Sends the game's state to its players and spectators; `requester` (if any)
  // gets the copy with the request's id instead.
  void broadcast(Game& game, Client* requester = nullptr, const protocol::RequestId& id = {},
                 const Client* skip = nullptr);

  LobbyOptions options_;
  GameStore* store_;
  const std::uint64_t rng_seed_;  // each game's dice: this and its number
  std::atomic<std::uint64_t> last_game_number_{0};
  std::map<std::string, std::unique_ptr<DynGame>, std::less<>> rules_;
  std::vector<std::string> playable_;

  std::mutex mutex_;
  std::unordered_map<std::string, std::shared_ptr<Player>> players_;        // by id
  std::unordered_map<std::string, std::string> players_by_token_;           // token hash -> id
  std::unordered_map<std::string, std::shared_ptr<Game>> games_;            // by id
  std::deque<std::string> finished_;                                        // oldest first
  std::map<std::pair<std::string, std::string>, std::shared_ptr<Ai>> ais_;  // (game, model)
  std::mutex ai_mutex_;  // creating an Ai loads a model: kept off mutex_
  // Last member, so it is destroyed (its workers joined) before what jobs use.
  WorkQueue ai_jobs_{std::max(1u, std::thread::hardware_concurrency())};
};

}  // namespace tabula::server
