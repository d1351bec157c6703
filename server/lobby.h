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
//
// Tournament games (docs/protocol.md, "Tournaments") are games like the others
// with three more rules, kept in lobby_tournament.cc: the server's clock
// (server/move_clock.h), an illegal move loses, and a seat whose player has been
// gone longer than the grace period loses. The tournament director
// (server/tournaments.h) starts them and hears of their ends through
// TournamentHost; the lobby never calls it under a game's mutex except to post.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/result.h"
#include "server/accounts.h"
#include "server/ai.h"
#include "server/cluster_events.h"
#include "server/move_clock.h"
#include "server/protocol.h"
#include "server/work_queue.h"
#include "store/game_store.h"
#include "store/records.h"

namespace tabula::server {

using store::GameStatus;
using store::GameStore;
using store::kAiSeat;
using store::StoredClock;
using store::StoredGame;
using store::TournamentSlot;

// A message's text as a frame that many clients may share.
inline std::shared_ptr<const std::string> frame(std::string text) {
  return std::make_shared<const std::string>(std::move(text));
}

class TrainingFeed;

// One connection as the lobby sees it.
class Client {
 public:
  virtual ~Client() = default;
  // Queues a frame for sending. Thread-safe, never blocks, never does I/O.
  virtual void send(std::shared_ptr<const std::string> frame) = 0;
  // The player this connection speaks for ("" before hello). Read and written
  // only by the lobby while it handles this connection's own requests.
  std::string player_id;
  // A request forwarded from another instance (server/cluster.h) is answered
  // through a client that stands for the connection there: its origin.
  virtual const cluster::Origin* origin() const { return nullptr; }
};

// The other instances of a server of several (server/cluster.h), as the
// lobby sees them. Every call only queues: it may come under a game's mutex.
class ClusterLink {
 public:
  virtual ~ClusterLink() = default;
  virtual const std::string& instance() const = 0;
  // The owner changed a game: every instance hears of it once the writes
  // queued so far are committed.
  // `event`: cluster::encode(GameEvent); `soon`: a client elsewhere waits for it.
  virtual void publish(std::string event, bool soon) = 0;
  // Sends `request` of `client` (speaking for `player_id`, `player_name`) to
  // the game's owner, whose answers come back to `client`; false when the
  // owner is not alive (the caller answers unavailable).
  virtual bool forward(const std::string& owner, const std::shared_ptr<Client>& client,
                       const std::string& player_name, const protocol::Request& request) = 0;
  // This instance's number among those of its database (0 to 63), unique
  // while it lives: the last bits of the game ids it makes.
  virtual int number() const = 0;
  // The connection of this instance a forwarded request came from, or null.
  virtual std::shared_ptr<Client> local_client(std::uint64_t number) = 0;
  // Whether this instance may act as the owner of its games: false when other
  // instances were alive and it has not renewed its lease for most of it.
  virtual bool lease_valid() const = 0;
  // Tells `owner` that this instance has clients of `game_id`.
  virtual void interested(const std::string& owner, const std::string& game_id) = 0;
  // Whether the tournament director runs on this instance.
  virtual bool director() const = 0;
  // Sends a tournament request (request.frame) to the director's instance;
  // false if no instance holds the director now.
  virtual bool forward_to_director(const std::shared_ptr<Client>& client,
                                   const std::string& player_name, bool admin,
                                   const protocol::Request& request) = 0;
  // A bot has connected to this instance, or its connection here has gone.
  virtual void bot_present(const std::string& player_id, const std::string& name, bool on) = 0;
  // A connection of this instance has closed.
  virtual void client_gone(const Client& client) = 0;
};

struct LobbyOptions {
  int max_games_per_player = 16;   // ongoing games one player may sit in at once
  int finished_games_kept = 1024;  // finished games still answered (game_over, watch)
  double disconnect_grace = 5.0;   // seconds a tournament player may be away
  AiOptions ai;
  // The AI's searches: threads of their own, at a lower OS priority (nice).
  int ai_threads = 1;
  int ai_nice = 10;
};

// A tournament game for the lobby to start.
struct TournamentGameSpec {
  TournamentSlot slot;
  std::string tournament;              // its name, shown in the game's frames
  std::string game;                    // registry name
  std::array<std::string, 2> players;  // the bots' player ids, seat 0 first
  std::string start;                   // start position text, "" for the game's own
  StoredClock clock;
  std::int64_t started_at = 0;  // unix seconds, as the director records it
};

// How a tournament game ended, for the director.
struct GameOver {
  std::string game_id;
  TournamentSlot slot;
  GameStatus status = GameStatus::kAborted;  // win, draw or aborted
  int winner = -1;
  std::string reason;
  // The record, for exports: moves from the start position, each move's time
  // by the server's clock and by the bot's own word.
  std::vector<std::string> moves;
  std::vector<std::int64_t> move_ms;
  std::vector<std::optional<std::int64_t>> bot_ms;
  std::int64_t finished_at = 0;  // unix seconds, as the database stores it
};

// The tournament director as the lobby sees it (server/tournaments.h): it
// answers the tournament requests and hears of every tournament game's end.
// Both calls only queue work: they may come under a game's mutex.
class TournamentHost {
 public:
  virtual ~TournamentHost() = default;
  virtual void handle(const std::shared_ptr<Client>& client, const protocol::Request& request,
                      bool admin) = 0;
  virtual void game_over(GameOver over) = 0;
};

struct LobbyStats {
  std::int64_t players = 0;
  std::int64_t games = 0;  // in memory: ongoing and recently finished
  std::int64_t ongoing = 0;
};

class Lobby {
 public:
  // Instances of one server over a database at most (their numbers are the
  // last bits of game ids: see next_game_number).
  static constexpr std::uint64_t kIdStride = 64;
  // `store` (may be null: nothing is persisted) must outlive the lobby.
  Lobby(LobbyOptions options, GameStore* store);
  ~Lobby();

  // Loads players and unfinished games from the store; returns how many games.
  Result<int> restore();
  // Loads each hosted game's default AI (its model, or its search), so that
  // no first game waits for a model to load. A game whose AI cannot be made
  // is logged and left to fail when asked for.
  void load_default_ais();

  // Answers one request of `client`.
  void handle(const std::shared_ptr<Client>& client, const protocol::Request& request);
  // True when handling `request` may wait or take long (read the store, load
  // a model, visit every game, search): the session then hands it to the work
  // pool rather than serve it on an I/O thread. Itself cheap and non-blocking.
  bool needs_worker(const protocol::Request& request);
  // Whether `token` is a player's resume token (or a bot's or admin's); may
  // read the store.
  bool knows_token(const std::string& token);
  // `client`'s connection has closed (its session calls this once).
  void disconnected(const std::shared_ptr<Client>& client);
  // The server is shutting down: nobody is counted as away from here on, and
  // no clock or grace period runs out.
  void stop() { stopping_ = true; }

  // --- a server of several instances (server/cluster.h, docs/deploy.md) ---
  // Set before restore(); `cluster` must outlive the lobby's use of it.
  void set_cluster(ClusterLink* cluster) { cluster_ = cluster; }
  // Another instance's game changed: the copy kept here (a mirror, which
  // forwards moves to the owner) follows, and this instance's clients of it
  // hear of it.
  void apply_event(const cluster::GameEvent& event);
  // These games are this instance's now (their owner is gone): read from the
  // database, they go on here from their last committed move.
  void adopt(const std::vector<std::string>& game_ids);
  // A player that said hello to another instance, for its forwarded requests
  // (an admin's or a bot's role goes with them).
  void know_player(const std::string& id, const std::string& name, Role role = Role::kPlayer);
  // Where bots are connected, as the other instances say: a tournament seat
  // whose bot is connected to any instance is not away.
  void presence(const cluster::Presence& presence);
  // The bots connected to this instance (for a new instance's "who").
  std::vector<std::pair<std::string, std::string>> local_bots();
  // An instance has gone: the bots it had are away (their grace starts).
  void instance_gone(const std::string& instance);
  // Ongoing games this instance runs.
  int owned_games();
  // The database says this instance owns only `owned_ids` (it was taken for
  // gone): the others it ran become mirrors of their new owners'.
  void keep_only(const std::vector<std::string>& owned_ids);
  // Another instance has clients of a game this one runs: it hears of every
  // change from now on.
  void interest(const std::string& instance, const std::string& game_id);
  // This instance may have missed announcements (its listening connection
  // was lost): every mirror is read again from the database, where each
  // committed move is, by ply.
  void catch_up();

  // --- for the tournament director (server/tournaments.h) ---
  void set_tournament_host(TournamentHost* host) { tournaments_ = host; }
  // The trainings as they run (server/training_feed.h), for `subscribe`
  // "training"; without one the subscription sees no trainings.
  void set_training_feed(TrainingFeed* feed) { training_ = feed; }
  GameStore* store() const { return store_; }
  // The player id of the bot called `name` (read from the store the first time).
  Result<std::string> bot_player(const std::string& name);
  // Starts a tournament game and sends it to both bots; returns its id.
  Result<std::string> start_tournament_game(const TournamentGameSpec& spec);
  // Ends an unfinished game without a result: aborted, `reason`.
  void abort_game(const std::string& game_id, const std::string& reason);
  // Moves played so far in a game in memory, -1 if there is none.
  int moves_played(const std::string& game_id);
  const DynGame* rules(const std::string& name) const;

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
  void subscribe_lobby(const std::shared_ptr<Client>& client, bool on,
                       const protocol::RequestId& id);
  void subscribe_training(const std::shared_ptr<Client>& client, bool on,
                          const protocol::RequestId& id);
  // game_started, unasked, to each seat's connection here (a tournament game
  // started, or a game this instance adopted: `resumed`).
  void tell_seats_started(const Game& game, bool resumed);
  // Hands a tournament request to the director, saying whether the client is an admin.
  void to_tournaments(const std::shared_ptr<Client>& client, const protocol::Request& request);
  // hello with a token the lobby does not know: a bot or admin made by the
  // command line (server/accounts.h), or null; `unreachable` says the
  // database could not be asked.
  std::shared_ptr<Player> account_player(const std::string& token_hash, bool* unreachable);
  // A bot's or admin's account is checked against the store at every hello,
  // so a removed bot is refused at once; false if it is gone.
  bool account_still_valid(const Player& player, const std::string& token_hash);

  // Game ids: "g" and 16 hex digits of the creation time in milliseconds and a
  // sequence number, its last 6 bits the instance's number (kIdStride: up to
  // 64 instances of one server, 64 new games a millisecond each). They sort by creation, so the
  // game tables grow at their end: random ids dirtied an index page per game, and each group commit
  // wrote every one of them to the WAL. Ids need not be secret (anyone may
  // watch a game); moving in one takes the player's seat.
  std::uint64_t next_game_number();
  static std::string game_id(std::uint64_t number);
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
  void finish(Game& game, GameStatus status, int winner, const std::string& reason);
  // The rules ended the game: its result and their reason.
  void finish_by_rules(Game& game);
  // Tournament games (lobby_tournament.cc), with the game's mutex held:
  // the mover's turn clock starts (if it is here) and a timer is armed for it.
  void start_turn(const std::shared_ptr<Game>& game);
  // The running turn loses on time at `when`, unless the move comes first.
  void arm_turn_timer(const std::shared_ptr<Game>& game,
                      std::chrono::steady_clock::time_point when);
  // A timed move arrived: false if it came too late (the game is then lost).
  bool clock_move(Game& game, int seat, std::optional<std::int64_t> bot_ms);
  // Arms the grace timer of a seat whose player is away.
  void arm_grace(const std::shared_ptr<Game>& game, int seat);
  // The player in `seat` came back: its turn resumes.
  void seat_returned(const std::shared_ptr<Game>& game, int seat);
  // The lobby's game list changed: subscribers get it (coalesced).
  void lobby_changed();
  void publish_lobby();
  // Another instance owns `game`: this is its copy.
  bool is_mirror(const Game& game) const;
  // A request on a mirror goes to the owner; true if it was (or was answered).
  template <class Body>
  bool forwarded(const std::shared_ptr<Client>& client, const Game& game, const Body& body,
                 const protocol::RequestId& id);
  void forward_request(const std::shared_ptr<Client>& client, const Game& game,
                       const protocol::Request& request);
  // Tells the other instances how `game` is now (its owner does, after a change).
  // Every change goes to the instances interested in the game; its start,
  // seat changes and end (and `force`: a new owner) to all.
  void announce(Game& game, const Client* requester, bool created = false, bool force = false);
  // Before a mirror takes `event`, its watchers are shown the positions of
  // the moves between (with its mutex held).
  void show_moves_between(Game& game, const cluster::GameEvent& event);
  // A mirror of a game this instance has clients of: the owner is told (once).
  void note_interest(Game& game);
  // The mirror of `stored` (a game another instance runs) made again from
  // its record; true if it differs from the one kept here (with its mutex
  // not held).
  bool refresh_mirror(const StoredGame& stored);
  // A game from its stored record, its moves replayed (restore, adopt);
  // null after logging why it cannot be.
  std::shared_ptr<Game> rebuild(const StoredGame& stored);
  // What a restored or adopted game does first (with its mutex held).
  void resume_game(const std::shared_ptr<Game>& game);
  // A seat's player is here again, or away now: its owned tournament games'
  // clocks and grace periods follow (mutex_ not held).
  void seat_presence_changed(const std::shared_ptr<Player>& player, bool here);
  // The player `id` (a stub named `name` when it is new here).
  std::shared_ptr<Player> player_or_stub(const std::string& id, const std::string& name);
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
  // The (game, model) pairs of ais_, for needs_worker: ai_mutex_ is held while
  // a model loads, and an I/O thread must not wait for that.
  std::mutex ai_index_mutex_;
  std::set<std::pair<std::string, std::string>> ais_loaded_;
  std::unordered_map<std::string, std::string> bots_by_name_;  // bot name -> player id
  std::atomic<TournamentHost*> tournaments_{nullptr};
  std::atomic<TrainingFeed*> training_{nullptr};
  ClusterLink* cluster_ = nullptr;
  std::atomic<bool> stopping_{false};
  // Lobby subscribers and the coalescing of their updates (mutex_).
  std::vector<std::weak_ptr<Client>> lobby_watchers_;
  bool lobby_publish_queued_ = false;
  std::chrono::steady_clock::time_point last_lobby_publish_{};
  // Clocks, grace periods and coalesced updates fall due here.
  WorkQueue timers_{1};
  // Last member, so it is destroyed (its workers joined) before what jobs use.
  WorkQueue ai_jobs_;
};

}  // namespace tabula::server
