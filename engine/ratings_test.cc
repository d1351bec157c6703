// Ratings against published numbers and closed forms: the cutechess/fastchess match
// vector of /work/shared/REFERENCES.md, Glickman's Glicko-2 example, the two-player
// Bradley-Terry solution 400 log10(p/(1-p)), and recovery of known ratings from
// games drawn with a seeded generator.
#include "engine/ratings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/rng.h"

namespace tabula {
namespace {

// ---------------------------------------------------------------------------
// match_stats

TEST(MatchStats, ReferenceVector) {
  // REFERENCES.md "Ratings": W136 L96 D111 -> +40.70 +- 30.43 Elo, LOS 99.60%.
  const MatchStats stats = match_stats(136, 111, 96);
  EXPECT_EQ(stats.games, 343);
  EXPECT_NEAR(stats.score, 191.5 / 343, 1e-12);
  ASSERT_TRUE(stats.elo && stats.elo_error);
  EXPECT_NEAR(*stats.elo, 40.70, 0.005);
  EXPECT_NEAR(*stats.elo_error, 30.43, 0.005);
  EXPECT_NEAR(100 * stats.los, 99.60, 0.005);
}

TEST(MatchStats, MirrorsForTheOtherSide) {
  const MatchStats a = match_stats(136, 111, 96);
  const MatchStats b = match_stats(96, 111, 136);
  EXPECT_NEAR(*a.elo, -*b.elo, 1e-9);
  EXPECT_NEAR(*a.elo_error, *b.elo_error, 1e-9);
  EXPECT_NEAR(a.los + b.los, 1.0, 1e-12);
}

TEST(MatchStats, EloCurve) {
  // 75% is 400 log10(3) Elo; the two functions invert each other.
  EXPECT_NEAR(elo_difference(0.75), 400 * std::log10(3.0), 1e-9);
  EXPECT_NEAR(elo_difference(0.75), 190.848501, 1e-6);
  for (double d : {-800.0, -190.0, 0.0, 35.5, 600.0})
    EXPECT_NEAR(elo_difference(expected_score(d)), d, 1e-9);
}

TEST(MatchStats, DegenerateCasesAreFiniteOrEmpty) {
  const MatchStats none = match_stats(0, 0, 0);
  EXPECT_EQ(none.games, 0);
  EXPECT_EQ(none.score, 0.5);
  EXPECT_FALSE(none.elo);
  EXPECT_FALSE(none.elo_error);
  EXPECT_EQ(none.los, 0.5);

  const MatchStats all_wins = match_stats(10, 0, 0);
  EXPECT_EQ(all_wins.score, 1.0);
  EXPECT_FALSE(all_wins.elo);
  EXPECT_FALSE(all_wins.elo_error);
  EXPECT_EQ(all_wins.los, 1.0);

  const MatchStats all_losses = match_stats(0, 0, 7);
  EXPECT_EQ(all_losses.score, 0.0);
  EXPECT_FALSE(all_losses.elo);
  EXPECT_EQ(all_losses.los, 0.0);

  const MatchStats all_draws = match_stats(0, 12, 0);
  EXPECT_EQ(all_draws.score, 0.5);
  ASSERT_TRUE(all_draws.elo && all_draws.elo_error);
  EXPECT_EQ(*all_draws.elo, 0.0);
  EXPECT_EQ(*all_draws.elo_error, 0.0);
  EXPECT_EQ(all_draws.los, 0.5);

  // 10 wins and a draw: the Elo exists, but the upper 95% bound passes score 1.
  const MatchStats lopsided = match_stats(10, 1, 0);
  ASSERT_TRUE(lopsided.elo);
  EXPECT_NEAR(*lopsided.elo, elo_difference(10.5 / 11), 1e-9);
  EXPECT_FALSE(lopsided.elo_error);
  EXPECT_TRUE(std::isfinite(lopsided.los));
  EXPECT_GT(lopsided.los, 0.99);
}

// ---------------------------------------------------------------------------
// bradley_terry

std::vector<GameResult> repeat(GameResult game, int times) {
  return std::vector<GameResult>(times, game);
}

TEST(BradleyTerry, TwoEntrantsAtSeventyFivePercent) {
  // 3 wins, 1 loss: the estimate solves p = 0.75 exactly, d = 400 log10 3 = 190.85.
  std::vector<GameResult> games = repeat({0, 1, 1.0}, 3);
  games.push_back({0, 1, 0.0});
  const FieldRatings fit = bradley_terry(2, games);
  EXPECT_FALSE(fit.regularised);
  const double difference = fit.entrants[0].rating - fit.entrants[1].rating;
  EXPECT_NEAR(difference, 190.85, 0.005);
  EXPECT_NEAR(difference, 400 * std::log10(3.0), 1e-6);
  EXPECT_NEAR(fit.entrants[0].rating + fit.entrants[1].rating, 0.0, 1e-9);
  // Var(d) = 1/(N p (1-p)) in natural units: 1/(4 * 3/16), on the Elo scale times
  // (400/ln 10)^2; each centred rating carries half of d's error.
  const double error_of_difference = 400 / std::log(10.0) / std::sqrt(4 * 0.75 * 0.25);
  EXPECT_NEAR(fit.entrants[0].standard_error, error_of_difference / 2, 1e-6);
  EXPECT_NEAR(fit.entrants[1].standard_error, error_of_difference / 2, 1e-6);

  // A win and a draw is also 75%: a draw counts half a win each way.
  const FieldRatings drawn = bradley_terry(2, std::vector<GameResult>{{0, 1, 1.0}, {1, 0, 0.5}});
  EXPECT_NEAR(drawn.entrants[0].rating - drawn.entrants[1].rating, 190.85, 0.005);
}

TEST(BradleyTerry, SatisfiesTheScoreEquations) {
  // At the maximum-likelihood estimate every entrant's expected score equals its
  // actual score (Zermelo 1929), independently of how the fit got there.
  Rng rng(7);
  std::vector<GameResult> games;
  for (int k = 0; k < 300; ++k) {
    const int a = static_cast<int>(rng.below(5));
    const int b = (a + 1 + static_cast<int>(rng.below(4))) % 5;
    games.push_back({a, b, 0.5 * rng.below(3)});
  }
  const FieldRatings fit = bradley_terry(5, games);
  ASSERT_FALSE(fit.regularised);
  std::vector<double> actual(5, 0.0), expected(5, 0.0);
  for (const GameResult& g : games) {
    const double p = expected_score(fit.entrants[g.a].rating - fit.entrants[g.b].rating);
    actual[g.a] += g.score_a;
    actual[g.b] += 1 - g.score_a;
    expected[g.a] += p;
    expected[g.b] += 1 - p;
  }
  double mean = 0;
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(expected[i], actual[i], 1e-6) << "entrant " << i;
    mean += fit.entrants[i].rating / 5;
  }
  EXPECT_NEAR(mean, 0.0, 1e-9);
}

// Draws a game between ratings ra and rb with the expected score of the model:
// a draw with probability min(p, 1-p)/2, the rest split so that E[score] = p.
GameResult draw_game(Rng& rng, int a, int b, double ra, double rb) {
  const double p = expected_score(ra - rb);
  const double draw = 0.5 * std::min(p, 1 - p);
  const double u = rng.uniform();
  const double score = u < p - draw / 2 ? 1.0 : u < p + draw / 2 ? 0.5 : 0.0;
  return {a, b, score};
}

TEST(BradleyTerry, RecoversKnownRatingsWithinTheirErrors) {
  const std::vector<double> truth = {-320, -150, -40, 60, 170, 280};  // mean 0
  const int n = static_cast<int>(truth.size());
  int within_two = 0, checks = 0;
  double sum_z2 = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng(seed);
    std::vector<GameResult> games;
    for (int round = 0; round < 40; ++round)
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) games.push_back(draw_game(rng, a, b, truth[a], truth[b]));
    const FieldRatings fit = bradley_terry(n, games);
    ASSERT_FALSE(fit.regularised);
    for (int i = 0; i < n; ++i) {
      const double z = (fit.entrants[i].rating - truth[i]) / fit.entrants[i].standard_error;
      EXPECT_LT(std::abs(z), 4.0) << "seed " << seed << " entrant " << i;
      within_two += std::abs(z) < 2;
      sum_z2 += z * z;
      ++checks;
    }
  }
  // A calibrated error puts ~95% within 2 sigma and the mean square z near 1
  // (the centred ratings sum to 0, so slightly below: (n-1)/n).
  EXPECT_GE(within_two, checks * 88 / 100);
  EXPECT_GT(sum_z2 / checks, 0.6);
  EXPECT_LT(sum_z2 / checks, 1.4);
}

TEST(BradleyTerry, AnchorShiftsEverything) {
  Rng rng(3);
  const std::vector<double> truth = {-200, 0, 100, 250};
  std::vector<GameResult> games;
  for (int round = 0; round < 30; ++round)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) games.push_back(draw_game(rng, a, b, truth[a], truth[b]));
  const FieldRatings centred = bradley_terry(4, games);
  const FieldRatings anchored = bradley_terry(4, games, {.anchor = RatingAnchor{2, 1500}});
  EXPECT_NEAR(anchored.entrants[2].rating, 1500, 1e-9);
  EXPECT_EQ(anchored.entrants[2].standard_error, 0.0);
  const double shift = 1500 - centred.entrants[2].rating;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(anchored.entrants[i].rating, centred.entrants[i].rating + shift, 1e-6);
    if (i != 2) {
      EXPECT_GT(anchored.entrants[i].standard_error, 0.0);
    }
  }
  // Relative to a fixed entrant the others are less certain than relative to the
  // mean, which averages over four.
  EXPECT_GT(anchored.entrants[0].standard_error, centred.entrants[0].standard_error);
}

TEST(BradleyTerry, PerfectScoreIsRegularisedAndFinite) {
  // Entrant 0 beats everyone; 1 and 2 split. The plain estimate sends 0 to infinity.
  std::vector<GameResult> games = repeat({0, 1, 1.0}, 4);
  for (const GameResult& g : repeat({2, 0, 0.0}, 4)) games.push_back(g);
  games.push_back({1, 2, 1.0});
  games.push_back({1, 2, 0.0});
  const FieldRatings fit = bradley_terry(3, games);
  EXPECT_TRUE(fit.regularised);
  for (const FieldRating& r : fit.entrants) {
    EXPECT_TRUE(std::isfinite(r.rating));
    EXPECT_TRUE(std::isfinite(r.standard_error));
    EXPECT_GT(r.standard_error, 0.0);
  }
  EXPECT_GT(fit.entrants[0].rating, fit.entrants[1].rating + 150);
  EXPECT_NEAR(fit.entrants[1].rating, fit.entrants[2].rating, 1e-6);
  // More wins, more rating: the prior is weak, not a cap.
  for (const GameResult& g : repeat({0, 1, 1.0}, 20)) games.push_back(g);
  const FieldRatings more = bradley_terry(3, games);
  EXPECT_GT(more.entrants[0].rating - more.entrants[1].rating,
            fit.entrants[0].rating - fit.entrants[1].rating);
}

TEST(BradleyTerry, DisconnectedPoolsAndIdleEntrants) {
  // {0, 1} and {2, 3} never meet; 4 plays nobody.
  std::vector<GameResult> games;
  for (int k = 0; k < 10; ++k) {
    games.push_back({0, 1, k < 7 ? 1.0 : 0.0});
    games.push_back({2, 3, k < 5 ? 1.0 : 0.5});
  }
  const FieldRatings fit = bradley_terry(5, games);
  EXPECT_TRUE(fit.regularised);
  for (const FieldRating& r : fit.entrants) {
    EXPECT_TRUE(std::isfinite(r.rating));
    EXPECT_TRUE(std::isfinite(r.standard_error));
  }
  EXPECT_GT(fit.entrants[0].rating, fit.entrants[1].rating);
  EXPECT_GT(fit.entrants[2].rating, fit.entrants[3].rating);
  // The idle entrant sits at the mean of the prior, uncertain by hundreds of Elo.
  EXPECT_GT(fit.entrants[4].standard_error, 200.0);
  double mean = 0;
  for (const FieldRating& r : fit.entrants) mean += r.rating / 5;
  EXPECT_NEAR(mean, 0.0, 1e-9);
}

TEST(BradleyTerry, EmptyFields) {
  EXPECT_TRUE(bradley_terry(0, {}).entrants.empty());
  const FieldRatings one = bradley_terry(1, {});
  ASSERT_EQ(one.entrants.size(), 1u);
  EXPECT_EQ(one.entrants[0].rating, 0.0);
  const FieldRatings idle = bradley_terry(3, {}, {.anchor = RatingAnchor{0, 1000}});
  for (const FieldRating& r : idle.entrants) EXPECT_NEAR(r.rating, 1000, 1e-9);
}

// ---------------------------------------------------------------------------
// glicko2_update

TEST(Glicko2, GlickmansExample) {
  // Glickman, "Example of the Glicko-2 system" (2013), section "Example calculation".
  const std::vector<Glicko2Game> games = {{1400, 30, 1}, {1550, 100, 0}, {1700, 300, 0}};
  const Glicko2Rating updated = glicko2_update({1500, 200, 0.06}, games, 0.5);
  EXPECT_NEAR(updated.rating, 1464.05, 0.005);
  EXPECT_NEAR(updated.deviation, 151.52, 0.005);
  // The paper prints sigma' = 0.05999, truncated: the value is 0.059996.
  EXPECT_GE(updated.volatility, 0.05999);
  EXPECT_LT(updated.volatility, 0.06000);
}

TEST(Glicko2, NoGamesOnlyGrowsTheDeviation) {
  // phi' = sqrt(phi^2 + sigma^2) on the Glicko-2 scale (step 6 of the paper).
  const Glicko2Rating updated = glicko2_update({1500, 200, 0.06}, {});
  EXPECT_EQ(updated.rating, 1500);
  EXPECT_EQ(updated.volatility, 0.06);
  const double phi = 200 / 173.7178;
  EXPECT_NEAR(updated.deviation, 173.7178 * std::sqrt(phi * phi + 0.06 * 0.06), 1e-9);
  EXPECT_NEAR(updated.deviation, 200.27, 0.005);
}

TEST(Glicko2, WinsRaiseAndLossesLower) {
  const std::vector<Glicko2Game> wins = {{1500, 100, 1}, {1600, 100, 1}};
  const std::vector<Glicko2Game> losses = {{1500, 100, 0}, {1400, 100, 0}};
  EXPECT_GT(glicko2_update({}, wins).rating, 1500);
  EXPECT_LT(glicko2_update({}, losses).rating, 1500);
  EXPECT_LT(glicko2_update({}, wins).deviation, 350);
}

}  // namespace
}  // namespace tabula
