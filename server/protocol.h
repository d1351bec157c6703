// Protocol v1: the one JSON codec for the server's messages (docs/protocol.md
// is the full description). Text frames, one JSON object per frame, each with a
// "type". A request may carry "id" (a number or a string), echoed in its direct
// reply. Parsing never throws: a bad frame becomes an ErrorReply naming what is
// wrong. Unknown fields are ignored so that clients and servers can grow.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "store/backend.h"
#include "store/records.h"

namespace tabula::server::protocol {

inline constexpr int kVersion = 1;

enum class ErrorCode {
  kBadJson,        // the frame is not JSON
  kBadMessage,     // not an object, or a field missing / of the wrong type / out of range
  kUnknownType,    // "type" names no request
  kUnknownGame,    // "game" names no registered game
  kNotFound,       // no game with this "game_id" (or no such model)
  kIllegalMove,    // the move is not legal in the position
  kNotYourTurn,    // the player's opponent is to move (or its seat is still open)
  kGameOver,       // the game has ended
  kUnauthorized,   // not allowed: no hello yet, a bad token, not a player of the game
  kTooLarge,       // the frame is over the size limit (the connection is then closed)
  kRateLimited,    // too many messages per second (a flood closes the connection)
  kGameFull,       // join: the game has no open seat
  kTooManyGames,   // new_game/join: the connection's player has the most games allowed
  kBadPosition,    // analyze/new_game: the position text does not parse
  kAlreadyExists,  // create_tournament: the name is taken
  kWrongStatus,    // start/cancel_tournament: not in a status that allows it
  kUnavailable,    // the database is away: hello with an unknown token; new_game with the
                   // server's queue of records full
  kBusy,           // the server's pool for slow requests is full: try again shortly
};
std::string_view code_name(ErrorCode code);

// "id" of a request as its JSON text ("7", "\"abc\""), empty when absent.
using RequestId = std::string;

struct Hello {
  int protocol = kVersion;
  std::string name;
  std::optional<std::string> token;
};
struct NewGame {
  std::string game;
  std::string opponent = "ai";  // ai | human
  std::string side = "first";   // first | second | random
  std::string model;            // "" = the server's default for the game
  std::string position;         // the start position's text; "" = the game's own
};
struct MoveRequest {
  std::string game_id;
  std::string move;
  std::optional<std::int64_t> ms;  // the time the mover says it spent (bots)
};
struct Resign {
  std::string game_id;
};
struct Watch {
  std::string game_id;
};
struct Join {
  std::string game_id;
};
struct ListGames {};
struct Analyze {
  std::string game;
  std::string position;  // "" = the start position
  std::string model;
};

// subscribe / unsubscribe: a tournament's updates, or the lobby's game list.
struct Subscribe {
  std::string tournament;    // "" with lobby, tournaments or training
  bool lobby = false;        // the open and running games (game_list)
  bool tournaments = false;  // the list of tournaments (tournament_list)
  bool training = false;     // the trainings as they run (training)
  bool on = true;            // false: unsubscribe
};

// A tournament game's clock: a limit per move, and/or a Fischer clock.
struct ClockSpec {
  std::int64_t move_ms = 0;       // 0: no per-move limit
  std::int64_t base_ms = 0;       // 0: no clock
  std::int64_t increment_ms = 0;  // added after each move (with a clock)
  bool timed() const { return move_ms > 0 || base_ms > 0; }
};

struct CreateTournament {
  std::string name;
  std::string game;
  store::TournamentFormat format = store::TournamentFormat::kRoundRobin;
  std::vector<std::string> entrants;
  int rounds = 1;
  int games_per_pair = 2;
  ClockSpec clock;  // move_time_ms is clock.move_ms
  int concurrency = 4;
  // "ballots", "start", or "" when `positions` lists the openings; unset: the
  // game's default ("ballots" for checkers, "start" otherwise).
  std::optional<std::string> openings;
  std::vector<std::string> positions;
  std::uint64_t seed = 1;
};
// start_tournament, cancel_tournament, tournament, export_tournament: by name.
struct TournamentRequest {
  enum class Kind { kStart, kCancel, kGet, kExport } kind = Kind::kGet;
  std::string name;
  // tournament only: the ratings fixed so that this entrant has this rating
  // (instead of a field mean of 0).
  struct Anchor {
    std::string name;
    double rating = 0;
  };
  std::optional<Anchor> anchor;
};
struct ListTournaments {};

using RequestBody =
    std::variant<Hello, NewGame, MoveRequest, Resign, Watch, Join, ListGames, Analyze, Subscribe,
                 CreateTournament, TournamentRequest, ListTournaments>;

struct Request {
  RequestId id;
  RequestBody body;
  // The frame as it came, kept only by an instance of a server of several
  // (a tournament request is forwarded to the director as it is).
  std::string frame;
};

struct ErrorReply {
  ErrorCode code;
  std::string message;
  RequestId id;
};

// One frame's text to a request, or the error to send back.
std::variant<Request, ErrorReply> parse_request(std::string_view frame);
// The same without the fast path for `move` requests (protocol.cc): what
// parse_request must always agree with (protocol_test compares the two).
std::variant<Request, ErrorReply> parse_request_through_dom(std::string_view frame);

// ---- server -> client ----

struct AiInfo {
  std::string source;  // q_table | learned | search | endgame_db
  std::string agent;   // the agent or model that chose the move
};

// A seat as clients see it: a player's name, "AI", or open (nullopt).
using SeatView = std::optional<std::string>;

// The clock in a state: the mover's time for this move, each seat's clock.
struct ClockView {
  std::int64_t move_ms = 0;
  std::optional<std::array<std::int64_t, 2>> left_ms;
};

struct StateView {
  std::string game_id;
  std::string game;
  std::string position;
  int to_move = -1;  // -1 once the game is over
  std::vector<std::string> legal_moves;
  std::vector<std::string> moves;
  store::GameStatus status = store::GameStatus::kOngoing;
  int winner = -1;     // -1: null
  std::string reason;  // "": null
  std::vector<SeatView> players;
  std::optional<AiInfo> ai;  // set when the last move was the AI's
  std::string tournament;    // "" outside tournaments
  int round = 0;
  std::string start;  // the start position when not the game's own
  std::optional<ClockView> clock;
};

struct GameSummary {
  std::string game_id;
  std::string game;
  std::string status;  // open (a seat is free) | ongoing
  std::vector<SeatView> players;
  int moves = 0;
};

struct MoveAnalysis {
  std::string move;
  double q = 0.0;
  std::int64_t visits = 0;
};

struct Analysis {
  std::string game;
  std::string position;
  std::vector<MoveAnalysis> moves;
  std::string best;
  std::string source;  // q_table | learned | solver | endgame_db
  std::string model;
};

struct WelcomeView {
  std::string player, name, token;
  std::vector<std::string> games;
  bool bot = false, admin = false;
};
std::string welcome(const WelcomeView& welcome, const RequestId& id);
// {"type":"ok"}: the reply to requests that have nothing else to say.
std::string ok(const RequestId& id);
std::string game_started(const StateView& state, int you, bool resumed, const RequestId& id);
std::string state(const StateView& state, const RequestId& id);
std::string game_list(const std::vector<GameSummary>& games, const RequestId& id);
std::string analysis(const Analysis& analysis, const RequestId& id);
std::string error(ErrorCode code, const std::string& message, const RequestId& id);

// ---- tournaments (docs/protocol.md, "Tournaments") ----

struct TournamentGameView {
  std::string game_id;  // "" before it starts
  std::array<std::string, 2> players;
  std::string opening;  // the opening's moves or position, "" from the start
  store::SlotStatus status = store::SlotStatus::kPending;
  int winner = -1;
  std::string reason;
  int moves = 0;
};
struct PairingView {
  std::string a, b;  // b "" for a bye
  std::vector<TournamentGameView> games;
};
struct RoundView {
  int round = 0;
  std::vector<PairingView> pairings;
};
struct StandingView {
  int rank = 0;
  std::string name;
  int games = 0, wins = 0, draws = 0, losses = 0;
  double points = 0, rating = 0, rating_error = 0;
};
struct PairView {
  std::string a, b;
  int wins = 0, draws = 0, losses = 0;
  std::optional<double> elo, elo_error;  // null when not finite (docs/tournaments.md)
  double los = 0.5;
};
struct RunningGameView {
  std::string game_id;
  int round = 0;
  std::array<std::string, 2> players;
  int moves = 0;
};
struct TournamentView {
  std::string name, game;
  store::TournamentFormat format = store::TournamentFormat::kRoundRobin;
  store::TournamentStatus status = store::TournamentStatus::kCreated;
  std::vector<std::string> entrants;
  int rounds = 1, games_per_pair = 2, concurrency = 1;
  ClockSpec clock;
  std::string openings;  // ballots | start | custom
  std::uint64_t seed = 1;
  std::string created_at, started_at, finished_at;  // ISO 8601 UTC, "" null
  int round = 0, rounds_total = 0, games_played = 0, games_total = 0;
  std::vector<StandingView> standings;
  std::vector<PairView> pairs;
  std::vector<std::pair<std::string, int>> reasons;  // "null" for on the board
  std::vector<RoundView> schedule;
  std::vector<RunningGameView> running;
};
struct TournamentSummary {
  std::string name, game;
  store::TournamentFormat format = store::TournamentFormat::kRoundRobin;
  store::TournamentStatus status = store::TournamentStatus::kCreated;
  std::string created_at;
  int entrants = 0, games_played = 0, games_total = 0;
};
struct ExportedGame {
  std::string game_id;
  int round = 0, pairing = 0, index = 0;
  std::array<std::string, 2> players;
  std::string start, opening;
  std::vector<std::string> moves;
  std::vector<std::int64_t> move_ms;
  std::vector<std::optional<std::int64_t>> bot_ms;
  store::SlotStatus status = store::SlotStatus::kAborted;
  int winner = -1;
  std::string reason;
  std::string started_at, finished_at;
};

// A training as it runs (docs/protocol.md, "Training"), from its trainer's
// live row (store/training_live.h) and the model's checkpoints.
enum class TrainingState { kRunning, kStalled, kFinished, kInterrupted };
std::string_view training_state_name(TrainingState state);
struct TrainingCurvePoint {
  std::int64_t games = 0;
  // A value model's checkpoint: its score against each fixed opponent.
  std::vector<std::pair<std::string, double>> scores;
  // A Q-table's checkpoint: the mean outcome of its window, and epsilon.
  std::optional<double> mean_outcome, epsilon;
};
struct TrainingView {
  std::string model, game;
  bool value_model = false;  // an n-tuple network ("ntuple"), else a Q-table ("table")
  bool distributed = false;  // a learner with workers, else one process
  TrainingState state = TrainingState::kRunning;
  std::int64_t games = 0, target = 0;
  double games_per_second = 0;
  std::int64_t weights_version = 0, workers = 0;
  std::int64_t started_at = 0;  // unix seconds
  std::vector<TrainingCurvePoint> curve;
};
std::string training(const std::vector<TrainingView>& runs, const RequestId& id);

std::string tournament(const TournamentView& view, const RequestId& id);
std::string tournament_list(const std::vector<TournamentSummary>& list, const RequestId& id);
std::string tournament_export(const std::string& name, const std::string& game,
                              const std::vector<ExportedGame>& games, const RequestId& id);
// The result text of a finished game: "1-0", "0-1", "1/2-1/2", or "*".
std::string result_text(store::SlotStatus status, int winner);

// HTTP: GET /api/games (registered games as (name, description) pairs, and the
// open and running games) and GET /healthz.
std::string api_games(const std::vector<std::pair<std::string, std::string>>& games,
                      const std::vector<GameSummary>& active);
struct Health {
  std::int64_t connections = 0;
  std::int64_t ongoing_games = 0;
  // The store's state (nullopt without one): "status" is "degraded" while the
  // database is unreachable (games in progress go on, their records queued);
  // its memory_bytes is what SQLite holds on the heap (its page caches above
  // all), so that a soak can tell the server's memory from the cache's.
  std::optional<store::StoreHealth> database;
  // The HTTP answers kept in memory (static files, traces) and their bytes.
  std::int64_t http_cache_entries = 0;
  std::int64_t http_cache_bytes = 0;
  std::int64_t http_cache_hits = 0;    // answers served from the cache
  std::int64_t http_cache_misses = 0;  // answers computed (then kept if they fit)
  // Which instance answered (a server of several, docs/deploy.md; a single
  // server is an instance of one), the games it runs, whether it runs the
  // tournament director; and what it knows of the others (nullopt: alone).
  std::string instance;
  std::int64_t owned_games = 0;
  bool director = true;
  struct Cluster {
    std::int64_t instances_alive = 0;
    bool connected = false;
    std::int64_t events_heard = 0, forwarded = 0, adopted = 0;
  };
  std::optional<Cluster> cluster;
};
std::string health(const Health& health);
inline std::string error(const ErrorReply& reply) {
  return error(reply.code, reply.message, reply.id);
}

}  // namespace tabula::server::protocol
