// The lobby's rules for tournament games (docs/protocol.md, "Tournaments"):
// starting them for the director, the server's clock, the disconnect grace
// period; and the lobby and training subscriptions. The rest of the lobby is
// lobby.cc.
#include <algorithm>

#include "server/lobby.h"
#include "server/lobby_state.h"
#include "server/log.h"
#include "server/training_feed.h"

namespace tabula::server {

using protocol::ErrorCode;
using SteadyClock = std::chrono::steady_clock;

Result<std::string> Lobby::start_tournament_game(const TournamentGameSpec& spec) {
  const DynGame* game_rules = rules(spec.game);
  if (!game_rules) return make_error("unknown game '" + spec.game + "'");
  auto game = std::make_shared<Game>();
  const std::uint64_t number = next_game_number();
  game->id = game_id(number);
  game->rng = Rng(rng_seed_ + number);
  game->rules = game_rules;
  if (spec.start.empty()) {
    game->state = game_rules->initial_state();
  } else {
    auto start = game_rules->parse_state(spec.start);
    if (!start) return make_error("opening: " + start.error());
    game->state = std::move(start).value();
    game->start = spec.start;
  }
  if (game_rules->is_terminal(*game->state)) {
    return make_error("opening '" + spec.start + "' is a finished game");
  }
  game->seats = spec.players;
  game->slot = spec.slot;
  game->tournament = spec.tournament;
  game->clock = MoveClock(spec.clock);
  if (cluster_) game->owner = cluster_->instance();
  std::lock_guard game_lock(game->mutex);  // before the game is visible to others
  {
    std::lock_guard lock(mutex_);
    for (int seat = 0; seat < 2; ++seat) {
      const auto it = players_.find(spec.players[seat]);
      if (it == players_.end()) return make_error("no player " + spec.players[seat]);
      game->players[seat] = it->second;
    }
    for (const auto& player : game->players) ++player->active_games;
    games_[game->id] = game;
  }
  if (store_) {
    StoredGame stored;
    stored.id = game->id;
    stored.game = spec.game;
    stored.seats = game->seats;
    stored.slot = spec.slot;
    stored.start = spec.start;
    stored.clock = spec.clock;
    stored.created_at = spec.started_at;
    stored.owner = game->owner;
    store_->save_game(stored);
  }
  log_line("game " + game->id + " " + spec.game + " (" + spec.tournament + " round " +
           std::to_string(spec.slot.round) + ") started: " + game->seat_name(0) + " vs " +
           game->seat_name(1));
  start_turn(game);
  // Both seats get the game unasked (the bots need not be watching for it).
  tell_seats_started(*game, /*resumed=*/false);
  // A seat whose player is away has what is left of its grace period; when both
  // are past it, the one away longer loses.
  std::array<std::optional<SteadyClock::time_point>, 2> away;
  {
    std::lock_guard lock(mutex_);
    for (int seat = 0; seat < 2; ++seat) away[seat] = game->players[seat]->away_since;
  }
  if (away[0] && away[1]) {
    const int first_gone = *away[0] <= *away[1] ? 0 : 1;
    arm_grace(game, first_gone);
    arm_grace(game, 1 - first_gone);
  } else {
    for (int seat = 0; seat < 2; ++seat) arm_grace(game, seat);
  }
  announce(*game, nullptr, true);
  lobby_changed();
  return game->id;
}

void Lobby::abort_game(const std::string& game_id, const std::string& reason) {
  auto game = find_game(game_id);
  if (!game) return;
  std::lock_guard game_lock(game->mutex);
  if (game->over()) return;
  finish(*game, GameStatus::kAborted, -1, reason);
  broadcast(*game);
}

int Lobby::moves_played(const std::string& game_id) {
  auto game = find_game(game_id);
  if (!game) return -1;
  std::lock_guard game_lock(game->mutex);
  return static_cast<int>(game->moves.size());
}

void Lobby::start_turn(const std::shared_ptr<Game>& game) {
  if (!game->clock.timed() || game->over()) return;
  const int seat = game->rules->current_player(*game->state);
  const auto now = SteadyClock::now();
  game->clock.start(seat, now);
  bool here;
  {
    std::lock_guard lock(mutex_);
    here = game->players[seat] && !game->players[seat]->away_since;
  }
  if (!here) {
    game->clock.pause(now);  // the grace period runs instead; the turn starts on return
    return;
  }
  arm_turn_timer(game, game->clock.deadline());
}

void Lobby::arm_turn_timer(const std::shared_ptr<Game>& game, SteadyClock::time_point when) {
  const std::uint64_t generation = game->clock.generation();
  std::weak_ptr<Game> weak = game;
  timers_.post_at(when, [this, weak, generation] {
    auto game = weak.lock();
    if (!game || stopping_) return;
    std::lock_guard game_lock(game->mutex);
    if (game->over() || game->clock.generation() != generation) return;  // moved in time
    const auto now = SteadyClock::now();
    if (game->clock.remaining_ms(now) >= 0) {
      // A move at exactly the allowance is in time; the clock counts whole
      // milliseconds, so look again one later.
      arm_turn_timer(game, now + std::chrono::milliseconds(1));
      return;
    }
    const int mover = game->clock.seat();
    game->clock.finish_turn(now);
    finish(*game, GameStatus::kWin, 1 - mover, "timeout");
    broadcast(*game);
  });
}

bool Lobby::clock_move(Game& game, int seat, std::optional<std::int64_t> bot_ms) {
  if (!game.clock.timed()) return true;
  const auto time = game.clock.finish_turn(SteadyClock::now());
  if (!time.in_time) {
    finish(game, GameStatus::kWin, 1 - seat, "timeout");
    return false;
  }
  game.move_ms.push_back(time.ms);
  game.bot_ms.push_back(bot_ms);
  return true;
}

void Lobby::arm_grace(const std::shared_ptr<Game>& game, int seat) {
  if (game->over() || !game->in_tournament()) return;
  std::shared_ptr<Player> player;
  std::uint64_t generation = 0;
  SteadyClock::time_point away_since;
  {
    std::lock_guard lock(mutex_);
    player = game->players[seat];
    if (!player || !player->away_since) return;
    generation = player->away_generation;
    away_since = *player->away_since;
  }
  const auto grace = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(options_.disconnect_grace));
  const auto forfeit = [this, seat](Game& game) {
    if (game.clock.running()) game.clock.pause(SteadyClock::now());
    log_line("game " + game.id + ": " + game.seat_name(seat) + " is gone, forfeits");
    finish(game, GameStatus::kWin, 1 - seat, "disconnect");
    broadcast(game);
  };
  if (SteadyClock::now() >= away_since + grace) {
    forfeit(*game);
    return;
  }
  std::weak_ptr<Game> weak = game;
  timers_.post_at(away_since + grace, [this, weak, player, generation, forfeit] {
    auto game = weak.lock();
    if (!game || stopping_) return;
    std::lock_guard game_lock(game->mutex);
    if (game->over()) return;
    {
      std::lock_guard lock(mutex_);
      if (player->away_generation != generation) return;  // it came back meanwhile
    }
    forfeit(*game);
  });
}

void Lobby::seat_returned(const std::shared_ptr<Game>& game, int seat) {
  if (game->over() || !game->clock.timed() || game->clock.running()) return;
  if (game->rules->current_player(*game->state) != seat) return;
  start_turn(game);  // resumes with the time the mover had left
}

void Lobby::disconnected(const std::shared_ptr<Client>& client) {
  if (stopping_) return;
  if (cluster_) cluster_->client_gone(*client);
  std::shared_ptr<Player> player;
  std::vector<std::shared_ptr<Game>> games;
  {
    std::lock_guard lock(mutex_);
    std::erase_if(lobby_watchers_, [&](const auto& weak) {
      auto watcher = weak.lock();
      return !watcher || watcher == client;
    });
    if (client->player_id.empty()) return;
    const auto it = players_.find(client->player_id);
    if (it == players_.end()) return;
    player = it->second;
    const auto current = player->client.lock();
    if (current && current != client) return;  // a newer connection speaks for it
    player->client.reset();
    if (cluster_ && player->role == Role::kBot) {
      cluster_->bot_present(player->id, player->name, false);
    }
    if (!player->elsewhere.empty()) return;  // connected to another instance
    player->away_since = SteadyClock::now();
    ++player->away_generation;
    for (const auto& [game_id, game] : games_) games.push_back(game);
  }
  for (const auto& game : games) {
    std::lock_guard game_lock(game->mutex);
    const int seat = game->seat_of(player->id);
    if (seat < 0 || game->over() || !game->in_tournament() || is_mirror(*game)) continue;
    if (game->clock.running() && game->clock.seat() == seat) {
      game->clock.pause(SteadyClock::now());
    }
    arm_grace(game, seat);
  }
}

void Lobby::tell_seats_started(const Game& game, bool resumed) {
  std::array<std::shared_ptr<Client>, 2> clients;
  {
    std::lock_guard lock(mutex_);
    for (int seat = 0; seat < 2; ++seat) {
      if (game.players[seat]) clients[seat] = game.players[seat]->client.lock();
    }
  }
  for (int seat = 0; seat < 2; ++seat) {
    if (clients[seat])
      clients[seat]->send(frame(protocol::game_started(view(game), seat, resumed, {})));
  }
}

void Lobby::subscribe_training(const std::shared_ptr<Client>& client, bool on,
                               const protocol::RequestId& id) {
  if (TrainingFeed* feed = training_.load()) {
    feed->subscribe(client, on, id);
  } else {
    client->send(frame(on ? protocol::training({}, id) : protocol::ok(id)));
  }
}

void Lobby::subscribe_lobby(const std::shared_ptr<Client>& client, bool on,
                            const protocol::RequestId& id) {
  {
    std::lock_guard lock(mutex_);
    std::erase_if(lobby_watchers_, [&](const auto& weak) {
      auto watcher = weak.lock();
      return !watcher || watcher == client;
    });
    if (on) lobby_watchers_.push_back(client);
  }
  client->send(frame(on ? protocol::game_list(list_games(), id) : protocol::ok(id)));
}

void Lobby::lobby_changed() {
  std::lock_guard lock(mutex_);
  if (lobby_watchers_.empty() || lobby_publish_queued_) return;
  lobby_publish_queued_ = true;
  // At most about ten updates a second, each the whole list.
  constexpr auto kInterval = std::chrono::milliseconds(100);
  timers_.post_at(std::max(SteadyClock::now(), last_lobby_publish_ + kInterval),
                  [this] { publish_lobby(); });
}

void Lobby::publish_lobby() {
  std::vector<std::shared_ptr<Client>> watchers;
  {
    std::lock_guard lock(mutex_);
    lobby_publish_queued_ = false;
    last_lobby_publish_ = SteadyClock::now();
    for (const auto& weak : lobby_watchers_) {
      if (auto watcher = weak.lock()) watchers.push_back(std::move(watcher));
    }
  }
  if (watchers.empty()) return;
  const auto list = frame(protocol::game_list(list_games(), {}));
  for (const auto& watcher : watchers) watcher->send(list);
}

}  // namespace tabula::server
