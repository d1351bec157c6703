// The server's records as the store keeps them: plain structs of the rows of
// players, games, game_moves, tournaments, tournament_entrants,
// tournament_games and bot_ratings, and the enums of their states, which are
// text only in SQL (here) and in the protocol (server/protocol.cc). The lobby
// and the tournament director convert between these and their working state,
// so the store needs nothing from server/.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tabula::store {

// Who a players row is: a person (made by the server at hello), a bot or an
// admin (made on the command line), or a bot whose token was taken away.
enum class Role { kPlayer, kBot, kAdmin, kRemoved };
// A game: in progress, or how it ended.
enum class GameStatus { kOngoing, kWin, kDraw, kAborted };
// A game of a tournament's schedule.
enum class SlotStatus { kPending, kOngoing, kWin, kDraw, kAborted, kBye };
enum class TournamentStatus { kCreated, kRunning, kFinished, kCancelled };
enum class TournamentFormat { kRoundRobin, kGauntlet, kSwiss };

std::string_view name_of(Role role);                // player, bot, admin, removed
std::string_view name_of(GameStatus status);        // ongoing, win, draw, aborted
std::string_view name_of(SlotStatus status);        // pending, ongoing, win, draw, aborted, bye
std::string_view name_of(TournamentStatus status);  // created, running, finished, cancelled
std::string_view name_of(TournamentFormat format);  // round_robin, gauntlet, swiss
// The text back; nullopt for text that names none.
std::optional<Role> parse_role(std::string_view text);
std::optional<GameStatus> parse_game_status(std::string_view text);
std::optional<SlotStatus> parse_slot_status(std::string_view text);
std::optional<TournamentStatus> parse_tournament_status(std::string_view text);
std::optional<TournamentFormat> parse_tournament_format(std::string_view text);

// A finished game's status as its tournament slot records it.
SlotStatus slot_status_of(GameStatus status);

// A row of players.
struct Account {
  std::string id;  // "p…" players, "b…" bots, "a…" admins
  std::string name;
  std::string token_hash;  // SHA-256 of the token, hex
  Role role = Role::kPlayer;
  std::int64_t created_at = 0;  // unix seconds; 0: when it is written
};

// A bot's Glicko-2 rating across tournaments (bot_ratings).
struct BotRating {
  double rating = 1500, deviation = 350, volatility = 0.06;
  int tournaments = 0;
};

struct BotListing {
  Account account;
  std::optional<BotRating> rating;
};

// A seat: empty = open, kAiSeat = the server's AI, else a player id.
inline constexpr const char* kAiSeat = "@ai";

// Where a tournament game sits in its tournament (a row of tournament_games).
struct TournamentSlot {
  std::int64_t tournament = 0;  // tournaments.id
  int round = 0, pairing = 0, index = 0;
  friend bool operator==(const TournamentSlot&, const TournamentSlot&) = default;
};

// A timed game's clock (docs/protocol.md, `state`): 0 = none.
struct StoredClock {
  std::int64_t move_ms = 0, base_ms = 0, increment_ms = 0;
};

// A row of games with its moves.
struct StoredGame {
  std::string id;
  std::string game;   // registry name
  std::string model;  // the AI's model name ("" = default)
  std::array<std::string, 2> seats;
  GameStatus status = GameStatus::kOngoing;
  int winner = -1;  // -1: none
  std::string reason;
  std::vector<std::string> moves;  // in the game's text notation
  // Tournament games:
  std::optional<TournamentSlot> slot;
  std::string tournament_name;  // read with the game (from tournaments), never written
  std::string start;            // the start position's text, "" for the game's own
  StoredClock clock;
  std::vector<std::int64_t> move_ms;  // each move's time by the server's clock (0: untimed)
  std::int64_t created_at = 0;        // unix seconds; 0: when it is written
  // The `tabula serve` instance that runs it ("" for a single server's games).
  std::string owner;
};

// A move as game_moves keeps it: under (game, ply), written once.
struct StoredMove {
  std::string game_id;
  int ply = 0;
  std::string move;
  std::optional<std::int64_t> ms;      // the mover's time by the server's clock
  std::optional<std::int64_t> bot_ms;  // what the mover said it spent
};

// A row of tournaments with its entrants.
struct TournamentRecord {
  struct Entrant {
    std::string name, player;  // the bot's name and players.id
  };
  std::int64_t id = 0;
  std::string name, game;
  TournamentFormat format = TournamentFormat::kRoundRobin;
  std::string config;  // JSON: the create_tournament settings
  TournamentStatus status = TournamentStatus::kCreated;
  std::int64_t created_at = 0, started_at = 0, finished_at = 0;  // unix seconds, 0: not yet
  std::vector<Entrant> entrants;
};

// A row of tournament_games, with its game's record once finished (exports).
struct SlotRecord {
  int round = 0, pairing = 0, index = 0;
  int first = 0, second = -1;  // entrants in seats 0 and 1; second -1 for a bye
  int opening = -1;
  std::string game_id;
  SlotStatus status = SlotStatus::kPending;
  int winner = -1;
  std::string reason;
  std::int64_t started_at = 0, finished_at = 0;  // the game's times, 0: not yet
  std::vector<std::string> moves;
  std::vector<std::int64_t> move_ms;
  std::vector<std::optional<std::int64_t>> bot_ms;
};

// One tournament as the store has it.
struct StoredTournament {
  TournamentRecord record;
  std::vector<SlotRecord> slots;  // by round, pairing, index
};

}  // namespace tabula::store
