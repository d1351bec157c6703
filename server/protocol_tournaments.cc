// The tournament messages of protocol v1 (docs/protocol.md, "Tournaments"):
// the tournament object, the list and the export. The same writer as every
// other message (server/json_writer.h).
#include "server/json_writer.h"
#include "server/protocol.h"

namespace tabula::server::protocol {
namespace {

Writer& value_or_null(Writer& out, const std::optional<double>& number) {
  return number ? out.value(*number) : out.null();
}

Writer& players(Writer& out, const std::array<std::string, 2>& names) {
  out.begin_array();
  for (const std::string& name : names) out.value_or_null(name);
  return out.end_array();
}

void write_clock(Writer& out, const ClockSpec& clock) {
  out.key("move_time_ms").value(clock.move_ms);
  out.key("clock");
  if (clock.base_ms > 0) {
    out.begin_object();
    out.key("base_ms").value(clock.base_ms);
    out.key("increment_ms").value(clock.increment_ms);
    out.end_object();
  } else {
    out.null();
  }
}

void write_schedule(Writer& out, const std::vector<RoundView>& schedule) {
  out.key("schedule").begin_array();
  for (const RoundView& round : schedule) {
    out.begin_object();
    out.key("round").value(round.round);
    out.key("pairings").begin_array();
    for (const PairingView& pairing : round.pairings) {
      out.begin_object();
      out.key("a").value(pairing.a);
      out.key("b").value_or_null(pairing.b);
      if (pairing.b.empty()) out.key("bye").value(true);
      out.key("games").begin_array();
      for (const TournamentGameView& game : pairing.games) {
        out.begin_object();
        out.key("game_id").value_or_null(game.game_id);
        out.key("players");
        players(out, game.players);
        out.key("opening").value_or_null(game.opening);
        out.key("status").value(store::name_of(game.status));
        out.key("winner").value_or_null(game.winner);
        out.key("reason").value_or_null(game.reason);
        out.key("moves").value(game.moves);
        out.end_object();
      }
      out.end_array();
      out.end_object();
    }
    out.end_array();
    out.end_object();
  }
  out.end_array();
}

}  // namespace

std::string result_text(store::SlotStatus status, int winner) {
  if (status == store::SlotStatus::kDraw) return "1/2-1/2";
  if (status == store::SlotStatus::kWin) return winner == 0 ? "1-0" : "0-1";
  return "*";
}

std::string tournament(const TournamentView& view, const RequestId& id) {
  Writer out = message("tournament");
  out.key("name").value(view.name);
  out.key("game").value(view.game);
  out.key("format").value(store::name_of(view.format));
  out.key("status").value(store::name_of(view.status));
  out.key("entrants").value(view.entrants);
  out.key("rounds").value(view.rounds);
  out.key("games_per_pair").value(view.games_per_pair);
  write_clock(out, view.clock);
  out.key("concurrency").value(view.concurrency);
  out.key("openings").value(view.openings);
  out.key("seed").value(static_cast<std::int64_t>(view.seed));
  out.key("created_at").value_or_null(view.created_at);
  out.key("started_at").value_or_null(view.started_at);
  out.key("finished_at").value_or_null(view.finished_at);
  out.key("round").value(view.round);
  out.key("rounds_total").value(view.rounds_total);
  out.key("games_played").value(view.games_played);
  out.key("games_total").value(view.games_total);
  out.key("standings").begin_array();
  for (const StandingView& row : view.standings) {
    out.begin_object();
    out.key("rank").value(row.rank);
    out.key("name").value(row.name);
    out.key("games").value(row.games);
    out.key("wins").value(row.wins);
    out.key("draws").value(row.draws);
    out.key("losses").value(row.losses);
    out.key("points").value(row.points);
    out.key("rating").value(row.rating);
    out.key("rating_error").value(row.rating_error);
    out.end_object();
  }
  out.end_array();
  out.key("pairs").begin_array();
  for (const PairView& pair : view.pairs) {
    out.begin_object();
    out.key("a").value(pair.a);
    out.key("b").value(pair.b);
    out.key("wins").value(pair.wins);
    out.key("draws").value(pair.draws);
    out.key("losses").value(pair.losses);
    out.key("elo");
    value_or_null(out, pair.elo);
    out.key("elo_error");
    value_or_null(out, pair.elo_error);
    out.key("los").value(pair.los);
    out.end_object();
  }
  out.end_array();
  out.key("reasons").begin_object();
  for (const auto& [reason, count] : view.reasons) out.key(reason).value(count);
  out.end_object();
  write_schedule(out, view.schedule);
  out.key("running").begin_array();
  for (const RunningGameView& game : view.running) {
    out.begin_object();
    out.key("game_id").value(game.game_id);
    out.key("round").value(game.round);
    out.key("players");
    players(out, game.players);
    out.key("moves").value(game.moves);
    out.end_object();
  }
  out.end_array();
  return end_message(out, id);
}

std::string tournament_list(const std::vector<TournamentSummary>& list, const RequestId& id) {
  Writer out = message("tournament_list");
  out.key("tournaments").begin_array();
  for (const TournamentSummary& entry : list) {
    out.begin_object();
    out.key("name").value(entry.name);
    out.key("game").value(entry.game);
    out.key("format").value(store::name_of(entry.format));
    out.key("status").value(store::name_of(entry.status));
    out.key("entrants").value(entry.entrants);
    out.key("games_played").value(entry.games_played);
    out.key("games_total").value(entry.games_total);
    out.key("created_at").value_or_null(entry.created_at);
    out.end_object();
  }
  out.end_array();
  return end_message(out, id);
}

std::string tournament_export(const std::string& name, const std::string& game,
                              const std::vector<ExportedGame>& games, const RequestId& id) {
  Writer out = message("tournament_export");
  out.key("name").value(name);
  out.key("game").value(game);
  out.key("games").begin_array();
  for (const ExportedGame& exported : games) {
    out.begin_object();
    out.key("game_id").value(exported.game_id);
    out.key("round").value(exported.round);
    out.key("pairing").value(exported.pairing);
    out.key("index").value(exported.index);
    out.key("players");
    players(out, exported.players);
    out.key("start").value_or_null(exported.start);
    out.key("opening").value_or_null(exported.opening);
    out.key("moves").value(exported.moves);
    out.key("move_ms").begin_array();
    for (std::int64_t ms : exported.move_ms) out.value(ms);
    out.end_array();
    out.key("bot_ms").begin_array();
    for (const auto& ms : exported.bot_ms) ms ? out.value(*ms) : out.null();
    out.end_array();
    out.key("status").value(store::name_of(exported.status));
    out.key("winner").value_or_null(exported.winner);
    out.key("reason").value_or_null(exported.reason);
    out.key("result").value(result_text(exported.status, exported.winner));
    out.key("started_at").value_or_null(exported.started_at);
    out.key("finished_at").value_or_null(exported.finished_at);
    out.end_object();
  }
  out.end_array();
  return end_message(out, id);
}

}  // namespace tabula::server::protocol
