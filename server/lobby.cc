#include "server/lobby.h"

#include "server/lobby_state.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>

#include <boost/container/small_vector.hpp>

#include "engine/registry.h"
#include "engine/unix_time.h"
#include "server/log.h"
#include "server/tokens.h"

namespace tabula::server {

using protocol::ErrorCode;

namespace {

void reply(const std::shared_ptr<Client>& client, std::string text) {
  client->send(frame(std::move(text)));
}

void fail(const std::shared_ptr<Client>& client, ErrorCode code, const std::string& message,
          const protocol::RequestId& id) {
  reply(client, protocol::error(code, message, id));
}

// The non-terminal position `text` of `rules` ("" = the game's start), or null
// after answering bad_position or game_over to `request`.
std::unique_ptr<DynState> position_to_play(const std::shared_ptr<Client>& client,
                                           const DynGame& rules, const std::string& text,
                                           const char* request, const protocol::RequestId& id) {
  if (text.empty()) return rules.initial_state();
  auto parsed = rules.parse_state(text);
  if (!parsed) {
    fail(client, ErrorCode::kBadPosition, std::string(request) + ": " + parsed.error(), id);
    return nullptr;
  }
  if (rules.is_terminal(**parsed)) {
    fail(client, ErrorCode::kGameOver,
         std::string(request) + ": the game is over in " + rules.to_text(**parsed), id);
    return nullptr;
  }
  return std::move(parsed).value();
}

std::uint64_t unix_milliseconds() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace

Lobby::Lobby(LobbyOptions options, GameStore* store)
    : options_(std::move(options)),
      store_(store),
      rng_seed_(std::stoull(random_hex(8), nullptr, 16)),
      ai_jobs_(WorkQueue::Options{static_cast<unsigned>(std::max(1, options_.ai_threads)),
                                  options_.ai_nice, 0}) {
  for (const GameInfo& info : registered_games()) {
    auto game = make_game(info.name);
    if (!game || (*game)->num_players() != 2) continue;  // the server hosts two-player games
    playable_.push_back(info.name);
    rules_.emplace(info.name, std::move(game).value());
  }
}

Lobby::~Lobby() = default;

std::uint64_t Lobby::next_game_number() {
  const std::uint64_t now = unix_milliseconds() << 12;
  // Instances of one server each draw numbers of their own residue: they
  // never give the same id, however close their clocks.
  const std::uint64_t tag = cluster_ ? cluster_->number() % kIdStride : 0;
  std::uint64_t last = last_game_number_.load();
  std::uint64_t next;
  do {
    next = std::max(last + 1, now);
    next += (tag + kIdStride - next % kIdStride) % kIdStride;
  } while (!last_game_number_.compare_exchange_weak(last, next));
  return next;
}

std::string Lobby::game_id(std::uint64_t number) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(number));
  return std::string("g") + hex;
}

const DynGame* Lobby::rules(const std::string& name) const {
  const auto it = rules_.find(name);
  return it == rules_.end() ? nullptr : it->second.get();
}

Result<std::shared_ptr<Ai>> Lobby::ai_for(const DynGame& game, const std::string& model) {
  std::lock_guard lock(ai_mutex_);
  const auto key = std::make_pair(std::string(game.name()), model);
  if (const auto it = ais_.find(key); it != ais_.end()) return it->second;
  auto ai = Ai::create(game, model, options_.ai);
  if (!ai) return ai;
  ais_[key] = *ai;
  std::lock_guard index_lock(ai_index_mutex_);
  ais_loaded_.insert(key);
  return ai;
}

std::shared_ptr<Lobby::Game> Lobby::find_game(const std::string& game_id) {
  std::lock_guard lock(mutex_);
  const auto it = games_.find(game_id);
  return it == games_.end() ? nullptr : it->second;
}

std::shared_ptr<Lobby::Game> Lobby::require_game(const std::shared_ptr<Client>& client,
                                                 const std::string& game_id, const char* request,
                                                 const protocol::RequestId& id) {
  auto game = find_game(game_id);
  if (!game) {
    // The id is echoed only when it looks like one (g + 16 hex digits): a token
    // pasted by mistake does not come back in an error.
    const bool id_shaped = game_id.size() == 17 && game_id[0] == 'g' &&
                           game_id.find_first_not_of("0123456789abcdef", 1) == std::string::npos;
    fail(client, ErrorCode::kNotFound,
         std::string(request) + ": no game " + (id_shaped ? "\"" + game_id + "\"" : "with that id"),
         id);
  }
  return game;
}

std::shared_ptr<Lobby::Player> Lobby::find_player(const std::string& player_id) {
  std::lock_guard lock(mutex_);
  const auto it = players_.find(player_id);
  return it == players_.end() ? nullptr : it->second;
}

Result<int> Lobby::restore() {
  if (!store_) return 0;
  auto players = store_->load_players();
  if (!players) return make_error(players.error());
  auto games = store_->load_unfinished_games();
  if (!games) return make_error(games.error());
  // New game numbers start above every id on file (ids are fixed-width hex,
  // so the greatest string is the greatest number), so a clock set back, or a
  // file from the server that drew random ids, never gives an id twice.
  auto max_id = store_->max_game_id();
  if (!max_id) return make_error(max_id.error());
  if (max_id->size() == 17 && (*max_id)[0] == 'g') {
    std::uint64_t stored = 0;
    const char* digits = max_id->data() + 1;
    if (std::from_chars(digits, digits + 16, stored, 16).ptr == digits + 16) {
      last_game_number_ = std::max(last_game_number_.load(), stored);
    }
  }
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard lock(mutex_);
    for (const Account& stored : *players) {
      auto player = std::make_shared<Player>();
      player->id = stored.id;
      player->name = stored.name;
      player->token_hash = stored.token_hash;
      // A removed bot keeps its row (its games name it) but not its token.
      player->role = stored.role == Role::kRemoved ? Role::kPlayer : stored.role;
      player->away_since = now;  // nobody is connected to a server that just started
      if (stored.role != Role::kRemoved) players_by_token_[stored.token_hash] = stored.id;
      if (player->role == Role::kBot) bots_by_name_[stored.name] = stored.id;
      players_[stored.id] = std::move(player);
    }
  }
  int restored = 0;
  for (const StoredGame& stored : *games) {
    auto game = rebuild(stored);
    if (!game) continue;
    {
      std::lock_guard lock(mutex_);
      if (!is_mirror(*game)) {
        for (const auto& player : game->players) {
          if (player) ++player->active_games;
        }
      }
      games_[game->id] = game;
    }
    if (is_mirror(*game)) continue;  // its owner runs it
    std::lock_guard game_lock(game->mutex);
    resume_game(game);
    ++restored;
  }
  return restored;
}

std::shared_ptr<Lobby::Game> Lobby::rebuild(const StoredGame& stored) {
  const DynGame* game_rules = rules(stored.game);
  if (!game_rules) {
    log_line("restore: game " + stored.id + ": unknown game '" + stored.game + "', skipped");
    return nullptr;
  }
  auto game = std::make_shared<Game>();
  game->id = stored.id;
  game->rules = game_rules;
  game->owner = stored.owner;
  game->state = game_rules->initial_state();
  if (!stored.start.empty()) {
    auto start = game_rules->parse_state(stored.start);
    if (!start) {
      log_line("restore: game " + stored.id + ": " + start.error() + ", skipped");
      return nullptr;
    }
    game->state = std::move(start).value();
    game->start = stored.start;
  }
  game->seats = stored.seats;
  game->model = stored.model;
  game->rng = Rng(rng_seed_ ^ std::hash<std::string>{}(stored.id));
  game->slot = stored.slot;
  game->tournament = stored.tournament_name;
  game->clock = MoveClock(stored.clock);
  game->status = stored.status;
  game->winner = stored.winner;
  game->reason = stored.reason;
  const int first_mover = game_rules->current_player(*game->state);
  for (const std::string& text : stored.moves) {
    auto parsed = game_rules->parse_move(*game->state, text);
    if (!parsed) {
      log_line("restore: game " + stored.id + ": " + parsed.error() + ", skipped");
      return nullptr;
    }
    game_rules->apply(*game->state, *parsed, game->rng);
    game->moves.push_back(text);
  }
  game->move_ms = stored.move_ms;
  game->bot_ms.assign(stored.move_ms.size(), std::nullopt);
  game->clock.replay(stored.move_ms, first_mover);
  if (game->seat_of(kAiSeat) >= 0 && !is_mirror(*game)) {
    auto ai = ai_for(*game_rules, stored.model);
    if (!ai) {
      log_line("restore: game " + stored.id + ": " + ai.error() + ", skipped");
      return nullptr;
    }
    game->ai = *ai;
  }
  std::lock_guard lock(mutex_);
  for (int seat = 0; seat < 2; ++seat) {
    if (const auto it = players_.find(game->seats[seat]); it != players_.end()) {
      game->players[seat] = it->second;
    }
  }
  return game;
}

void Lobby::resume_game(const std::shared_ptr<Game>& game) {
  if (game->over()) return;
  if (game->rules->is_terminal(*game->state)) {
    // The last move was written but not the result: finish it now.
    finish_by_rules(*game);
  } else if (game->in_tournament()) {
    // A seat whose player is not here has the grace period to come back, and
    // the mover's clock starts when it does: the time nobody ran the game
    // (a restart, an instance's loss) is charged to no one.
    for (int seat = 0; seat < 2; ++seat) arm_grace(game, seat);
    if (game->clock.timed()) {
      const int mover = game->rules->current_player(*game->state);
      bool here;
      {
        std::lock_guard lock(mutex_);
        here = game->players[mover] && !game->players[mover]->away_since;
      }
      if (here) start_turn(game);
    }
  } else {
    play_ai_moves(game);  // the server stopped between a move and the AI's reply
  }
}

void Lobby::load_default_ais() {
  for (const std::string& name : playable_) {
    if (auto ai = ai_for(*rules(name), ""); !ai) log_line("AI for " + name + ": " + ai.error());
  }
}

void Lobby::handle(const std::shared_ptr<Client>& client, const protocol::Request& request) {
  std::visit(
      [&](const auto& body) {
        using T = std::decay_t<decltype(body)>;
        if constexpr (std::is_same_v<T, protocol::Hello>) {
          hello(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::NewGame>) {
          new_game(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::MoveRequest>) {
          move(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::Resign>) {
          resign(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::Watch>) {
          watch(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::Join>) {
          join(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::ListGames>) {
          reply(client, protocol::game_list(list_games(), request.id));
        } else if constexpr (std::is_same_v<T, protocol::Analyze>) {
          analyze(client, body, request.id);
        } else if constexpr (std::is_same_v<T, protocol::Subscribe>) {
          if (body.lobby) {
            subscribe_lobby(client, body.on, request.id);
          } else if (body.training) {
            subscribe_training(client, body.on, request.id);
          } else {
            to_tournaments(client, request);
          }
        } else {  // the tournament requests
          to_tournaments(client, request);
        }
      },
      request.body);
}

bool Lobby::needs_worker(const protocol::Request& request) {
  return std::visit(
      [&](const auto& body) {
        using T = std::decay_t<decltype(body)>;
        if constexpr (std::is_same_v<T, protocol::Hello>) {
          // A token is looked up in the store (a bot's or admin's at every
          // hello), and the games to resume are found among all of them.
          return body.token.has_value();
        } else if constexpr (std::is_same_v<T, protocol::NewGame>) {
          if (body.opponent != "ai") return false;
          std::lock_guard lock(ai_index_mutex_);
          return !ais_loaded_.contains({body.game, body.model});  // the first loads the model
        } else if constexpr (std::is_same_v<T, protocol::Analyze>) {
          return true;  // a value model searches; the solver's first answer solves the game
        } else if constexpr (std::is_same_v<T, protocol::ListGames>) {
          return true;  // visits every game
        } else {
          return false;
        }
      },
      request.body);
}

bool Lobby::knows_token(const std::string& token) {
  const std::string hash = sha256_hex(token);
  {
    std::lock_guard lock(mutex_);
    if (players_by_token_.contains(hash)) return true;
  }
  if (!store_) return false;
  auto account = store_->find_account(hash);
  return account && *account;
}

void Lobby::to_tournaments(const std::shared_ptr<Client>& client,
                           const protocol::Request& request) {
  TournamentHost* host = tournaments_.load();
  if (!host) {
    fail(client, ErrorCode::kNotFound, "this server hosts no tournaments", request.id);
    return;
  }
  bool admin = false;
  std::string name;
  if (!client->player_id.empty()) {
    std::lock_guard lock(mutex_);
    const auto it = players_.find(client->player_id);
    admin = it != players_.end() && it->second->role == Role::kAdmin;
    if (it != players_.end()) name = it->second->name;
  }
  if (cluster_ && !cluster_->director()) {
    // The director runs on one instance of several: the request goes there.
    if (!cluster_->forward_to_director(client, name, admin, request)) {
      fail(client, ErrorCode::kUnavailable,
           "no instance runs the tournament director right now (one takes it over within "
           "seconds): try again shortly",
           request.id);
    }
    return;
  }
  host->handle(client, request, admin);
}

void Lobby::hello(const std::shared_ptr<Client>& client, const protocol::Hello& hello,
                  const protocol::RequestId& id) {
  std::shared_ptr<Player> player;
  std::string token;
  std::vector<std::shared_ptr<Game>> resumed;
  if (hello.token) {
    const std::string hash = sha256_hex(*hello.token);
    {
      std::lock_guard lock(mutex_);
      if (const auto it = players_by_token_.find(hash); it != players_by_token_.end()) {
        player = players_.at(it->second);
      }
    }
    bool unreachable = false;
    if (!player) {
      player = account_player(hash, &unreachable);
    } else if (player->role != Role::kPlayer && !account_still_valid(*player, hash)) {
      player = nullptr;
    }
    if (unreachable) {
      fail(client, ErrorCode::kUnavailable,
           "hello: the server cannot reach its database to look this token up; try again shortly",
           id);
      return;
    }
    if (!player) {
      fail(client, ErrorCode::kUnauthorized, "hello: unknown resume token", id);
      return;
    }
    std::lock_guard lock(mutex_);
    player->client = client;
    player->away_since.reset();
    ++player->away_generation;
    token = *hello.token;
    for (const auto& [game_id, game] : games_) resumed.push_back(game);  // filtered below
  } else {
    player = std::make_shared<Player>();
    player->id = random_id('p');
    player->name = hello.name;
    token = new_token();
    player->token_hash = sha256_hex(token);
    player->client = client;
    std::lock_guard lock(mutex_);
    players_by_token_[player->token_hash] = player->id;
    players_[player->id] = player;
  }
  if (store_ && !hello.token) {
    store_->save_player({player->id, player->name, player->token_hash, Role::kPlayer, 0});
  }
  client->player_id = player->id;
  if (cluster_ && player->role == Role::kBot) cluster_->bot_present(player->id, player->name, true);
  log_line("player " + player->id + " (" + player->name + ") " +
           (hello.token ? "resumed" : "joined"));
  reply(client, protocol::welcome({player->id, player->name, token, playable_,
                                   player->role == Role::kBot, player->role == Role::kAdmin},
                                  id));
  // A resumed player gets each of its unfinished games again, seat and state.
  for (const auto& game : resumed) {
    std::lock_guard game_lock(game->mutex);
    const int seat = game->seat_of(player->id);
    if (game->over() || seat < 0) continue;
    if (is_mirror(*game)) {
      note_interest(*game);
    } else {
      seat_returned(game, seat);
    }
    reply(client, protocol::game_started(view(*game), seat, true, {}));
  }
}

std::shared_ptr<Lobby::Player> Lobby::account_player(const std::string& token_hash,
                                                     bool* unreachable) {
  if (!store_) return nullptr;
  auto account = store_->find_account(token_hash);
  if (!account) {
    log_line("hello: cannot read accounts: " + account.error());
    *unreachable = store::fault_of(account) == store::Fault::kConnectionLost;
    return nullptr;
  }
  if (!*account) return nullptr;
  std::lock_guard lock(mutex_);
  auto& player = players_[(*account)->id];
  if (!player) {
    player = std::make_shared<Player>();
    player->id = (*account)->id;
    player->name = (*account)->name;
    player->role = (*account)->role;
    player->away_since = std::chrono::steady_clock::now();
  }
  // A bot given a new token (tabula tournament run) keeps its player.
  if (!player->token_hash.empty()) players_by_token_.erase(player->token_hash);
  player->token_hash = token_hash;
  players_by_token_[token_hash] = player->id;
  if (player->role == Role::kBot) bots_by_name_[player->name] = player->id;
  return player;
}

bool Lobby::account_still_valid(const Player& player, const std::string& token_hash) {
  if (!store_) return true;
  auto account = store_->find_account(token_hash);
  // While the database is away, an account the server knows stays valid.
  if (!account && store::fault_of(account) == store::Fault::kConnectionLost) return true;
  const bool valid = account && *account && (*account)->id == player.id;
  if (!valid) {
    std::lock_guard lock(mutex_);
    players_by_token_.erase(token_hash);
  }
  return valid;
}

Result<std::string> Lobby::bot_player(const std::string& name) {
  {
    std::lock_guard lock(mutex_);
    if (const auto it = bots_by_name_.find(name); it != bots_by_name_.end()) return it->second;
  }
  if (!store_) return make_error("no bot called '" + name + "' (the server keeps no database)");
  auto account = store_->find_bot(name);
  if (!account) return account.failure();
  if (!*account) {
    return make_error("no bot called '" + name + "' (add it: tabula bot add " + name + ")");
  }
  std::lock_guard lock(mutex_);
  auto& player = players_[(*account)->id];
  if (!player) {
    // Known by name only until it says hello: away from now on.
    player = std::make_shared<Player>();
    player->id = (*account)->id;
    player->name = (*account)->name;
    player->role = Role::kBot;
    player->away_since = std::chrono::steady_clock::now();
  }
  bots_by_name_[name] = player->id;
  return player->id;
}

void Lobby::new_game(const std::shared_ptr<Client>& client, const protocol::NewGame& request,
                     const protocol::RequestId& id) {
  auto player = find_player(client->player_id);
  if (!player) {
    fail(client, ErrorCode::kUnauthorized, "new_game: say hello first", id);
    return;
  }
  const DynGame* game_rules = rules(request.game);
  if (!game_rules) {
    std::string known;
    for (const auto& name : playable_) known += (known.empty() ? "" : ", ") + name;
    fail(client, ErrorCode::kUnknownGame,
         "new_game: unknown game \"" + request.game + "\" (the server hosts: " + known + ")", id);
    return;
  }
  if (store_ && !store_->accepting_new_games()) {
    fail(client, ErrorCode::kUnavailable,
         "new_game: the server cannot reach its database and has as many unwritten records "
         "queued as it keeps; games in progress go on, new ones must wait (try again shortly)",
         id);
    return;
  }
  auto start = position_to_play(client, *game_rules, request.position, "new_game", id);
  if (!start) return;
  auto game = std::make_shared<Game>();
  const std::uint64_t number = next_game_number();
  game->rng = Rng(rng_seed_ + number);
  const int you = request.side == "first"    ? 0
                  : request.side == "second" ? 1
                                             : int(game->rng.below(2));
  if (request.opponent == "ai") {
    auto ai = ai_for(*game_rules, request.model);
    if (!ai) {
      fail(client, ErrorCode::kNotFound, "new_game: " + ai.error(), id);
      return;
    }
    game->ai = *ai;
    game->model = request.model;
    game->seats[1 - you] = kAiSeat;
  }
  game->id = game_id(number);
  game->rules = game_rules;
  if (cluster_) game->owner = cluster_->instance();
  // A game from another position keeps it (the state's "start", the PDN's FEN).
  if (!request.position.empty()) game->start = game_rules->to_text(*start);
  game->state = std::move(start);
  game->seats[you] = player->id;
  game->players[you] = player;
  std::lock_guard game_lock(game->mutex);  // before the game is visible to others
  {
    std::lock_guard lock(mutex_);
    if (player->active_games >= options_.max_games_per_player) {
      fail(client, ErrorCode::kTooManyGames,
           "new_game: you already play " + std::to_string(player->active_games) +
               " games (the limit); finish or resign one",
           id);
      return;
    }
    ++player->active_games;
    games_[game->id] = game;
  }
  if (store_) {
    StoredGame stored;
    stored.id = game->id;
    stored.game = request.game;
    stored.model = game->model;
    stored.seats = game->seats;
    stored.start = game->start;
    stored.owner = game->owner;
    store_->save_game(stored);
  }
  log_line("game " + game->id + " " + request.game + " started: " + game->seat_name(0) + " vs " +
           game->seat_name(1));
  lobby_changed();
  // An AI that answers at once opens before the reply, so game_started shows the
  // position to answer; a searching AI's opening follows in a state message.
  play_ai_moves(game);
  reply(client, protocol::game_started(view(*game), you, false, id));
  announce(*game, nullptr, true);
}

void Lobby::move(const std::shared_ptr<Client>& client, const protocol::MoveRequest& request,
                 const protocol::RequestId& id) {
  if (client->player_id.empty()) {
    fail(client, ErrorCode::kUnauthorized, "move: say hello first", id);
    return;
  }
  auto game = require_game(client, request.game_id, "move", id);
  if (!game || forwarded(client, *game, request, id)) return;
  std::lock_guard game_lock(game->mutex);
  const int seat = game->seat_of(client->player_id);
  if (seat < 0) {
    fail(client, ErrorCode::kUnauthorized,
         "move: you are not a player in game " + game->id + " (spectators cannot move)", id);
    return;
  }
  if (game->over()) {
    fail(client, ErrorCode::kGameOver,
         "move: game " + game->id + " is over (" + std::string(store::name_of(game->status)) + ")",
         id);
    return;
  }
  if (game->has_open_seat()) {
    fail(client, ErrorCode::kNotYourTurn,
         "move: game " + game->id + " is waiting for an opponent to join", id);
    return;
  }
  if (game->rules->current_player(*game->state) != seat) {
    fail(client, ErrorCode::kNotYourTurn, "move: it is your opponent's turn in game " + game->id,
         id);
    return;
  }
  auto parsed = game->rules->parse_move(*game->state, request.move);
  if (!parsed) {
    fail(client, ErrorCode::kIllegalMove, "move: " + parsed.error(), id);
    if (game->in_tournament()) {  // in a tournament an illegal move loses
      if (game->clock.running()) game->clock.finish_turn(std::chrono::steady_clock::now());
      finish(*game, GameStatus::kWin, 1 - seat, "illegal_move");
      broadcast(*game);
    }
    return;
  }
  if (!clock_move(*game, seat, request.ms)) {  // too late: the game is lost on time
    broadcast(*game, client.get(), id);
    return;
  }
  apply_move(*game, *parsed);
  game->last_ai.reset();
  start_turn(game);
  broadcast(*game, client.get(), id);
  play_ai_moves(game);
}

void Lobby::resign(const std::shared_ptr<Client>& client, const protocol::Resign& request,
                   const protocol::RequestId& id) {
  auto game = require_game(client, request.game_id, "resign", id);
  if (!game || forwarded(client, *game, request, id)) return;
  std::lock_guard game_lock(game->mutex);
  const int seat = client->player_id.empty() ? -1 : game->seat_of(client->player_id);
  if (seat < 0) {
    fail(client, ErrorCode::kUnauthorized, "resign: you are not a player in game " + game->id, id);
    return;
  }
  if (game->over()) {
    fail(client, ErrorCode::kGameOver, "resign: game " + game->id + " is over", id);
    return;
  }
  game->last_ai.reset();
  finish(*game, GameStatus::kWin, 1 - seat, "resign");
  broadcast(*game, client.get(), id);
}

void Lobby::watch(const std::shared_ptr<Client>& client, const protocol::Watch& request,
                  const protocol::RequestId& id) {
  auto game = require_game(client, request.game_id, "watch", id);
  if (!game) return;
  std::lock_guard game_lock(game->mutex);
  auto& watchers = game->watchers;
  std::erase_if(watchers, [](const auto& weak) { return weak.expired(); });
  const bool watching = std::any_of(watchers.begin(), watchers.end(),
                                    [&](const auto& weak) { return weak.lock() == client; });
  if (!watching) watchers.push_back(client);
  note_interest(*game);
  reply(client, protocol::state(view(*game), id));
}

void Lobby::join(const std::shared_ptr<Client>& client, const protocol::Join& request,
                 const protocol::RequestId& id) {
  auto player = find_player(client->player_id);
  if (!player) {
    fail(client, ErrorCode::kUnauthorized, "join: say hello first", id);
    return;
  }
  auto game = require_game(client, request.game_id, "join", id);
  if (!game || forwarded(client, *game, request, id)) return;
  std::lock_guard game_lock(game->mutex);
  if (game->over()) {
    fail(client, ErrorCode::kGameOver, "join: game " + game->id + " is over", id);
    return;
  }
  if (game->seat_of(player->id) >= 0) {
    fail(client, ErrorCode::kGameFull, "join: you already sit in game " + game->id, id);
    return;
  }
  const int seat = game->seats[0].empty() ? 0 : game->seats[1].empty() ? 1 : -1;
  if (seat < 0) {
    fail(client, ErrorCode::kGameFull, "join: game " + game->id + " has no open seat", id);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    if (player->active_games >= options_.max_games_per_player) {
      fail(client, ErrorCode::kTooManyGames,
           "join: you already play " + std::to_string(player->active_games) + " games (the limit)",
           id);
      return;
    }
    ++player->active_games;
  }
  game->seats[seat] = player->id;
  game->players[seat] = player;
  if (store_) store_->set_seat(game->id, seat, player->id);
  log_line("game " + game->id + ": " + player->id + " (" + player->name + ") joined");
  lobby_changed();
  reply(client, protocol::game_started(view(*game), seat, false, id));
  broadcast(*game, nullptr, {}, client.get());
}

void Lobby::analyze(const std::shared_ptr<Client>& client, const protocol::Analyze& request,
                    const protocol::RequestId& id) {
  const DynGame* game_rules = rules(request.game);
  if (!game_rules) {
    fail(client, ErrorCode::kUnknownGame, "analyze: unknown game \"" + request.game + "\"", id);
    return;
  }
  auto state = position_to_play(client, *game_rules, request.position, "analyze", id);
  if (!state) return;
  auto ai = ai_for(*game_rules, request.model);
  if (!ai) {
    fail(client, ErrorCode::kNotFound, "analyze: " + ai.error(), id);
    return;
  }
  auto result = (*ai)->analyze(*state);
  if (!result) {
    fail(client, ErrorCode::kNotFound, "analyze: " + result.error(), id);
    return;
  }
  reply(client, protocol::analysis(*result, id));
}

std::vector<protocol::GameSummary> Lobby::list_games() {
  std::vector<std::shared_ptr<Game>> games;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [game_id, game] : games_) games.push_back(game);
  }
  std::vector<protocol::GameSummary> summaries;
  for (const auto& game : games) {
    std::lock_guard game_lock(game->mutex);
    if (game->over()) continue;
    const auto state = view(*game);
    summaries.push_back({game->id, state.game, game->has_open_seat() ? "open" : "ongoing",
                         state.players, static_cast<int>(game->moves.size())});
  }
  std::sort(summaries.begin(), summaries.end(),
            [](const auto& a, const auto& b) { return a.game_id < b.game_id; });
  return summaries;
}

LobbyStats Lobby::stats() {
  std::lock_guard lock(mutex_);
  LobbyStats stats;
  stats.players = static_cast<std::int64_t>(players_.size());
  stats.games = static_cast<std::int64_t>(games_.size());
  stats.ongoing = stats.games - static_cast<std::int64_t>(finished_.size());
  return stats;
}

protocol::StateView Lobby::view(const Game& game) {
  protocol::StateView view;
  const DynGame& rules = *game.rules;
  view.game_id = game.id;
  view.game = std::string(rules.name());
  view.position = rules.to_text(*game.state);
  view.moves = game.moves;
  view.status = game.status;
  view.winner = game.winner;
  view.reason = game.reason;
  if (!game.over()) {
    view.to_move = rules.current_player(*game.state);
    const std::vector<Move> legal = rules.legal_moves(*game.state);
    view.legal_moves.reserve(legal.size());  // one allocation, not one per doubling
    for (Move move : legal) view.legal_moves.push_back(rules.move_to_text(*game.state, move));
  }
  view.players.reserve(2);
  for (int seat = 0; seat < 2; ++seat) {
    view.players.push_back(game.seats[seat].empty() ? protocol::SeatView{} : game.seat_name(seat));
  }
  view.ai = game.last_ai;
  if (game.slot) {
    view.tournament = game.tournament;
    view.round = game.slot->round;
  }
  view.start = game.start;
  if (game.mirrored_clock && is_mirror(game)) {
    view.clock = game.mirrored_clock;
  } else if (game.clock.timed()) {
    const auto left =
        game.over() ? std::int64_t{0} : game.clock.remaining_ms(std::chrono::steady_clock::now());
    view.clock = protocol::ClockView{std::max<std::int64_t>(left, 0), game.clock.left_ms()};
  }
  return view;
}

std::string Lobby::apply_move(Game& game, Move move) {
  std::string text = game.rules->move_to_text(*game.state, move);
  game.rules->apply(*game.state, move, game.rng);
  game.moves.push_back(text);
  if (store_) {
    // A timed game's clock_move has just recorded this move's times.
    const bool timed = game.move_ms.size() == game.moves.size();
    store_->add_move({game.id, static_cast<int>(game.moves.size()) - 1, text,
                      timed ? std::optional(game.move_ms.back()) : std::nullopt,
                      timed ? game.bot_ms.back() : std::nullopt});
  }
  if (game.rules->is_terminal(*game.state)) finish_by_rules(game);
  return text;
}

void Lobby::finish_by_rules(Game& game) {
  const double first = game.rules->result(*game.state, 0);
  finish(game, first == 0 ? GameStatus::kDraw : GameStatus::kWin,
         first > 0   ? 0
         : first < 0 ? 1
                     : -1,
         game.rules->end_reason(*game.state));
}

void Lobby::play_ai_moves(const std::shared_ptr<Game>& game) {
  while (!game->over() && game->ai && !game->ai_searching &&
         game->seats[game->rules->current_player(*game->state)] == kAiSeat) {
    if (game->ai->searches(*game->state)) {
      game->ai_searching = true;
      std::shared_ptr<const DynState> position = game->state->clone();
      Rng rng = game->rng.fork(game->moves.size());
      const std::size_t ply = game->moves.size();
      // The time limit runs from now, not from when a search thread is free:
      // a search that waited its turn in the pool (every thread busy with
      // other games) gets what is left of it, so the reply comes within the
      // limit whatever the load (the least budget still finishes depth 1).
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(options_.ai.search_movetime));
      ai_jobs_.post([this, game, position, rng, ply, deadline]() mutable {
        const AiChoice choice = game->ai->choose(
            *position, rng, search_budget(deadline, std::chrono::steady_clock::now()));
        std::lock_guard game_lock(game->mutex);
        game->ai_searching = false;
        if (game->over() || game->moves.size() != ply) return;
        game->last_ai = choice.info;
        apply_move(*game, choice.move);
        broadcast(*game);
        play_ai_moves(game);
      });
      return;
    }
    AiChoice choice = game->ai->choose(*game->state, game->rng);
    game->last_ai = choice.info;
    apply_move(*game, choice.move);
    broadcast(*game);
  }
}

void Lobby::finish(Game& game, GameStatus status, int winner, const std::string& reason) {
  game.status = status;
  game.winner = winner;
  game.reason = reason;
  // One time for the database and the director's export, so a restart exports the same.
  const std::int64_t finished_at = unix_seconds();
  if (store_) store_->finish_game(game.id, status, winner, reason, game.slot, finished_at);
  const std::string why = reason.empty() ? "" : " (" + reason + ")";
  log_line("game " + game.id + " over: " +
           (status == GameStatus::kWin ? game.seat_name(winner) + " wins" + why
                                       : std::string(store::name_of(status)) + why) +
           " after " + std::to_string(game.moves.size()) + " moves");
  {
    std::lock_guard lock(mutex_);
    for (const auto& player : game.players) {
      if (player) --player->active_games;
    }
    finished_.push_back(game.id);
    while (static_cast<int>(finished_.size()) > options_.finished_games_kept) {
      games_.erase(finished_.front());
      finished_.pop_front();
    }
  }
  // In a server of several the director may run elsewhere: it hears of the
  // end from this game's announcement (apply_event there).
  if (TournamentHost* host = tournaments_.load();
      game.slot && host && (!cluster_ || cluster_->director())) {
    host->game_over({game.id, *game.slot, status, winner, reason, game.moves, game.move_ms,
                     game.bot_ms, finished_at});
  }
  lobby_changed();
}

void Lobby::broadcast(Game& game, Client* requester, const protocol::RequestId& id,
                      const Client* skip) {
  const protocol::StateView state = view(game);
  // Two players and a spectator or two: no allocation for the list.
  boost::container::small_vector<std::shared_ptr<Client>, 4> recipients;
  {
    std::lock_guard lock(mutex_);  // a resume may be changing a player's connection
    for (const auto& player : game.players) {
      if (!player) continue;
      if (auto client = player->client.lock()) recipients.push_back(std::move(client));
    }
  }
  std::erase_if(game.watchers, [](const auto& weak) { return weak.expired(); });
  for (const auto& weak : game.watchers) {
    if (auto client = weak.lock()) recipients.push_back(std::move(client));
  }
  std::sort(recipients.begin(), recipients.end());
  recipients.erase(std::unique(recipients.begin(), recipients.end()), recipients.end());
  // Built when first needed: against the AI the requester is often the only
  // recipient, and its copy carries the id.
  std::shared_ptr<const std::string> shared;
  bool requester_served = false;
  for (const auto& client : recipients) {
    if (client.get() == skip) continue;
    if (client.get() == requester && !id.empty()) {
      client->send(frame(protocol::state(state, id)));
      requester_served = true;
    } else {
      if (!shared) shared = frame(protocol::state(state, {}));
      client->send(shared);
      requester_served = requester_served || client.get() == requester;
    }
  }
  // The requester always gets its direct reply, even from a connection that no
  // longer speaks for its player (an older connection after a resume).
  if (requester && !requester_served) {
    requester->send(frame(protocol::state(state, id)));
  }
  announce(game, requester);
}

}  // namespace tabula::server
