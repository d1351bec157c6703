// The standings of a tournament from its finished games: pure, no I/O. What
// `tabula tournament standings --json` prints (issue 12) is these structs; the
// server writes the JSON.
#pragma once

#include <map>
#include <span>
#include <string>
#include <vector>

#include "engine/ratings.h"

namespace tabula {

// One finished game: entrants a and b (indices, a != b), a's score (1 win, 0.5
// draw, 0 loss) and why it ended (counted verbatim in Standings::reasons; pass a
// name such as "rules" for a game the rules ended).
struct FinishedGame {
  int a = 0;
  int b = 0;
  double score_a = 0.5;
  std::string reason;
};

struct StandingsRow {
  int rank = 0;  // 1-based; entrants equal on every tie-break share a rank
  int entrant = 0;
  std::string name;
  int games = 0;  // games played; byes are not games
  int wins = 0;
  int draws = 0;
  int losses = 0;
  int byes = 0;
  double points = 0;  // wins + draws / 2 + byes (a bye is worth one win)
  // Bradley-Terry rating of the whole field (engine/ratings.h) and the half-width of
  // its 95% interval (1.96 standard errors, as elo_error of a pair).
  double rating = 0;
  double rating_error = 0;
  // Tie-breaks. Sonneborn-Berger: the sum over games of the score times the
  // opponent's points. Buchholz: the sum over games of the opponent's points. A
  // bye adds to neither.
  double sonneborn_berger = 0;
  double buchholz = 0;
};

// One pair that played at least one game, listed once with a < b (entrant
// order), counted from a's view.
struct PairRow {
  int a = 0;
  int b = 0;
  MatchStats stats;  // wins, draws, losses, score, elo, elo_error, los
};

struct Standings {
  std::vector<StandingsRow> standings;  // best first
  std::vector<PairRow> pairs;           // by (a, b)
  std::map<std::string, int> reasons;   // games per end reason
  int games_played = 0;
  bool ratings_regularised = false;  // see FieldRatings::regularised
};

// The table. Order: points, then Sonneborn-Berger, then Buchholz, then the points
// scored in the games among the entrants still tied (head to head); entrants equal
// on all four share a rank and keep entrant order. Ratings: bradley_terry over the
// games (byes excluded) with `ratings` (anchor, prior). `byes` lists the entrant of
// each bye (one element per bye). Asserts valid indices and scores in {0, 0.5, 1}.
Standings compute_standings(std::span<const std::string> entrants,
                            std::span<const FinishedGame> games, std::span<const int> byes = {},
                            BradleyTerryOptions ratings = {});

}  // namespace tabula
