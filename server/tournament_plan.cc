#include "server/tournament_plan.h"

#include "engine/ratings.h"
#include "engine/standings.h"

namespace tabula::server {
namespace {

std::vector<PlannedPairing> planned(const Round& round) {
  std::vector<PlannedPairing> pairings;
  for (const Pairing& pairing : round.pairings) pairings.push_back({pairing.first, pairing.second});
  return pairings;
}

}  // namespace

int planned_rounds(store::TournamentFormat format, int entrants, int rounds) {
  if (format == store::TournamentFormat::kSwiss) return rounds;
  return static_cast<int>(fixed_schedule(format, entrants, rounds).size());
}

std::vector<std::vector<PlannedPairing>> fixed_schedule(store::TournamentFormat format,
                                                        int entrants, int rounds) {
  const auto schedule = format == store::TournamentFormat::kGauntlet
                            ? gauntlet_schedule(entrants, rounds)
                            : round_robin_schedule(entrants, rounds);
  std::vector<std::vector<PlannedPairing>> rounds_planned;
  for (const Round& round : schedule) rounds_planned.push_back(planned(round));
  return rounds_planned;
}

std::vector<PlannedPairing> next_swiss_round(const std::vector<SwissEntrant>& field) {
  const SwissRound paired = swiss_round(field);
  auto pairings = planned(paired.round);
  if (paired.round.bye) pairings.push_back({*paired.round.bye, -1});
  return pairings;
}

Table standings_table(const std::vector<std::string>& names, const std::vector<PlayedGame>& games,
                      const BradleyTerryOptions& ratings) {
  std::vector<FinishedGame> finished;
  std::vector<int> byes;
  for (const PlayedGame& game : games) {
    if (game.b < 0) {
      byes.push_back(game.a);
    } else {
      finished.push_back(
          {game.a, game.b, game.score_a, game.reason.empty() ? "null" : game.reason});
    }
  }
  const Standings standings = compute_standings(names, finished, byes, ratings);
  Table table;
  for (const StandingsRow& row : standings.standings) {
    // A bye counts as a win (docs/protocol.md): in the row's wins and games.
    table.standings.push_back({row.rank, row.name, row.games + row.byes, row.wins + row.byes,
                               row.draws, row.losses, row.points, row.rating, row.rating_error});
  }
  for (const PairRow& pair : standings.pairs) {
    table.pairs.push_back({names[pair.a], names[pair.b], pair.stats.wins, pair.stats.draws,
                           pair.stats.losses, pair.stats.elo, pair.stats.elo_error,
                           pair.stats.los});
  }
  table.reasons.assign(standings.reasons.begin(), standings.reasons.end());
  return table;
}

std::vector<BotRating> glicko_period(const std::vector<BotRating>& before,
                                     const std::vector<PlayedGame>& games) {
  std::vector<std::vector<Glicko2Game>> period(before.size());
  for (const PlayedGame& game : games) {
    if (game.b < 0) continue;
    period[game.a].push_back({before[game.b].rating, before[game.b].deviation, game.score_a});
    period[game.b].push_back({before[game.a].rating, before[game.a].deviation, 1 - game.score_a});
  }
  std::vector<BotRating> after(before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    const Glicko2Rating updated =
        glicko2_update({before[i].rating, before[i].deviation, before[i].volatility}, period[i]);
    after[i] = {updated.rating, updated.deviation, updated.volatility, before[i].tournaments + 1};
  }
  return after;
}

}  // namespace tabula::server
