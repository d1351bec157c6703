#include "server/tournaments.h"

#include <algorithm>
#include <ctime>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/rng.h"
#include "server/ballots_txt.h"
#include "server/log.h"
#include "server/tournament_plan.h"
#include "server/unix_time.h"

namespace tabula::server {

using protocol::ErrorCode;
using SteadyClock = std::chrono::steady_clock;

namespace {

std::shared_ptr<const std::string> frame(std::string text) {
  return std::make_shared<const std::string>(std::move(text));
}

std::string iso_utc(std::int64_t seconds) {
  if (seconds <= 0) return "";
  const std::time_t time = static_cast<std::time_t>(seconds);
  std::tm parts{};
  gmtime_r(&time, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

// One opening: the position a pair of games starts from, and what to call it.
struct Opening {
  std::string position;  // the game's position text
  std::string label;     // the ballot's moves ("9-13 21-17 5-9"), or the position
};

// The three-move ballots (data/three-move-openings.txt): "NNN m1 m2 m3 FEN".
std::vector<Opening> ballots() {
  std::vector<Opening> openings;
  std::istringstream lines(kBallotsText);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string number, first, second, third, fen;
    if (fields >> number >> first >> second >> third >> fen) {
      openings.push_back({fen, first + " " + second + " " + third});
    }
  }
  return openings;
}

}  // namespace

// Updates faster than ten a second share a frame (a tournament's, the list's).
constexpr auto kPublishInterval = std::chrono::milliseconds(100);

struct Tournaments::Impl {
  // One game of a pairing, as tournament_games has it.
  struct Slot {
    int first = 0, second = -1;  // entrants in seats 0 and 1; second -1 for a bye
    int opening = -1;
    std::string game_id;
    std::string status = "pending";  // pending | ongoing | win | draw | aborted | bye
    int winner = -1;
    std::string reason;
    // The record once finished (exports).
    std::vector<std::string> moves;
    std::vector<std::int64_t> move_ms;
    std::vector<std::optional<std::int64_t>> bot_ms;
    std::int64_t started_at = 0, finished_at = 0;  // unix seconds, 0: not yet
    // Ongoing when the server stopped, and not yet counted in `running` by
    // resume(): its game may end (and be recorded) before resume() runs.
    bool awaiting_resume = false;
    bool finished() const { return status != "pending" && status != "ongoing"; }
  };
  struct Pairing {
    int a = 0, b = -1;  // b -1: a bye
    std::vector<Slot> games;
  };
  struct Round {
    std::vector<Pairing> pairings;
  };
  struct Entrant {
    std::string name, player;
  };
  struct Tournament {
    std::int64_t id = 0;
    std::string name, game, format, status = "created";
    std::vector<Entrant> entrants;
    int rounds = 1, games_per_pair = 2, concurrency = 4;
    StoredClock clock;
    std::string openings_kind;  // ballots | start | custom
    std::vector<Opening> openings;
    std::uint64_t seed = 1;
    std::vector<int> deck;  // opening indices not yet drawn, in draw order
    std::uint64_t deals = 0;
    std::int64_t created_at = 0, started_at = 0, finished_at = 0;
    std::vector<Round> schedule;  // the rounds paired so far
    int rounds_total = 0;
    int running = 0;
    std::vector<std::weak_ptr<Client>> subscribers;
    bool publish_queued = false;
    SteadyClock::time_point last_publish{};
  };

  Impl(Lobby& lobby, GameStore* store) : lobby(lobby), store(store) {}

  Lobby& lobby;
  GameStore* store;
  std::map<std::string, std::unique_ptr<Tournament>, std::less<>> by_name;
  std::map<std::int64_t, Tournament*> by_id;
  std::int64_t last_id = 0;
  bool stopping = false;
  // Subscribers of the list (subscribe "tournaments":true), coalesced like a
  // tournament's own.
  std::vector<std::weak_ptr<Client>> list_subscribers;
  bool list_publish_queued = false;
  SteadyClock::time_point last_list_publish{};
  // Last member: its thread is joined before the state above goes.
  WorkQueue jobs{1};

  // ---- requests ----
  void serve(const std::shared_ptr<Client>& client, const protocol::Request& request, bool admin);
  void create(const std::shared_ptr<Client>& client, const protocol::CreateTournament& request,
              const protocol::RequestId& id);
  void start(Tournament& t);
  void cancel(Tournament& t);
  void subscribe(const std::shared_ptr<Client>& client, const protocol::Subscribe& request,
                 const protocol::RequestId& id);
  void subscribe_list(const std::shared_ptr<Client>& client, bool on,
                      const protocol::RequestId& id);
  Tournament* require(const std::shared_ptr<Client>& client, const std::string& name,
                      const protocol::RequestId& id);

  // ---- running ----
  void pair_next_round(Tournament& t);
  void add_round(Tournament& t, const std::vector<PlannedPairing>& pairings);
  void fill(Tournament& t);
  void finish_tournament(Tournament& t);
  void record(const GameOver& over);
  void changed(Tournament& t);
  void publish(Tournament& t);
  // A tournament was created or changed: list subscribers get the list.
  void list_changed();
  void publish_list();
  void rate(Tournament& t);

  // ---- views ----
  protocol::TournamentView view(const Tournament& t, std::optional<RatingAnchor> anchor = {});
  std::vector<protocol::ExportedGame> exported(const Tournament& t);
  std::vector<protocol::TournamentSummary> summaries() const;
  static int games_total(const Tournament& t);
  static int games_played(const Tournament& t);
  std::vector<PlayedGame> results(const Tournament& t) const;

  // ---- persistence ----
  void save_tournament(const Tournament& t);
  void save_status(const Tournament& t);
  void save_round(const Tournament& t, int round);
  Result<int> load();
};

// ---------------------------------------------------------------------------
// Requests

void Tournaments::Impl::serve(const std::shared_ptr<Client>& client,
                              const protocol::Request& request, bool admin) {
  const auto& id = request.id;
  const auto unauthorized = [&](const char* what) {
    client->send(frame(protocol::error(
        ErrorCode::kUnauthorized,
        std::string(what) +
            ": only an admin may do this (hello with a token from `tabula admin token`)",
        id)));
  };
  if (const auto* body = std::get_if<protocol::CreateTournament>(&request.body)) {
    if (!admin) return unauthorized("create_tournament");
    create(client, *body, id);
  } else if (const auto* body = std::get_if<protocol::TournamentRequest>(&request.body)) {
    using Kind = protocol::TournamentRequest::Kind;
    const char* what = body->kind == Kind::kStart    ? "start_tournament"
                       : body->kind == Kind::kCancel ? "cancel_tournament"
                       : body->kind == Kind::kExport ? "export_tournament"
                                                     : "tournament";
    if ((body->kind == Kind::kStart || body->kind == Kind::kCancel) && !admin) {
      return unauthorized(what);
    }
    Tournament* t = require(client, body->name, id);
    if (!t) return;
    if (body->kind == Kind::kStart) {
      if (t->status != "created") {
        client->send(frame(protocol::error(ErrorCode::kWrongStatus,
                                           std::string(what) + ": tournament \"" + t->name +
                                               "\" is " + t->status + ", not created",
                                           id)));
        return;
      }
      start(*t);
    } else if (body->kind == Kind::kCancel) {
      if (t->status == "finished" || t->status == "cancelled") {
        client->send(frame(protocol::error(
            ErrorCode::kWrongStatus,
            std::string(what) + ": tournament \"" + t->name + "\" has ended (" + t->status + ")",
            id)));
        return;
      }
      cancel(*t);
    }
    std::optional<RatingAnchor> anchor;
    if (body->anchor) {
      const auto& entrants = t->entrants;
      const auto it = std::find_if(entrants.begin(), entrants.end(),
                                   [&](const Entrant& e) { return e.name == body->anchor->name; });
      if (it == entrants.end()) {
        client->send(frame(protocol::error(ErrorCode::kBadMessage,
                                           "tournament: the anchor \"" + body->anchor->name +
                                               "\" is not an entrant of \"" + t->name + "\"",
                                           id)));
        return;
      }
      anchor = RatingAnchor{static_cast<int>(it - entrants.begin()), body->anchor->rating};
    }
    if (body->kind == Kind::kExport) {
      client->send(frame(protocol::tournament_export(t->name, t->game, exported(*t), id)));
    } else {
      client->send(frame(protocol::tournament(view(*t, anchor), id)));
    }
  } else if (std::holds_alternative<protocol::ListTournaments>(request.body)) {
    client->send(frame(protocol::tournament_list(summaries(), id)));
  } else if (const auto* body = std::get_if<protocol::Subscribe>(&request.body)) {
    if (body->tournaments) {
      subscribe_list(client, body->on, id);
    } else {
      subscribe(client, *body, id);
    }
  }
}

Tournaments::Impl::Tournament* Tournaments::Impl::require(const std::shared_ptr<Client>& client,
                                                          const std::string& name,
                                                          const protocol::RequestId& id) {
  const auto it = by_name.find(name);
  if (it != by_name.end()) return it->second.get();
  client->send(
      frame(protocol::error(ErrorCode::kNotFound, "no tournament called \"" + name + "\"", id)));
  return nullptr;
}

void Tournaments::Impl::create(const std::shared_ptr<Client>& client,
                               const protocol::CreateTournament& request,
                               const protocol::RequestId& id) {
  const auto fail = [&](ErrorCode code, const std::string& message) {
    client->send(frame(protocol::error(code, "create_tournament: " + message, id)));
  };
  if (!store) {
    return fail(ErrorCode::kNotFound, "this server keeps no database, so it has no bots");
  }
  if (by_name.count(request.name)) {
    return fail(ErrorCode::kAlreadyExists, "a tournament called \"" + request.name + "\" exists");
  }
  const DynGame* rules = lobby.rules(request.game);
  if (!rules) {
    return fail(ErrorCode::kUnknownGame, "unknown game \"" + request.game + "\"");
  }
  auto t = std::make_unique<Tournament>();
  t->name = request.name;
  t->game = request.game;
  t->format = request.format;
  t->rounds = request.rounds;
  t->games_per_pair = request.games_per_pair;
  t->concurrency = request.concurrency;
  t->clock = {request.clock.move_ms, request.clock.base_ms, request.clock.increment_ms};
  t->seed = request.seed;
  for (const std::string& name : request.entrants) {
    auto player = lobby.bot_player(name);
    if (!player) return fail(ErrorCode::kNotFound, player.error());
    t->entrants.push_back({name, *player});
  }
  // Openings: the ballots by default for checkers, the start elsewhere.
  t->openings_kind = request.openings             ? *request.openings
                     : request.game == "checkers" ? "ballots"
                                                  : "start";
  if (t->openings_kind == "ballots") {
    if (request.game != "checkers") {
      return fail(ErrorCode::kBadMessage,
                  "the three-move ballots are checkers openings; use \"start\" or a list of "
                  "positions for " +
                      request.game);
    }
    t->openings = ballots();
  } else if (t->openings_kind.empty()) {
    t->openings_kind = "custom";
    for (const std::string& position : request.positions)
      t->openings.push_back({position, position});
  }
  for (std::size_t i = 0; i < t->openings.size(); ++i) {
    auto state = rules->parse_state(t->openings[i].position);
    if (!state) {
      return fail(ErrorCode::kBadPosition,
                  "opening " + std::to_string(i + 1) + ": " + state.error());
    }
    if (rules->is_terminal(**state)) {
      return fail(ErrorCode::kBadPosition,
                  "opening " + std::to_string(i + 1) + " is a finished game");
    }
  }
  t->id = ++last_id;
  t->created_at = unix_seconds();
  t->rounds_total = planned_rounds(t->format, static_cast<int>(t->entrants.size()), t->rounds);
  save_tournament(*t);
  log_line("tournament " + t->name + " created: " + t->format + " of " + t->game + ", " +
           std::to_string(t->entrants.size()) + " entrants");
  Tournament& created = *t;
  by_id[t->id] = t.get();
  by_name[t->name] = std::move(t);
  client->send(frame(protocol::tournament(view(created), id)));
  list_changed();
}

void Tournaments::Impl::start(Tournament& t) {
  t.status = "running";
  t.started_at = unix_seconds();
  save_status(t);
  log_line("tournament " + t.name + " started");
  if (t.format == "swiss") {
    pair_next_round(t);
  } else {
    for (const auto& round :
         fixed_schedule(t.format, static_cast<int>(t.entrants.size()), t.rounds)) {
      add_round(t, round);
    }
  }
  fill(t);
  changed(t);
}

void Tournaments::Impl::cancel(Tournament& t) {
  t.status = "cancelled";
  t.finished_at = unix_seconds();
  save_status(t);
  log_line("tournament " + t.name + " cancelled");
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) {
        // Each abort comes back as a game end (record), like any other.
        if (slot.status == "ongoing") lobby.abort_game(slot.game_id, "cancelled");
      }
    }
  }
  changed(t);
}

void Tournaments::Impl::subscribe(const std::shared_ptr<Client>& client,
                                  const protocol::Subscribe& request,
                                  const protocol::RequestId& id) {
  Tournament* t = require(client, request.tournament, id);
  if (!t) return;
  std::erase_if(t->subscribers, [&](const auto& weak) {
    auto subscriber = weak.lock();
    return !subscriber || subscriber == client;
  });
  if (request.on) {
    t->subscribers.push_back(client);
    client->send(frame(protocol::tournament(view(*t), id)));
  } else {
    client->send(frame(protocol::ok(id)));
  }
}

void Tournaments::Impl::subscribe_list(const std::shared_ptr<Client>& client, bool on,
                                       const protocol::RequestId& id) {
  std::erase_if(list_subscribers, [&](const auto& weak) {
    auto subscriber = weak.lock();
    return !subscriber || subscriber == client;
  });
  if (on) {
    list_subscribers.push_back(client);
    client->send(frame(protocol::tournament_list(summaries(), id)));
  } else {
    client->send(frame(protocol::ok(id)));
  }
}

// ---------------------------------------------------------------------------
// Running

void Tournaments::Impl::add_round(Tournament& t, const std::vector<PlannedPairing>& pairings) {
  Round round;
  for (const PlannedPairing& planned : pairings) {
    Pairing pairing{planned.a, planned.b, {}};
    if (planned.b < 0) {
      Slot bye;
      bye.first = planned.a;
      bye.status = "bye";
      pairing.games.push_back(bye);
    } else {
      // Each pair of games shares an opening, colours swapped.
      int opening = -1;
      for (int index = 0; index < t.games_per_pair; ++index) {
        if (index % 2 == 0 && !t.openings.empty()) {
          if (t.deck.empty()) {
            t.deck.resize(t.openings.size());
            for (std::size_t i = 0; i < t.deck.size(); ++i) t.deck[i] = static_cast<int>(i);
            Rng rng(t.seed ^ (0x9E3779B97F4A7C15ull * ++t.deals));
            for (std::size_t i = t.deck.size(); i > 1; --i) {
              std::swap(t.deck[i - 1], t.deck[rng.below(static_cast<std::uint32_t>(i))]);
            }
          }
          opening = t.deck.back();
          t.deck.pop_back();
        }
        Slot slot;
        slot.first = index % 2 == 0 ? planned.a : planned.b;
        slot.second = index % 2 == 0 ? planned.b : planned.a;
        slot.opening = opening;
        pairing.games.push_back(slot);
      }
    }
    round.pairings.push_back(std::move(pairing));
  }
  t.schedule.push_back(std::move(round));
  save_round(t, static_cast<int>(t.schedule.size()));
}

void Tournaments::Impl::pair_next_round(Tournament& t) {
  std::vector<SwissEntrant> field(t.entrants.size());
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) {
        if (slot.status == "bye") {
          field[slot.first].score += 1;
          field[slot.first].byes += 1;
          continue;
        }
        for (int seat = 0; seat < 2; ++seat) {
          SwissEntrant& entrant = field[seat == 0 ? slot.first : slot.second];
          if (slot.status == "draw") entrant.score += 0.5;
          if (slot.status == "win" && slot.winner == seat) entrant.score += 1;
        }
      }
      // Colours count per pairing: the seats of its first game (engine/pairing.h).
      if (pairing.b >= 0) {
        field[pairing.a].opponents.push_back(pairing.b);
        field[pairing.b].opponents.push_back(pairing.a);
        field[pairing.a].colour_balance += 1;
        field[pairing.b].colour_balance -= 1;
        field[pairing.a].last_seat = 1;
        field[pairing.b].last_seat = -1;
      }
    }
  }
  add_round(t, next_swiss_round(field));
}

void Tournaments::Impl::fill(Tournament& t) {
  if (t.status != "running" || stopping) return;
  for (std::size_t r = 0; r < t.schedule.size(); ++r) {
    for (std::size_t p = 0; p < t.schedule[r].pairings.size(); ++p) {
      for (std::size_t i = 0; i < t.schedule[r].pairings[p].games.size(); ++i) {
        if (t.running >= t.concurrency) return;
        Slot& slot = t.schedule[r].pairings[p].games[i];
        if (slot.status != "pending") continue;
        TournamentGameSpec spec;
        spec.slot = {t.id, static_cast<int>(r) + 1, static_cast<int>(p), static_cast<int>(i)};
        spec.tournament = t.name;
        spec.game = t.game;
        spec.players = {t.entrants[slot.first].player, t.entrants[slot.second].player};
        if (slot.opening >= 0) spec.start = t.openings[slot.opening].position;
        spec.clock = t.clock;
        // Ongoing before the lobby starts it: a forfeit at once comes back as
        // a game end that must find the slot running.
        slot.status = "ongoing";
        slot.started_at = unix_seconds();
        spec.started_at = slot.started_at;
        ++t.running;
        auto started = lobby.start_tournament_game(spec);
        if (!started) {
          log_line("tournament " + t.name + ": cannot start a game: " + started.error());
          slot.status = "aborted";
          slot.reason = "error";
          --t.running;
          continue;
        }
        slot.game_id = *started;
      }
    }
  }
  if (t.running > 0) return;
  // Nothing runs and nothing is pending: the next Swiss round, or the end.
  if (t.format == "swiss" && static_cast<int>(t.schedule.size()) < t.rounds_total) {
    pair_next_round(t);
    fill(t);
    return;
  }
  finish_tournament(t);
}

void Tournaments::Impl::finish_tournament(Tournament& t) {
  t.status = "finished";
  t.finished_at = unix_seconds();
  save_status(t);
  rate(t);
  log_line("tournament " + t.name + " finished: " + std::to_string(games_played(t)) + " games");
}

void Tournaments::Impl::record(const GameOver& over) {
  const auto it = by_id.find(over.slot.tournament);
  if (it == by_id.end()) return;
  Tournament& t = *it->second;
  const int round = over.slot.round - 1;
  if (round < 0 || round >= static_cast<int>(t.schedule.size())) return;
  auto& pairings = t.schedule[round].pairings;
  if (over.slot.pairing < 0 || over.slot.pairing >= static_cast<int>(pairings.size())) return;
  auto& games = pairings[over.slot.pairing].games;
  if (over.slot.index < 0 || over.slot.index >= static_cast<int>(games.size())) return;
  Slot& slot = games[over.slot.index];
  if (slot.status != "ongoing") return;
  slot.game_id = over.game_id;
  slot.status = over.status;
  slot.winner = over.winner;
  slot.reason = over.reason;
  slot.moves = over.moves;
  slot.move_ms = over.move_ms;
  slot.bot_ms = over.bot_ms;
  slot.finished_at = over.finished_at;
  // A game resumed after a restart that ends before resume() has counted it
  // was never in `running`.
  if (slot.awaiting_resume) {
    slot.awaiting_resume = false;
  } else {
    --t.running;
  }
  fill(t);
  changed(t);
}

void Tournaments::Impl::changed(Tournament& t) {
  list_changed();  // its status or its count of games played
  std::erase_if(t.subscribers, [](const auto& weak) { return weak.expired(); });
  if (t.subscribers.empty() || t.publish_queued) return;
  t.publish_queued = true;
  const std::int64_t tournament = t.id;
  jobs.post_at(std::max(SteadyClock::now(), t.last_publish + kPublishInterval), [this, tournament] {
    if (const auto it = by_id.find(tournament); it != by_id.end()) publish(*it->second);
  });
}

void Tournaments::Impl::publish(Tournament& t) {
  t.publish_queued = false;
  t.last_publish = SteadyClock::now();
  std::vector<std::shared_ptr<Client>> subscribers;
  for (const auto& weak : t.subscribers) {
    if (auto subscriber = weak.lock()) subscribers.push_back(std::move(subscriber));
  }
  if (subscribers.empty()) return;
  const auto update = frame(protocol::tournament(view(t), {}));
  for (const auto& subscriber : subscribers) subscriber->send(update);
}

void Tournaments::Impl::list_changed() {
  std::erase_if(list_subscribers, [](const auto& weak) { return weak.expired(); });
  if (list_subscribers.empty() || list_publish_queued) return;
  list_publish_queued = true;
  jobs.post_at(std::max(SteadyClock::now(), last_list_publish + kPublishInterval),
               [this] { publish_list(); });
}

void Tournaments::Impl::publish_list() {
  list_publish_queued = false;
  last_list_publish = SteadyClock::now();
  std::vector<std::shared_ptr<Client>> subscribers;
  for (const auto& weak : list_subscribers) {
    if (auto subscriber = weak.lock()) subscribers.push_back(std::move(subscriber));
  }
  if (subscribers.empty()) return;
  const auto update = frame(protocol::tournament_list(summaries(), {}));
  for (const auto& subscriber : subscribers) subscriber->send(update);
}

void Tournaments::Impl::rate(Tournament& t) {
  if (!store) return;
  std::vector<std::string> players;
  for (const Entrant& entrant : t.entrants) players.push_back(entrant.player);
  const auto games = results(t);
  // One rating period: every entrant against its opponents' ratings before it.
  std::vector<BotRating> before(players.size());
  for (std::size_t i = 0; i < players.size(); ++i) {
    auto loaded = store->read<std::optional<BotRating>>(
        [&](sql::Database& db) { return load_bot_rating(db, players[i]); });
    if (loaded && *loaded) before[i] = **loaded;
  }
  const auto after = glicko_period(before, games);
  for (std::size_t i = 0; i < players.size(); ++i) {
    const std::string player = players[i];
    const BotRating rating = after[i];
    store->enqueue([player, rating](GameStore::Statements& db) {
      return save_bot_rating(db.database(), player, rating);
    });
  }
}

// ---------------------------------------------------------------------------
// Views

std::vector<protocol::TournamentSummary> Tournaments::Impl::summaries() const {
  std::vector<protocol::TournamentSummary> list;
  for (const auto& [name, t] : by_name) {
    list.push_back({t->name, t->game, t->format, t->status, iso_utc(t->created_at),
                    static_cast<int>(t->entrants.size()), games_played(*t), games_total(*t)});
  }
  return list;
}

int Tournaments::Impl::games_total(const Tournament& t) {
  const int n = static_cast<int>(t.entrants.size());
  if (t.format == "swiss") return t.rounds_total * (n / 2) * t.games_per_pair;
  int pairings = 0;
  for (const auto& round : fixed_schedule(t.format, n, t.rounds)) {
    for (const PlannedPairing& pairing : round) pairings += pairing.b >= 0;
  }
  return pairings * t.games_per_pair;
}

int Tournaments::Impl::games_played(const Tournament& t) {
  int played = 0;
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) played += slot.finished() && slot.status != "bye";
    }
  }
  return played;
}

std::vector<PlayedGame> Tournaments::Impl::results(const Tournament& t) const {
  std::vector<PlayedGame> games;
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) {
        if (slot.status == "bye") {
          games.push_back({slot.first, -1, 1.0, "bye"});
        } else if (slot.status == "win" || slot.status == "draw") {
          const double first = slot.status == "draw" ? 0.5 : slot.winner == 0 ? 1.0 : 0.0;
          games.push_back({slot.first, slot.second, first, slot.reason});
        }
      }
    }
  }
  return games;
}

protocol::TournamentView Tournaments::Impl::view(const Tournament& t,
                                                 std::optional<RatingAnchor> anchor) {
  protocol::TournamentView v;
  v.name = t.name;
  v.game = t.game;
  v.format = t.format;
  v.status = t.status;
  for (const Entrant& entrant : t.entrants) v.entrants.push_back(entrant.name);
  v.rounds = t.rounds;
  v.games_per_pair = t.games_per_pair;
  v.concurrency = t.concurrency;
  v.clock = {t.clock.move_ms, t.clock.base_ms, t.clock.increment_ms};
  v.openings = t.openings_kind;
  v.seed = t.seed;
  v.created_at = iso_utc(t.created_at);
  v.started_at = iso_utc(t.started_at);
  v.finished_at = iso_utc(t.finished_at);
  v.rounds_total = t.rounds_total;
  v.games_total = games_total(t);
  v.games_played = games_played(t);
  const auto name = [&](int entrant) {
    return entrant < 0 ? std::string() : t.entrants[entrant].name;
  };
  for (std::size_t r = 0; r < t.schedule.size(); ++r) {
    protocol::RoundView round{static_cast<int>(r) + 1, {}};
    bool done = true;
    for (const Pairing& pairing : t.schedule[r].pairings) {
      protocol::PairingView shown{name(pairing.a), name(pairing.b), {}};
      for (const Slot& slot : pairing.games) {
        if (slot.status == "bye") continue;
        done = done && slot.finished();
        int moves = static_cast<int>(slot.moves.size());
        if (slot.status == "ongoing") {
          moves = std::max(0, lobby.moves_played(slot.game_id));
          v.running.push_back(
              {slot.game_id, round.round, {name(slot.first), name(slot.second)}, moves});
        }
        shown.games.push_back({slot.game_id,
                               {name(slot.first), name(slot.second)},
                               slot.opening >= 0 ? t.openings[slot.opening].label : "",
                               slot.status,
                               slot.winner,
                               slot.reason,
                               moves});
      }
      round.pairings.push_back(std::move(shown));
    }
    if (v.round == 0 && !done) v.round = round.round;
    v.schedule.push_back(std::move(round));
  }
  if (v.round == 0) v.round = static_cast<int>(t.schedule.size());
  std::vector<std::string> names;
  for (const Entrant& entrant : t.entrants) names.push_back(entrant.name);
  const Table table = standings_table(names, results(t), {.anchor = anchor});
  v.standings = table.standings;
  v.pairs = table.pairs;
  v.reasons = table.reasons;
  return v;
}

std::vector<protocol::ExportedGame> Tournaments::Impl::exported(const Tournament& t) {
  std::vector<protocol::ExportedGame> games;
  for (std::size_t r = 0; r < t.schedule.size(); ++r) {
    for (std::size_t p = 0; p < t.schedule[r].pairings.size(); ++p) {
      const auto& slots = t.schedule[r].pairings[p].games;
      for (std::size_t i = 0; i < slots.size(); ++i) {
        const Slot& slot = slots[i];
        if (!slot.finished() || slot.status == "bye") continue;
        protocol::ExportedGame game;
        game.game_id = slot.game_id;
        game.round = static_cast<int>(r) + 1;
        game.pairing = static_cast<int>(p);
        game.index = static_cast<int>(i);
        game.players = {t.entrants[slot.first].name, t.entrants[slot.second].name};
        if (slot.opening >= 0) {
          game.start = t.openings[slot.opening].position;
          game.opening = t.openings[slot.opening].label;
        }
        game.moves = slot.moves;
        game.move_ms = slot.move_ms;
        game.bot_ms = slot.bot_ms;
        game.status = slot.status;
        game.winner = slot.winner;
        game.reason = slot.reason;
        game.started_at = iso_utc(slot.started_at);
        game.finished_at = iso_utc(slot.finished_at);
        games.push_back(std::move(game));
      }
    }
  }
  return games;
}

// ---------------------------------------------------------------------------
// Persistence

void Tournaments::Impl::save_tournament(const Tournament& t) {
  if (!store) return;
  nlohmann::json config = {{"rounds", t.rounds},
                           {"games_per_pair", t.games_per_pair},
                           {"concurrency", t.concurrency},
                           {"move_time_ms", t.clock.move_ms},
                           {"clock_base_ms", t.clock.base_ms},
                           {"clock_increment_ms", t.clock.increment_ms},
                           {"openings", t.openings_kind},
                           {"seed", t.seed}};
  if (t.openings_kind == "custom") {
    nlohmann::json positions = nlohmann::json::array();
    for (const Opening& opening : t.openings) positions.push_back(opening.position);
    config["positions"] = positions;
  }
  const std::string text = config.dump();
  std::vector<Entrant> entrants = t.entrants;
  const std::int64_t id = t.id, created = t.created_at;
  const std::string name = t.name, game = t.game, format = t.format, status = t.status;
  store->enqueue([=](GameStore::Statements& db) -> Result<bool> {
    auto inserted = db.run(
        "INSERT INTO tournaments(id, name, game, format, config, status, created_at) "
        "VALUES(?,?,?,?,?,?,?)",
        [&](sql::Statement& s) {
          s.bind(1, id);
          s.bind_text(2, name);
          s.bind_text(3, game);
          s.bind_text(4, format);
          s.bind_text(5, text);
          s.bind_text(6, status);
          s.bind(7, created);
        });
    if (!inserted) return inserted;
    for (std::size_t i = 0; i < entrants.size(); ++i) {
      auto added = db.run(
          "INSERT INTO tournament_entrants(tournament, entrant, player, name) VALUES(?,?,?,?)",
          [&](sql::Statement& s) {
            s.bind(1, id);
            s.bind(2, static_cast<std::int64_t>(i));
            s.bind_text(3, entrants[i].player);
            s.bind_text(4, entrants[i].name);
          });
      if (!added) return added;
    }
    return true;
  });
}

void Tournaments::Impl::save_status(const Tournament& t) {
  if (!store) return;
  const std::int64_t id = t.id, started = t.started_at, finished = t.finished_at;
  const std::string status = t.status;
  store->enqueue([=](GameStore::Statements& db) {
    return db.run("UPDATE tournaments SET status = ?, started_at = ?, finished_at = ? WHERE id = ?",
                  [&](sql::Statement& s) {
                    s.bind_text(1, status);
                    started ? s.bind(2, started) : s.bind_null(2);
                    finished ? s.bind(3, finished) : s.bind_null(3);
                    s.bind(4, id);
                  });
  });
}

void Tournaments::Impl::save_round(const Tournament& t, int round) {
  if (!store) return;
  const std::int64_t id = t.id;
  const Round rows = t.schedule[round - 1];
  store->enqueue([=](GameStore::Statements& db) -> Result<bool> {
    for (std::size_t p = 0; p < rows.pairings.size(); ++p) {
      for (std::size_t i = 0; i < rows.pairings[p].games.size(); ++i) {
        const Slot& slot = rows.pairings[p].games[i];
        auto added = db.run(
            "INSERT INTO tournament_games(tournament, round, pairing, game_index, first, second, "
            "opening, status) VALUES(?,?,?,?,?,?,?,?)",
            [&](sql::Statement& s) {
              s.bind(1, id);
              s.bind(2, static_cast<std::int64_t>(round));
              s.bind(3, static_cast<std::int64_t>(p));
              s.bind(4, static_cast<std::int64_t>(i));
              s.bind(5, static_cast<std::int64_t>(slot.first));
              s.bind(6, static_cast<std::int64_t>(slot.second));
              s.bind(7, static_cast<std::int64_t>(slot.opening));
              s.bind_text(8, slot.status);
            });
        if (!added) return added;
      }
    }
    return true;
  });
}

Result<int> Tournaments::Impl::load() {
  if (!store) return 0;
  return store->read<int>([&](sql::Database& db) -> Result<int> {
    auto tournaments = sql::Statement::prepare(
        db,
        "SELECT id, name, game, format, config, status, created_at, started_at, finished_at "
        "FROM tournaments ORDER BY id");
    if (!tournaments) return make_error(tournaments.error());
    int running = 0;
    while (true) {
      auto row = (*tournaments)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      const auto& r = **tournaments;
      auto t = std::make_unique<Tournament>();
      t->id = r.column_int(0);
      t->name = r.column_text(1);
      t->game = r.column_text(2);
      t->format = r.column_text(3);
      const auto config = nlohmann::json::parse(r.column_text(4), nullptr, false);
      if (!config.is_object()) {
        return make_error("tournament " + t->name + ": its settings are not JSON");
      }
      t->status = r.column_text(5);
      t->created_at = r.column_int(6);
      t->started_at = r.column_int(7);
      t->finished_at = r.column_int(8);
      t->rounds = config.value("rounds", 1);
      t->games_per_pair = config.value("games_per_pair", 2);
      t->concurrency = config.value("concurrency", 4);
      t->clock = {config.value("move_time_ms", std::int64_t{0}),
                  config.value("clock_base_ms", std::int64_t{0}),
                  config.value("clock_increment_ms", std::int64_t{0})};
      t->openings_kind = config.value("openings", std::string("start"));
      t->seed = config.value("seed", std::uint64_t{1});
      if (t->openings_kind == "ballots") {
        t->openings = ballots();
      } else if (t->openings_kind == "custom" && config.contains("positions")) {
        for (const auto& position : config["positions"]) {
          t->openings.push_back({position.get<std::string>(), position.get<std::string>()});
        }
      }
      last_id = std::max(last_id, t->id);
      running += t->status == "running";
      by_id[t->id] = t.get();
      by_name[t->name] = std::move(t);
    }
    auto entrants = sql::Statement::prepare(
        db,
        "SELECT tournament, entrant, player, name FROM tournament_entrants ORDER BY "
        "tournament, entrant");
    if (!entrants) return make_error(entrants.error());
    while (true) {
      auto row = (*entrants)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      const auto it = by_id.find((*entrants)->column_int(0));
      if (it == by_id.end()) continue;
      it->second->entrants.push_back(
          {std::string((*entrants)->column_text(3)), std::string((*entrants)->column_text(2))});
    }
    auto slots = sql::Statement::prepare(
        db,
        "SELECT s.tournament, s.round, s.pairing, s.game_index, s.first, s.second, s.opening, "
        "s.game, s.status, s.winner, s.reason, g.created_at, g.finished_at "
        "FROM tournament_games s LEFT JOIN games g ON g.id = s.game "
        "ORDER BY s.tournament, s.round, s.pairing, s.game_index");
    if (!slots) return make_error(slots.error());
    while (true) {
      auto row = (*slots)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      const auto& r = **slots;
      const auto it = by_id.find(r.column_int(0));
      if (it == by_id.end()) continue;
      Tournament& t = *it->second;
      const auto round = static_cast<std::size_t>(r.column_int(1));
      const auto pairing = static_cast<std::size_t>(r.column_int(2));
      if (round < 1) continue;
      if (t.schedule.size() < round) t.schedule.resize(round);
      auto& pairings = t.schedule[round - 1].pairings;
      Slot slot;
      slot.first = static_cast<int>(r.column_int(4));
      slot.second = static_cast<int>(r.column_int(5));
      slot.opening = static_cast<int>(r.column_int(6));
      if (slot.opening >= static_cast<int>(t.openings.size())) slot.opening = -1;
      slot.game_id = r.column_text(7);
      slot.status = r.column_text(8);
      slot.awaiting_resume = slot.status == "ongoing";
      slot.winner = static_cast<int>(r.column_int(9));
      slot.reason = r.column_text(10);
      slot.started_at = r.column_int(11);  // NULL (not started, not finished): 0
      slot.finished_at = r.column_int(12);
      if (pairings.size() < pairing + 1) {
        pairings.resize(pairing + 1);
        pairings[pairing].a = slot.first;
        pairings[pairing].b = slot.second;
      }
      pairings[pairing].games.push_back(std::move(slot));
    }
    // The finished games' records, for exports.
    auto moves = sql::Statement::prepare(
        db,
        "SELECT s.tournament, s.round, s.pairing, s.game_index, m.move, m.ms, m.bot_ms "
        "FROM tournament_games s JOIN game_moves m ON m.game_id = s.game "
        "WHERE s.status NOT IN ('pending', 'ongoing', 'bye') "
        "ORDER BY s.tournament, s.round, s.pairing, s.game_index, m.ply");
    if (!moves) return make_error(moves.error());
    while (true) {
      auto row = (*moves)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      const auto& r = **moves;
      const auto it = by_id.find(r.column_int(0));
      if (it == by_id.end()) continue;
      Tournament& t = *it->second;
      const auto round = static_cast<std::size_t>(r.column_int(1));
      const auto pairing = static_cast<std::size_t>(r.column_int(2));
      const auto index = static_cast<std::size_t>(r.column_int(3));
      if (round < 1 || round > t.schedule.size() ||
          pairing >= t.schedule[round - 1].pairings.size() ||
          index >= t.schedule[round - 1].pairings[pairing].games.size()) {
        continue;
      }
      Slot& slot = t.schedule[round - 1].pairings[pairing].games[index];
      slot.moves.emplace_back(r.column_text(4));
      slot.move_ms.push_back(r.column_int(5));
      slot.bot_ms.push_back(r.column_is_null(6) ? std::nullopt : std::optional(r.column_int(6)));
    }
    for (auto& [id, t] : by_id) {
      t->rounds_total = planned_rounds(t->format, static_cast<int>(t->entrants.size()), t->rounds);
      // Later pairings (Swiss rounds) draw from a fresh shuffle: as fair, and
      // what was drawn before the restart is in its rows already.
      t->deals = t->schedule.size();
    }
    return running;
  });
}

// ---------------------------------------------------------------------------

Tournaments::Tournaments(Lobby& lobby, GameStore* store)
    : impl_(std::make_unique<Impl>(lobby, store)) {}

Tournaments::~Tournaments() = default;

Result<int> Tournaments::restore() {
  std::promise<Result<int>> loaded;
  impl_->jobs.post([&] { loaded.set_value(impl_->load()); });
  return loaded.get_future().get();
}

void Tournaments::resume() {
  impl_->jobs.post([impl = impl_.get()] {
    for (auto& [id, t] : impl->by_id) {
      if (t->status != "running") continue;
      for (Impl::Round& round : t->schedule) {
        for (Impl::Pairing& pairing : round.pairings) {
          for (Impl::Slot& slot : pairing.games) {
            // Only the games ongoing at the restart: games fill() started
            // since (a resumed game ended first) are counted already.
            if (!slot.awaiting_resume) continue;
            slot.awaiting_resume = false;
            if (slot.status != "ongoing") continue;
            if (impl->lobby.moves_played(slot.game_id) >= 0) {
              ++t->running;  // the lobby resumed it from its moves
            } else {
              slot.status = "pending";  // lost before it was written: played again
              slot.game_id.clear();
            }
          }
        }
      }
      impl->fill(*t);
    }
  });
}

void Tournaments::stop() {
  std::promise<void> stopped;
  impl_->jobs.post([&] {
    impl_->stopping = true;
    stopped.set_value();
  });
  stopped.get_future().wait();
}

void Tournaments::handle(const std::shared_ptr<Client>& client, const protocol::Request& request,
                         bool admin) {
  impl_->jobs.post(
      [impl = impl_.get(), client, request, admin] { impl->serve(client, request, admin); });
}

void Tournaments::game_over(GameOver over) {
  impl_->jobs.post([impl = impl_.get(), over = std::move(over)] { impl->record(over); });
}

}  // namespace tabula::server
