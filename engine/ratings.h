// Ratings for tournaments: pure functions, no I/O. Three estimators:
//  - match_stats: one pair's W/D/L as cutechess-cli and fastchess report it (score,
//    Elo difference with its 95% error, likelihood of superiority);
//  - bradley_terry: the whole field at once, a maximum-likelihood Bradley-Terry fit
//    on the Elo scale with a standard error per entrant;
//  - glicko2_update: one rating period of Glickman's Glicko-2, for ratings kept
//    across tournaments.
// Every value returned is finite or an empty optional, so it can be written to JSON
// as a number or null; nothing here produces NaN or infinity.
#pragma once

#include <optional>
#include <span>
#include <vector>

namespace tabula {

// ---------------------------------------------------------------------------
// Per pair (cutechess-cli / fastchess)

// The Elo difference that makes `score` the expected score of the stronger side:
// -400 log10(1/score - 1), the inverse of the logistic Elo curve. Finite for
// score in (0, 1); asserts otherwise.
double elo_difference(double score);

// The expected score of a player rated `difference` Elo above its opponent:
// 1 / (1 + 10^(-difference/400)).
double expected_score(double difference);

// A match between two entrants, from the first one's view.
struct MatchStats {
  int wins = 0;
  int draws = 0;
  int losses = 0;
  int games = 0;
  // (W + D/2) / N; 0.5 when there are no games.
  double score = 0.5;
  // elo_difference(score). Empty when it is not finite: no games, all wins
  // (score 1, +infinity) or all losses (score 0, -infinity).
  std::optional<double> elo;
  // Half the width of the 95% interval of `elo`. Empty when `elo` is empty or the
  // interval reaches score 0 or 1 (a lopsided short match: the bound is infinite).
  // All draws give elo 0 and error 0: the per-game variance is zero.
  std::optional<double> elo_error;
  // Likelihood of superiority, in [0, 1]: 0.5 with no games or no variance around a
  // 0.5 score (all draws), 1 for all wins, 0 for all losses.
  double los = 0.5;
};

// The formulas of fastchess's EloWDL (elo_wdl.cpp; cutechess-cli's elo.cpp computes the
// same Elo and error), as written in /work/shared/REFERENCES.md "Ratings":
//   s = (W + D/2)/N,  v = (W(1-s)^2 + D(1/2-s)^2 + L s^2)/N  (per-game variance),
//   elo = elo_difference(s),
//   error = [elo_difference(s + 1.96 sqrt(v/N)) - elo_difference(s - 1.96 sqrt(v/N))]/2,
//   los = (1 + erf((s - 1/2) / sqrt(2 v/N))) / 2.
// W136 L96 D111 gives +40.70 +- 30.43, LOS 99.60%. (cutechess-cli's LOS uses W and L
// only, (1 + erf((W-L)/sqrt(2(W+L))))/2, and gives 99.57% there.) Counts must be >= 0.
MatchStats match_stats(int wins, int draws, int losses);

// ---------------------------------------------------------------------------
// Whole field (Bradley-Terry)

// One finished game between entrants a and b (indices into the field, a != b);
// score_a is a's result: 1 win, 0.5 draw, 0 loss (any value in [0, 1] is allowed;
// a draw counts as half a win each way).
struct GameResult {
  int a = 0;
  int b = 0;
  double score_a = 0.5;
};

// Fix entrant `entrant` at `rating` instead of centring the field on 0.
struct RatingAnchor {
  int entrant = 0;
  double rating = 0;
};

struct BradleyTerryOptions {
  std::optional<RatingAnchor> anchor;
  // Strength of the regularisation used when the maximum-likelihood estimate does
  // not exist (see bradley_terry): virtual draws of each entrant against a virtual
  // opponent at the field's mean. Must be > 0.
  double prior_draws = 1.0;
};

struct FieldRating {
  double rating = 0;          // Elo scale
  double standard_error = 0;  // one standard error (68%); multiply by 1.96 for 95%
};

struct FieldRatings {
  std::vector<FieldRating> entrants;  // in entrant order
  // True when the plain maximum-likelihood estimate does not exist and the prior
  // was added: an entrant that never lost or never won, a pool that never met the
  // rest, an entrant without games.
  bool regularised = false;
};

// The Bradley-Terry model on the Elo scale: P(a beats b) = expected_score(Ra - Rb),
// with a draw worth half a win to each side (the likelihood of a game is
// p^s (1-p)^(1-s); BayesElo instead models draws with a draw parameter). Fitted by
// Newton's method on the concave log-likelihood, to 1e-9 Elo.
//
// Existence: the maximum-likelihood estimate exists and is unique iff for every split
// of the field into two non-empty groups each group scored something against the
// other (the digraph "i scored > 0 against j" is strongly connected; Zermelo 1929,
// Ford 1957, Hunter 2004 "MM algorithms for generalized Bradley-Terry models",
// Assumption 1). Then the result is that estimate, exactly. Otherwise (a perfect or
// zero score, disconnected pools, an entrant without games) the fit adds, for every
// entrant, `prior_draws` virtual draws against a virtual opponent fixed at rating 0
// (the idea of BayesElo's "prior" command, virtual draws, R. Coulom), which keeps
// every rating finite, and sets `regularised`. Bayesian in effect: the result is
// then the posterior mode under that prior, not a maximum-likelihood estimate.
//
// Normalisation: ratings average 0, or the anchor entrant has the anchor rating and
// everything shifts with it. Errors come from the inverse of the observed Fisher
// information (the negative Hessian of the log-likelihood) at the estimate: the
// standard error of each rating minus the field's mean (or minus the anchor; the
// anchor's own error is 0). For two entrants each error is half that of their
// difference. Requires entrants >= 0 and valid indices; no games gives all 0.
FieldRatings bradley_terry(int entrants, std::span<const GameResult> games,
                           BradleyTerryOptions options = {});

// ---------------------------------------------------------------------------
// Across tournaments (Glicko-2)

struct Glicko2Rating {
  double rating = 1500;
  double deviation = 350;    // RD
  double volatility = 0.06;  // sigma
};

// One game of the rating period: the opponent's rating and RD before the period,
// and the player's score (1 win, 0.5 draw, 0 loss).
struct Glicko2Game {
  double opponent_rating = 1500;
  double opponent_deviation = 350;
  double score = 0.5;
};

// One rating period of Glicko-2 (Glickman, "Example of the Glicko-2 system", 2013,
// steps 1-8, with the Illinois variant of regula falsi for the new volatility at
// tolerance 1e-6). tau (the system constant, > 0) limits how fast volatility
// changes; Glickman suggests 0.3 to 1.2. With no games only the deviation grows:
// RD' = sqrt(RD^2 + sigma^2) on the Glicko-2 scale. The paper's example gives
// r' 1464.05, RD' 151.52, sigma' 0.05999.
Glicko2Rating glicko2_update(Glicko2Rating player, std::span<const Glicko2Game> games,
                             double tau = 0.5);

}  // namespace tabula
