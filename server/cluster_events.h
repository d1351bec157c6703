// What the instances of one Tabula say to each other over the database
// (docs/deploy.md): pure encoding and decoding, no I/O.
//
// - A game's state (channel kEventsChannel): after every change its owner
//   publishes the whole game, written in the transaction of the change, so an
//   instance that hears it may show it, and one that missed some (its
//   connection lost) catches up by reading the game. Each is the game as it
//   is, not a difference: hearing one twice, or late, does no harm.
// - A request forwarded to a game's owner, the frames the owner sends back to
//   the client on the instance it came through, and that client's goodbye
//   (channel direct_channel(instance)).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "engine/result.h"
#include "server/protocol.h"
#include "store/records.h"

namespace tabula::server::cluster {

inline constexpr const char* kEventsChannel = "tabula_events";
// Which bots are connected where (tournament games need to know who is away).
inline constexpr const char* kPresenceChannel = "tabula_presence";
// An instance's own channel: "tabula_to_" and its name.
std::string direct_channel(std::string_view instance);
// PostgreSQL caps a channel's name at 63 bytes: names longer than this are refused.
inline constexpr std::size_t kMaxInstanceName = 48;
// Empty, too long, or with a character outside [A-Za-z0-9._:-]: why, else "".
std::string instance_name_problem(std::string_view name);

// A connection on the instance a request came through.
struct Origin {
  std::string instance;
  std::uint64_t client = 0;
  friend bool operator==(const Origin&, const Origin&) = default;
};

struct GameEvent {
  std::string game_id;
  std::string game;                  // registry name
  std::string owner;                 // the instance that runs it
  std::array<std::string, 2> seats;  // "" open, kAiSeat, or a player id
  std::array<std::string, 2> names;  // the seats' players' names
  std::string model;
  std::string start;
  std::string tournament;
  std::optional<store::TournamentSlot> slot;
  store::StoredClock clock;
  std::vector<std::string> moves;
  std::vector<std::int64_t> move_ms;                // timed games: each move's time
  std::vector<std::optional<std::int64_t>> bot_ms;  // and the bot's own word
  std::string position;
  store::GameStatus status = store::GameStatus::kOngoing;
  int winner = -1;
  std::string reason;
  std::optional<protocol::ClockView> clock_view;
  std::optional<protocol::AiInfo> ai;
  // The connection whose request made this change (it has had its reply).
  std::optional<Origin> requester;
  bool created = false;  // the game's first event
  // Too long for one NOTIFY (a game of hundreds of moves): sent without its
  // moves, and read from the database by who hears it.
  bool partial = false;
};

// A request for the owner of a game (move, resign, join), or for the
// tournament director (`frame`: a tournament request as the client sent it).
struct Forward {
  Origin from;
  std::string player_id, player_name;
  protocol::Request request;
  std::string frame;
  bool admin = false;
};
struct Reply {  // a frame for a client of this instance
  std::uint64_t client = 0;
  std::string frame;
  protocol::RequestId answers;  // the forwarded request's id
};
struct Goodbye {  // a client of `from` has gone
  Origin from;
};
// `instance` has clients of the game (watchers, seated players): its owner
// announces every change of it from now on, not only its start, seats and end.
struct Interest {
  std::string instance;
  std::string game_id;
};
using Direct = std::variant<Forward, Reply, Goodbye, Interest>;

// A bot connected to `instance` (on), gone from it (off), or a new instance
// asking every other to say which bots it has (who).
struct Presence {
  enum class Kind { kOn, kOff, kWho } kind = Kind::kOn;
  std::string instance;
  std::string player_id, player_name;
};
std::string encode(const Presence& presence);
Result<Presence> decode_presence(std::string_view text);

std::string encode(const GameEvent& event);
// Several announcements in one NOTIFY (a JSON array of them), as the writer
// sends those of one transaction; decode_events takes one or an array.
Result<std::vector<GameEvent>> decode_events(std::string_view text);
std::string encode(const Direct& message);
Result<GameEvent> decode_event(std::string_view text);
Result<Direct> decode_direct(std::string_view text);

}  // namespace tabula::server::cluster
