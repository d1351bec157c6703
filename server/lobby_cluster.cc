// The lobby in a server of several instances (docs/deploy.md): the games it
// owns are announced to the others after every change; another's games are
// mirrored here from those announcements, so that watchers, listings and
// resumes are served locally, and the requests that change one (move,
// resign, join) go to its owner; a dead owner's games are adopted. The rest
// of the lobby is lobby.cc and lobby_tournament.cc.
#include <algorithm>

#include "engine/unix_time.h"
#include "server/lobby.h"
#include "server/lobby_state.h"
#include "server/log.h"

namespace tabula::server {

using protocol::ErrorCode;

bool Lobby::is_mirror(const Game& game) const {
  return cluster_ && game.owner != cluster_->instance();
}

template <class Body>
bool Lobby::forwarded(const std::shared_ptr<Client>& client, const Game& game, const Body& body,
                      const protocol::RequestId& id) {
  if (!cluster_) return false;
  if (!is_mirror(game)) {
    if (cluster_->lease_valid()) return false;
    // Another instance may have taken this one's games: no move until the
    // heartbeat has said whether this one still runs them.
    client->send(std::make_shared<const std::string>(protocol::error(
        ErrorCode::kUnavailable,
        "this instance cannot reach its database to confirm that it still runs game " + game.id +
            ": try again shortly",
        id)));
    return true;
  }
  forward_request(client, game, protocol::Request{id, body, {}});
  return true;
}
template bool Lobby::forwarded(const std::shared_ptr<Client>&, const Game&,
                               const protocol::MoveRequest&, const protocol::RequestId&);
template bool Lobby::forwarded(const std::shared_ptr<Client>&, const Game&, const protocol::Resign&,
                               const protocol::RequestId&);
template bool Lobby::forwarded(const std::shared_ptr<Client>&, const Game&, const protocol::Join&,
                               const protocol::RequestId&);

void Lobby::forward_request(const std::shared_ptr<Client>& client, const Game& game,
                            const protocol::Request& request) {
  if (client->player_id.empty()) {
    client->send(std::make_shared<const std::string>(
        protocol::error(ErrorCode::kUnauthorized, "say hello first", request.id)));
    return;
  }
  const auto player = find_player(client->player_id);
  if (!cluster_->forward(game.owner, client, player ? player->name : client->player_id, request)) {
    client->send(std::make_shared<const std::string>(protocol::error(
        ErrorCode::kUnavailable,
        "game " + game.id + " is run by instance " + game.owner +
            ", which does not answer; another takes it over within seconds: try again shortly",
        request.id)));
  }
}

void Lobby::announce(Game& game, const Client* requester, bool created, bool force) {
  if (!cluster_ || is_mirror(game)) return;
  // The instance a forwarded request came from has a client of the game.
  if (requester && requester->origin()) game.interested.insert(requester->origin()->instance);
  const bool lifecycle = created || force || game.over() || game.seats != game.announced_seats;
  if (!lifecycle && game.interested.empty()) return;
  game.announced_seats = game.seats;
  cluster::GameEvent event;
  event.game_id = game.id;
  event.game = std::string(game.rules->name());
  event.owner = game.owner;
  event.seats = game.seats;
  for (int seat = 0; seat < 2; ++seat) event.names[seat] = game.seat_name(seat);
  event.model = game.model;
  event.start = game.start;
  event.tournament = game.tournament;
  event.slot = game.slot;
  event.clock = game.clock.spec();
  event.moves = game.moves;
  event.move_ms = game.move_ms;
  event.bot_ms = game.bot_ms;
  event.position = game.rules->to_text(*game.state);
  event.status = game.status;
  event.winner = game.winner;
  event.reason = game.reason;
  if (game.clock.timed()) {
    const auto left =
        game.over() ? std::int64_t{0} : game.clock.remaining_ms(std::chrono::steady_clock::now());
    event.clock_view = protocol::ClockView{std::max<std::int64_t>(left, 0), game.clock.left_ms()};
  }
  event.ai = game.last_ai;
  if (requester && requester->origin()) event.requester = *requester->origin();
  event.created = created;
  std::string text = cluster::encode(event);
  if (text.size() >= GameStore::kNoticeBytes) {
    // Hundreds of moves: the others read them from the database.
    event.partial = true;
    event.moves.clear();
    event.move_ms.clear();
    event.bot_ms.clear();
    text = cluster::encode(event);
  }
  cluster_->publish(std::move(text), !game.interested.empty());
}

void Lobby::note_interest(Game& game) {
  if (!is_mirror(game) || game.interest_sent || game.over()) return;
  game.interest_sent = true;
  cluster_->interested(game.owner, game.id);
}

void Lobby::interest(const std::string& instance, const std::string& game_id) {
  auto game = find_game(game_id);
  if (!game || is_mirror(*game)) return;
  std::lock_guard game_lock(game->mutex);
  game->interested.insert(instance);
  announce(*game, nullptr, false, true);  // what it may have missed so far
}

std::shared_ptr<Lobby::Player> Lobby::player_or_stub(const std::string& id,
                                                     const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& player = players_[id];
  if (!player) {
    // Known here by its games until it says hello here (then by its token).
    player = std::make_shared<Player>();
    player->id = id;
    player->name = name;
    player->away_since = std::chrono::steady_clock::now();
  }
  return player;
}

void Lobby::know_player(const std::string& id, const std::string& name, Role role) {
  auto player = player_or_stub(id, name);
  std::lock_guard lock(mutex_);
  if (player->role == Role::kPlayer) player->role = role;
  if (role == Role::kBot) bots_by_name_[name] = id;
}

void Lobby::presence(const cluster::Presence& presence) {
  if (!cluster_ || presence.instance == cluster_->instance()) return;
  using Kind = cluster::Presence::Kind;
  if (presence.kind == Kind::kWho) {
    for (const auto& [id, name] : local_bots()) cluster_->bot_present(id, name, true);
    return;
  }
  know_player(presence.player_id, presence.player_name, Role::kBot);
  auto player = find_player(presence.player_id);
  if (!player) return;
  bool before, after;
  {
    std::lock_guard lock(mutex_);
    before = !player->away_since;
    if (presence.kind == Kind::kOn) {
      player->elsewhere.insert(presence.instance);
    } else {
      player->elsewhere.erase(presence.instance);
    }
    after = !player->client.expired() || !player->elsewhere.empty();
    if (before == after) return;
    if (after) {
      player->away_since.reset();
    } else {
      player->away_since = std::chrono::steady_clock::now();
    }
    ++player->away_generation;
  }
  seat_presence_changed(player, after);
}

std::vector<std::pair<std::string, std::string>> Lobby::local_bots() {
  std::vector<std::pair<std::string, std::string>> bots;
  std::lock_guard lock(mutex_);
  for (const auto& [id, player] : players_) {
    if (player->role == Role::kBot && !player->client.expired())
      bots.emplace_back(id, player->name);
  }
  return bots;
}

void Lobby::instance_gone(const std::string& instance) {
  std::vector<std::shared_ptr<Player>> players;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, player] : players_) {
      if (player->elsewhere.contains(instance)) players.push_back(player);
    }
  }
  for (const auto& player : players) {
    presence({cluster::Presence::Kind::kOff, instance, player->id, player->name});
  }
}

void Lobby::seat_presence_changed(const std::shared_ptr<Player>& player, bool here) {
  std::vector<std::shared_ptr<Game>> games;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, game] : games_) games.push_back(game);
  }
  for (const auto& game : games) {
    if (is_mirror(*game)) continue;
    std::lock_guard game_lock(game->mutex);
    const int seat = game->seat_of(player->id);
    if (seat < 0 || game->over() || !game->in_tournament()) continue;
    if (here) {
      seat_returned(game, seat);
    } else {
      if (game->clock.running() && game->clock.seat() == seat) {
        game->clock.pause(std::chrono::steady_clock::now());
      }
      arm_grace(game, seat);
    }
  }
}

void Lobby::apply_event(const cluster::GameEvent& event) {
  if (!cluster_ || event.owner == cluster_->instance()) return;  // this instance's own
  if (event.partial && store_) {
    auto stored = store_->load_game(event.game_id);
    if (stored && *stored && refresh_mirror(**stored)) lobby_changed();
    return;
  }
  const DynGame* game_rules = rules(event.game);
  if (!game_rules) {
    log_line("cluster: game " + event.game_id + " of instance " + event.owner + ": unknown game '" +
             event.game + "'");
    return;
  }
  auto position = game_rules->parse_state(event.position);
  if (!position) {
    log_line("cluster: game " + event.game_id + ": " + position.error());
    return;
  }
  std::array<std::shared_ptr<Player>, 2> players;
  for (int seat = 0; seat < 2; ++seat) {
    const std::string& id = event.seats[seat];
    if (!id.empty() && id != kAiSeat) players[seat] = player_or_stub(id, event.names[seat]);
  }
  std::shared_ptr<Game> game = find_game(event.game_id);
  // A game this instance runs is not another's because an announcement says
  // so: it may be the late word of the owner it was taken from (the
  // take-over reads the database, the announcements come in commit order).
  // The database decides (keep_only, when this one was taken for gone).
  if (game && !is_mirror(*game)) return;
  std::shared_ptr<Game> replaced;
  const bool fresh = !game || game->owner != event.owner;
  if (fresh) {
    // New here, or another instance took over a game this one ran (it found
    // this one dead) or mirrored from its former owner: a mirror of it now.
    replaced = game;
    game = std::make_shared<Game>();
    game->id = event.game_id;
    game->rules = game_rules;
    game->owner = event.owner;
    game->model = event.model;
    game->start = event.start;
    game->tournament = event.tournament;
    game->slot = event.slot;
    game->clock = MoveClock(event.clock);
  }
  bool seats_changed, ended;
  {
    std::lock_guard game_lock(game->mutex);
    seats_changed = game->seats != event.seats;
    ended = !game->over() && event.status != GameStatus::kOngoing;
    const bool changed = seats_changed || ended || game->moves.size() != event.moves.size() ||
                         game->status != event.status || replaced;
    if (!fresh && changed) show_moves_between(*game, event);
    game->state = std::move(position).value();
    game->moves = event.moves;
    game->seats = event.seats;
    game->players = players;
    game->status = event.status;
    game->winner = event.winner;
    game->reason = event.reason;
    game->last_ai = event.ai;
    game->mirrored_clock = event.clock_view;
    if (fresh) {
      // Visible once filled (its mutex is held until the end), before the
      // copy it replaces is retired: a request finds one or the other.
      {
        std::lock_guard lock(mutex_);
        games_[game->id] = game;
      }
      if (replaced) {
        // Interest was told to the former owner, if another: told again.
        std::lock_guard old_lock(replaced->mutex);
        game->watchers = replaced->watchers;
        game->interest_sent = replaced->interest_sent && replaced->owner == game->owner;
      }
    }
    if (ended) {
      std::lock_guard lock(mutex_);
      finished_.push_back(game->id);
      while (static_cast<int>(finished_.size()) > options_.finished_games_kept) {
        games_.erase(finished_.front());
        finished_.pop_front();
      }
    }
    {
      bool local_seat = false;
      std::lock_guard lock(mutex_);
      for (const auto& player : game->players) local_seat |= player && !player->client.expired();
      if (local_seat || !game->watchers.empty()) note_interest(*game);
    }
    if (event.created && event.slot) {
      // A tournament game: its bots connected here get it unasked, as the
      // owner's own do (start_tournament_game).
      tell_seats_started(*game, /*resumed=*/false);
    } else if (changed) {
      // The connection whose request this was has had its reply from the owner.
      std::shared_ptr<Client> skip;
      if (event.requester && event.requester->instance == cluster_->instance()) {
        skip = cluster_->local_client(event.requester->client);
      }
      broadcast(*game, nullptr, {}, skip.get());
    }
  }
  if (ended && event.slot && cluster_->director()) {
    // The game ran elsewhere; the director runs here.
    if (TournamentHost* host = tournaments_.load()) {
      host->game_over({event.game_id, *event.slot, event.status, event.winner, event.reason,
                       event.moves, event.move_ms, event.bot_ms, unix_seconds()});
    }
  }
  if (event.created || seats_changed || ended) lobby_changed();
}

void Lobby::show_moves_between(Game& game, const cluster::GameEvent& event) {
  // An announcement may bring several moves at once (the owner announces
  // every move only once it knows of this instance's interest): this
  // instance's clients see each, in order, as on the owner. Replayed by the
  // rules from the mirror's position, and only if that replay ends where
  // the owner's game is (a game with dice may not).
  const std::size_t known = game.moves.size();
  if (!game.state || known + 1 >= event.moves.size() ||
      !std::equal(game.moves.begin(), game.moves.end(), event.moves.begin())) {
    return;
  }
  std::vector<std::unique_ptr<DynState>> steps;
  auto state = game.state->clone();
  Rng rng(0);
  for (std::size_t ply = known; ply < event.moves.size(); ++ply) {
    auto move = game.rules->parse_move(*state, event.moves[ply]);
    if (!move) return;
    game.rules->apply(*state, *move, rng);
    if (ply + 1 < event.moves.size()) steps.push_back(state->clone());
  }
  if (game.rules->to_text(*state) != event.position) return;
  // To the watchers only: a seated bot shown a position where it was to move
  // (and has moved since) would move again.
  std::erase_if(game.watchers, [](const auto& weak) { return weak.expired(); });
  if (game.watchers.empty()) return;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    game.state = std::move(steps[i]);
    game.moves.assign(event.moves.begin(), event.moves.begin() + static_cast<long>(known + i + 1));
    game.last_ai.reset();
    const auto frame = std::make_shared<const std::string>(protocol::state(view(game), {}));
    for (const auto& weak : game.watchers) {
      if (auto watcher = weak.lock()) watcher->send(frame);
    }
  }
}

void Lobby::adopt(const std::vector<std::string>& game_ids) {
  if (!store_ || !cluster_) return;
  for (const std::string& id : game_ids) {
    auto stored = store_->load_game(id);
    if (!stored || !*stored) {
      log_line("cluster: cannot adopt game " + id + ": " +
               (stored ? std::string("not in the database") : stored.error()));
      continue;
    }
    (*stored)->owner = cluster_->instance();
    auto game = rebuild(**stored);
    if (!game) continue;
    // The new game's mutex first, then mutex_ (the lobby's order: never a
    // game's mutex under mutex_); the mirror's watchers are taken with its own.
    std::lock_guard game_lock(game->mutex);
    if (auto mirror = find_game(id); mirror) {
      std::lock_guard mirror_lock(mirror->mutex);
      game->watchers = mirror->watchers;
    }
    {
      std::lock_guard lock(mutex_);
      for (const auto& player : game->players) {
        if (player && !game->over()) ++player->active_games;
      }
      games_[id] = game;
    }
    log_line("cluster: game " + id + " adopted after " + std::to_string(game->moves.size()) +
             " moves");
    // Its players connected here get it as after a resume: they may not have
    // heard of it from its former owner (a game started just before it went).
    if (!game->over()) tell_seats_started(*game, /*resumed=*/true);
    resume_game(game);
    // Its watchers here, and the other instances (a new owner).
    std::erase_if(game->watchers, [](const auto& weak) { return weak.expired(); });
    if (!game->watchers.empty()) {
      const auto state = std::make_shared<const std::string>(protocol::state(view(*game), {}));
      for (const auto& weak : game->watchers) {
        if (auto watcher = weak.lock()) watcher->send(state);
      }
    }
    announce(*game, nullptr, false, true);
  }
}

void Lobby::catch_up() {
  if (!store_ || !cluster_) return;
  std::vector<std::string> mirrors;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, game] : games_) {
      if (is_mirror(*game)) mirrors.push_back(id);
    }
  }
  auto unfinished = store_->load_unfinished_games();
  if (!unfinished) {
    log_line("cluster: cannot catch up: " + unfinished.error());
    return;
  }
  std::vector<StoredGame> games = std::move(unfinished).value();
  // Mirrors that have ended meanwhile are not among the unfinished.
  for (const std::string& id : mirrors) {
    const bool listed = std::any_of(games.begin(), games.end(),
                                    [&](const StoredGame& game) { return game.id == id; });
    if (listed) continue;
    if (auto ended = store_->load_game(id); ended && *ended) games.push_back(std::move(**ended));
  }
  int caught = 0;
  for (const StoredGame& stored : games) caught += refresh_mirror(stored);
  if (caught > 0) {
    log_line("cluster: caught up with " + std::to_string(caught) + " games from the database");
    lobby_changed();
  }
}

bool Lobby::refresh_mirror(const StoredGame& stored) {
  if (stored.owner == cluster_->instance()) return false;
  auto fresh = rebuild(stored);
  if (!fresh) return false;
  auto known = find_game(stored.id);
  if (known && !is_mirror(*known)) return false;  // this instance runs it
  std::lock_guard game_lock(fresh->mutex);
  bool changed = true;
  if (known) {
    std::lock_guard old_lock(known->mutex);
    fresh->watchers = known->watchers;
    fresh->interest_sent = known->interest_sent && known->owner == fresh->owner;
    changed = known->moves != fresh->moves || known->status != fresh->status ||
              known->seats != fresh->seats;
  }
  {
    std::lock_guard lock(mutex_);
    games_[fresh->id] = fresh;
  }
  if (changed) broadcast(*fresh);
  return changed;
}

void Lobby::keep_only(const std::vector<std::string>& owned_ids) {
  if (!store_ || !cluster_) return;
  std::vector<std::string> lost;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, game] : games_) {
      if (is_mirror(*game)) continue;
      if (std::find(owned_ids.begin(), owned_ids.end(), id) == owned_ids.end()) lost.push_back(id);
    }
  }
  for (const std::string& id : lost) {
    auto stored = store_->load_game(id);
    if (!stored || !*stored) continue;
    auto game = find_game(id);
    if (!game) continue;
    {
      std::lock_guard game_lock(game->mutex);
      if (game->over() && (*stored)->status == GameStatus::kOngoing) continue;
      if ((*stored)->owner == cluster_->instance() || game->over()) continue;
      log_line("cluster: game " + id + " is run by instance " + (*stored)->owner +
               " now (this instance was taken for gone)");
      game->status = GameStatus::kAborted;  // stops its timers and searches here
    }
    {
      std::lock_guard lock(mutex_);
      games_.erase(id);  // so that the mirror below replaces it
    }
    refresh_mirror(**stored);
  }
}

int Lobby::owned_games() {
  std::vector<std::shared_ptr<Game>> games;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, game] : games_) games.push_back(game);
  }
  int owned = 0;
  for (const auto& game : games) {
    if (is_mirror(*game)) continue;
    std::lock_guard game_lock(game->mutex);
    owned += !game->over();
  }
  return owned;
}

}  // namespace tabula::server
