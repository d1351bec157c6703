// What the tournament director asks of the pure tournament modules, in its own
// terms: who plays whom (engine/pairing.h), the standings and ratings
// (engine/standings.h, engine/ratings.h) as the protocol shows them. No state,
// no I/O.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/pairing.h"
#include "engine/ratings.h"
#include "server/accounts.h"
#include "server/protocol.h"
#include "store/records.h"

namespace tabula::server {

// A pairing of a round: `a` takes seat 0 in the pairing's first game (colours
// then alternate); b -1 is a bye for a.
struct PlannedPairing {
  int a = 0, b = -1;
};

// How many rounds a tournament has: a round robin's or gauntlet's cycle times
// `rounds`, or Swiss `rounds`.
int planned_rounds(store::TournamentFormat format, int entrants, int rounds);
// Every round of a round robin or gauntlet, in order (a round robin's byes of
// an odd field are no games and are left out).
std::vector<std::vector<PlannedPairing>> fixed_schedule(store::TournamentFormat format,
                                                        int entrants, int rounds);
// The next Swiss round (engine/pairing.h swiss_round), with its bye if any.
std::vector<PlannedPairing> next_swiss_round(const std::vector<SwissEntrant>& field);

// A result for the standings: a's score (1, 0.5, 0) against b, or a bye for a
// (b -1, worth a win); `reason` is how the game ended ("" on the board).
struct PlayedGame {
  int a = 0, b = -1;
  double score_a = 0;
  std::string reason;
};

struct Table {
  std::vector<protocol::StandingView> standings;
  std::vector<protocol::PairView> pairs;
  std::vector<std::pair<std::string, int>> reasons;  // "null": ended on the board
};
// `ratings`: an anchor (the `tournament` request's, or one a client such as
// tabula tournament standings --anchor recomputes with); by default the
// ratings are centred on 0.
Table standings_table(const std::vector<std::string>& names, const std::vector<PlayedGame>& games,
                      const BradleyTerryOptions& ratings = {});

// One Glicko-2 rating period per tournament: each entrant's rating after it,
// from everyone's ratings before it (byes do not count).
std::vector<BotRating> glicko_period(const std::vector<BotRating>& before,
                                     const std::vector<PlayedGame>& games);

}  // namespace tabula::server
