// The lobby's players and games (server/lobby.h), shared by the files of the
// lobby (lobby.cc, lobby_tournament.cc) and nothing else.
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "server/lobby.h"

namespace tabula::server {

struct Lobby::Player {
  std::string id;
  std::string name;
  std::string token_hash;
  Role role = Role::kPlayer;
  std::weak_ptr<Client> client;  // the connection that speaks for the player now
  int active_games = 0;
  // Since when no connection speaks for the player (none yet after a restart);
  // every departure and return bumps the generation, so a grace timer armed
  // for one absence does not fire for the next.
  std::optional<std::chrono::steady_clock::time_point> away_since;
  std::uint64_t away_generation = 0;
  // A server of several: the other instances this bot is connected to.
  std::set<std::string> elsewhere;
};

struct Lobby::Game {
  std::mutex mutex;
  std::string id;
  const DynGame* rules = nullptr;
  std::unique_ptr<DynState> state;
  std::vector<std::string> moves;
  std::array<std::string, 2> seats;  // "" open, kAiSeat, or a player id
  // The player in each seat that has one, found once when the seat is taken:
  // every state names the seats and goes to their connections.
  std::array<std::shared_ptr<Player>, 2> players;
  std::shared_ptr<Ai> ai;
  std::string model;
  GameStatus status = GameStatus::kOngoing;
  int winner = -1;
  std::string reason;
  std::vector<std::weak_ptr<Client>> watchers;
  std::optional<protocol::AiInfo> last_ai;
  bool ai_searching = false;  // a search for the AI's move is queued or running
  Rng rng;
  // Tournament games (lobby_tournament.cc): the slot, the clock, each move's
  // time (server's and the bot's own), and the start position.
  std::optional<TournamentSlot> slot;
  std::string tournament;
  std::string start;
  MoveClock clock;
  std::vector<std::int64_t> move_ms;
  std::vector<std::optional<std::int64_t>> bot_ms;
  // A server of several: the instance that runs the game; where that is
  // another, this is a mirror that shows the owner's clock as it said.
  std::string owner;
  std::optional<protocol::ClockView> mirrored_clock;
  // The owner's: the instances with clients of this game (they hear of every
  // change; the others of its start, seats and end), and the seats as last
  // announced. A mirror's: whether the owner has been told of this one's.
  std::set<std::string> interested;
  std::array<std::string, 2> announced_seats;
  bool interest_sent = false;

  bool over() const { return status != GameStatus::kOngoing; }
  bool in_tournament() const { return slot.has_value(); }
  int seat_of(const std::string& player_id) const {
    for (int seat = 0; seat < 2; ++seat)
      if (seats[seat] == player_id) return seat;
    return -1;
  }
  bool has_open_seat() const { return seats[0].empty() || seats[1].empty(); }
  // A player's name is fixed when the player is made, so no lock is needed.
  std::string seat_name(int seat) const {
    if (seats[seat].empty()) return "(open)";
    if (seats[seat] == kAiSeat) return "AI";
    return players[seat] ? players[seat]->name : seats[seat];
  }
};

}  // namespace tabula::server
