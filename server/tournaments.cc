#include "server/tournaments.h"

#include <algorithm>
#include <ctime>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/rng.h"
#include "engine/unix_time.h"
#include "server/ballots_txt.h"
#include "server/log.h"
#include "server/tournament_plan.h"

namespace tabula::server {

using protocol::ErrorCode;
using store::name_of;
using store::SlotStatus;
using store::TournamentFormat;
using store::TournamentStatus;
using SteadyClock = std::chrono::steady_clock;

namespace {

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
  // One game of a pairing: its row of tournament_games (the seats, the
  // opening, the game and its result; the record once finished, for exports)
  // and what only the running director needs.
  struct Slot : store::SlotRecord {
    // Ongoing when the server stopped, and not yet counted in `running` by
    // resume(): its game may end (and be recorded) before resume() runs.
    bool awaiting_resume = false;
    bool finished() const {
      return status != SlotStatus::kPending && status != SlotStatus::kOngoing;
    }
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
    std::string name, game;
    TournamentFormat format = TournamentFormat::kRoundRobin;
    TournamentStatus status = TournamentStatus::kCreated;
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
    bool fill_queued = false;  // a fill() is due once the store takes new games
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
      if (t->status != TournamentStatus::kCreated) {
        client->send(
            frame(protocol::error(ErrorCode::kWrongStatus,
                                  std::string(what) + ": tournament \"" + t->name + "\" is " +
                                      std::string(name_of(t->status)) + ", not created",
                                  id)));
        return;
      }
      start(*t);
    } else if (body->kind == Kind::kCancel) {
      if (t->status == TournamentStatus::kFinished || t->status == TournamentStatus::kCancelled) {
        client->send(
            frame(protocol::error(ErrorCode::kWrongStatus,
                                  std::string(what) + ": tournament \"" + t->name +
                                      "\" has ended (" + std::string(name_of(t->status)) + ")",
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
  log_line("tournament " + t->name + " created: " + std::string(name_of(t->format)) + " of " +
           t->game + ", " + std::to_string(t->entrants.size()) + " entrants");
  Tournament& created = *t;
  by_id[t->id] = t.get();
  by_name[t->name] = std::move(t);
  client->send(frame(protocol::tournament(view(created), id)));
  list_changed();
}

void Tournaments::Impl::start(Tournament& t) {
  t.status = TournamentStatus::kRunning;
  t.started_at = unix_seconds();
  save_status(t);
  log_line("tournament " + t.name + " started");
  if (t.format == TournamentFormat::kSwiss) {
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
  t.status = TournamentStatus::kCancelled;
  t.finished_at = unix_seconds();
  save_status(t);
  log_line("tournament " + t.name + " cancelled");
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) {
        // Each abort comes back as a game end (record), like any other.
        if (slot.status == SlotStatus::kOngoing) lobby.abort_game(slot.game_id, "cancelled");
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
      bye.status = SlotStatus::kBye;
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
        if (slot.status == SlotStatus::kBye) {
          field[slot.first].score += 1;
          field[slot.first].byes += 1;
          continue;
        }
        for (int seat = 0; seat < 2; ++seat) {
          SwissEntrant& entrant = field[seat == 0 ? slot.first : slot.second];
          if (slot.status == SlotStatus::kDraw) entrant.score += 0.5;
          if (slot.status == SlotStatus::kWin && slot.winner == seat) entrant.score += 1;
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
  if (t.status != TournamentStatus::kRunning || stopping) return;
  if (store && !store->accepting_new_games()) {
    // The database is away with the store's queue full: no new game until
    // it drains; look again in a second.
    if (!t.fill_queued) {
      t.fill_queued = true;
      const std::int64_t tournament = t.id;
      jobs.post_at(SteadyClock::now() + std::chrono::seconds(1), [this, tournament] {
        const auto it = by_id.find(tournament);
        if (it == by_id.end()) return;
        it->second->fill_queued = false;
        fill(*it->second);
      });
    }
    return;
  }
  for (std::size_t r = 0; r < t.schedule.size(); ++r) {
    for (std::size_t p = 0; p < t.schedule[r].pairings.size(); ++p) {
      for (std::size_t i = 0; i < t.schedule[r].pairings[p].games.size(); ++i) {
        if (t.running >= t.concurrency) return;
        Slot& slot = t.schedule[r].pairings[p].games[i];
        if (slot.status != SlotStatus::kPending) continue;
        TournamentGameSpec spec;
        spec.slot = {t.id, static_cast<int>(r) + 1, static_cast<int>(p), static_cast<int>(i)};
        spec.tournament = t.name;
        spec.game = t.game;
        spec.players = {t.entrants[slot.first].player, t.entrants[slot.second].player};
        if (slot.opening >= 0) spec.start = t.openings[slot.opening].position;
        spec.clock = t.clock;
        // Ongoing before the lobby starts it: a forfeit at once comes back as
        // a game end that must find the slot running.
        slot.status = SlotStatus::kOngoing;
        slot.started_at = unix_seconds();
        spec.started_at = slot.started_at;
        ++t.running;
        auto started = lobby.start_tournament_game(spec);
        if (!started) {
          log_line("tournament " + t.name + ": cannot start a game: " + started.error());
          slot.status = SlotStatus::kAborted;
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
  if (t.format == TournamentFormat::kSwiss &&
      static_cast<int>(t.schedule.size()) < t.rounds_total) {
    pair_next_round(t);
    fill(t);
    return;
  }
  finish_tournament(t);
}

void Tournaments::Impl::finish_tournament(Tournament& t) {
  t.status = TournamentStatus::kFinished;
  t.finished_at = unix_seconds();
  rate(t);  // the status and the ratings in one write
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
  if (slot.status != SlotStatus::kOngoing) return;
  slot.game_id = over.game_id;
  slot.status = store::slot_status_of(over.status);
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
  // One rating period: every entrant against its opponents' ratings before
  // it, read and written in the store's transaction that finishes the
  // tournament, so the ratings move once whatever the writer repeats.
  store->finish_tournament(t.id, t.finished_at, std::move(players),
                           [games = results(t)](const std::vector<BotRating>& before) {
                             return glicko_period(before, games);
                           });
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
  if (t.format == TournamentFormat::kSwiss) return t.rounds_total * (n / 2) * t.games_per_pair;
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
      for (const Slot& slot : pairing.games) {
        played += slot.finished() && slot.status != SlotStatus::kBye;
      }
    }
  }
  return played;
}

std::vector<PlayedGame> Tournaments::Impl::results(const Tournament& t) const {
  std::vector<PlayedGame> games;
  for (const Round& round : t.schedule) {
    for (const Pairing& pairing : round.pairings) {
      for (const Slot& slot : pairing.games) {
        if (slot.status == SlotStatus::kBye) {
          games.push_back({slot.first, -1, 1.0, "bye"});
        } else if (slot.status == SlotStatus::kWin || slot.status == SlotStatus::kDraw) {
          const double first = slot.status == SlotStatus::kDraw ? 0.5
                               : slot.winner == 0               ? 1.0
                                                                : 0.0;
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
        if (slot.status == SlotStatus::kBye) continue;
        done = done && slot.finished();
        int moves = static_cast<int>(slot.moves.size());
        if (slot.status == SlotStatus::kOngoing) {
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
        if (!slot.finished() || slot.status == SlotStatus::kBye) continue;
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
// Persistence: the director's state to the store's records and back.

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
  store::TournamentRecord record;
  record.id = t.id;
  record.name = t.name;
  record.game = t.game;
  record.format = t.format;
  record.config = config.dump();
  record.status = t.status;
  record.created_at = t.created_at;
  for (const Entrant& entrant : t.entrants)
    record.entrants.push_back({entrant.name, entrant.player});
  store->save_tournament(record);
}

void Tournaments::Impl::save_status(const Tournament& t) {
  if (store) store->save_tournament_status(t.id, t.status, t.started_at, t.finished_at);
}

void Tournaments::Impl::save_round(const Tournament& t, int round) {
  if (!store) return;
  std::vector<store::SlotRecord> rows;
  const Round& paired = t.schedule[round - 1];
  for (std::size_t p = 0; p < paired.pairings.size(); ++p) {
    for (std::size_t i = 0; i < paired.pairings[p].games.size(); ++i) {
      store::SlotRecord row = paired.pairings[p].games[i];
      row.round = round;
      row.pairing = static_cast<int>(p);
      row.index = static_cast<int>(i);
      rows.push_back(std::move(row));
    }
  }
  store->save_round(t.id, std::move(rows));
}

Result<int> Tournaments::Impl::load() {
  if (!store) return 0;
  auto stored = store->load_tournaments();
  if (!stored) return stored.failure();
  int running = 0;
  for (store::StoredTournament& s : *stored) {
    const store::TournamentRecord& r = s.record;
    auto t = std::make_unique<Tournament>();
    t->id = r.id;
    t->name = r.name;
    t->game = r.game;
    t->format = r.format;
    t->status = r.status;
    t->created_at = r.created_at;
    t->started_at = r.started_at;
    t->finished_at = r.finished_at;
    const auto config = nlohmann::json::parse(r.config, nullptr, false);
    if (!config.is_object()) {
      return make_error("tournament " + t->name + ": its settings are not JSON");
    }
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
    for (const auto& entrant : r.entrants) t->entrants.push_back({entrant.name, entrant.player});
    for (store::SlotRecord& row : s.slots) {
      const auto round = static_cast<std::size_t>(row.round);
      const auto pairing = static_cast<std::size_t>(row.pairing);
      if (round < 1) continue;
      if (t->schedule.size() < round) t->schedule.resize(round);
      auto& pairings = t->schedule[round - 1].pairings;
      Slot slot;
      static_cast<store::SlotRecord&>(slot) = std::move(row);
      if (slot.opening >= static_cast<int>(t->openings.size())) slot.opening = -1;
      slot.awaiting_resume = slot.status == SlotStatus::kOngoing;
      if (pairings.size() < pairing + 1) {
        pairings.resize(pairing + 1);
        pairings[pairing].a = slot.first;
        pairings[pairing].b = slot.second;
      }
      pairings[pairing].games.push_back(std::move(slot));
    }
    t->rounds_total = planned_rounds(t->format, static_cast<int>(t->entrants.size()), t->rounds);
    // Later pairings (Swiss rounds) draw from a fresh shuffle: as fair, and
    // what was drawn before the restart is in its rows already.
    t->deals = t->schedule.size();
    last_id = std::max(last_id, t->id);
    running += t->status == TournamentStatus::kRunning;
    by_id[t->id] = t.get();
    by_name[t->name] = std::move(t);
  }
  return running;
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
      if (t->status != TournamentStatus::kRunning) continue;
      for (Impl::Round& round : t->schedule) {
        for (Impl::Pairing& pairing : round.pairings) {
          for (Impl::Slot& slot : pairing.games) {
            // Only the games ongoing at the restart: games fill() started
            // since (a resumed game ended first) are counted already.
            if (!slot.awaiting_resume) continue;
            slot.awaiting_resume = false;
            if (slot.status != SlotStatus::kOngoing) continue;
            if (impl->lobby.moves_played(slot.game_id) >= 0) {
              ++t->running;  // the lobby resumed it from its moves
            } else {
              slot.status = SlotStatus::kPending;  // lost before it was written: played again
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
