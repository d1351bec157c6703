// Standings on small tournaments worked out by hand: points, W/D/L, byes,
// Sonneborn-Berger and Buchholz, head to head, shared ranks, per-pair statistics
// and reasons; ratings agree with the Bradley-Terry closed form for two entrants.
#include "engine/standings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace tabula {
namespace {

const StandingsRow& row_of(const Standings& s, int entrant) {
  for (const StandingsRow& row : s.standings)
    if (row.entrant == entrant) return row;
  ADD_FAILURE() << "no row for entrant " << entrant;
  return s.standings.front();
}

TEST(Standings, RoundRobinByHand) {
  // A 1-0 B, A = C, A 1-0 D, B 1-0 C, B = D, D 1-0 C (entrant order A B C D).
  // Points A 2.5, B 1.5, C 0.5, D 1.5.
  // SB: A = 1.5 + 0.5/2 + 1.5 = 3.25; B = 0.5 + 1.5/2 = 1.25; D = 1.5/2 + 0.5 = 1.25;
  //     C = 2.5/2 = 1.25. Buchholz: A 3.5, B 4.5, D 4.5, C 5.5.
  // B and D are equal on all of it and drew each other: they share rank 2.
  const std::vector<std::string> names = {"A", "B", "C", "D"};
  const std::vector<FinishedGame> games = {{0, 1, 1, "rules"},        {2, 0, 0.5, "forty_move"},
                                           {0, 3, 1, "timeout"},      {1, 2, 1, "rules"},
                                           {3, 1, 0.5, "repetition"}, {3, 2, 1, "rules"}};
  const Standings s = compute_standings(names, games);
  ASSERT_EQ(s.standings.size(), 4u);
  EXPECT_EQ(s.games_played, 6);
  std::vector<std::pair<std::string, int>> table;
  for (const StandingsRow& row : s.standings) table.push_back({row.name, row.rank});
  EXPECT_EQ(table,
            (std::vector<std::pair<std::string, int>>{{"A", 1}, {"B", 2}, {"D", 2}, {"C", 4}}));

  const StandingsRow& a = row_of(s, 0);
  EXPECT_EQ(a.games, 3);
  EXPECT_EQ(a.wins, 2);
  EXPECT_EQ(a.draws, 1);
  EXPECT_EQ(a.losses, 0);
  EXPECT_EQ(a.points, 2.5);
  EXPECT_EQ(a.sonneborn_berger, 3.25);
  EXPECT_EQ(a.buchholz, 3.5);
  const StandingsRow& c = row_of(s, 2);
  EXPECT_EQ(c.points, 0.5);
  EXPECT_EQ(c.sonneborn_berger, 1.25);
  EXPECT_EQ(c.buchholz, 5.5);
  EXPECT_EQ(row_of(s, 1).sonneborn_berger, 1.25);
  EXPECT_EQ(row_of(s, 3).buchholz, 4.5);

  // Each pair once, a < b, from a's view: C-A was recorded with C first.
  ASSERT_EQ(s.pairs.size(), 6u);
  EXPECT_EQ(s.pairs[1].a, 0);
  EXPECT_EQ(s.pairs[1].b, 2);
  EXPECT_EQ(s.pairs[1].stats.draws, 1);
  EXPECT_EQ(s.pairs[5].a, 2);
  EXPECT_EQ(s.pairs[5].b, 3);
  EXPECT_EQ(s.pairs[5].stats.losses, 1);  // D beat C
  EXPECT_FALSE(s.pairs[5].stats.elo);     // one loss: -infinity, reported empty

  EXPECT_EQ(s.reasons, (std::map<std::string, int>{
                           {"forty_move", 1}, {"repetition", 1}, {"rules", 3}, {"timeout", 1}}));
  // A never lost, but C drew A (half a win each way), so the plain estimate exists.
  EXPECT_FALSE(s.ratings_regularised);
  for (const StandingsRow& row : s.standings) {
    EXPECT_TRUE(std::isfinite(row.rating) && std::isfinite(row.rating_error));
    EXPECT_LE(row.rating, a.rating);
  }
}

TEST(Standings, HeadToHeadBreaksWhatBuchholzLeaves) {
  // Found by search over random partial tournaments: entrants 1, 2 and 4 have one
  // point and SB 1 each; Buchholz puts 4 (7) above 1 and 2 (5 each), and 2 beat 1.
  const std::vector<std::string> names = {"p0", "p1", "p2", "p3", "p4"};
  const std::vector<FinishedGame> games = {{2, 4, 0, ""}, {0, 3, 0, ""}, {3, 4, 1, ""},
                                           {0, 4, 1, ""}, {1, 2, 0, ""}, {0, 1, 1, ""},
                                           {0, 2, 1, ""}, {1, 4, 1, ""}};
  const Standings s = compute_standings(names, games);
  std::vector<int> order, ranks;
  for (const StandingsRow& row : s.standings) {
    order.push_back(row.entrant);
    ranks.push_back(row.rank);
  }
  EXPECT_EQ(order, (std::vector<int>{0, 3, 4, 2, 1}));
  EXPECT_EQ(ranks, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(row_of(s, 4).buchholz, 7);
  EXPECT_EQ(row_of(s, 1).buchholz, 5);
  EXPECT_EQ(s.reasons.at(""), 8);
}

TEST(Standings, ByeIsAPointButNotAGame) {
  const std::vector<std::string> names = {"x", "y", "z"};
  const std::vector<FinishedGame> games = {{0, 1, 0.5, "rules"}};
  const std::vector<int> byes = {2};
  const Standings s = compute_standings(names, games, byes);
  const StandingsRow& z = row_of(s, 2);
  EXPECT_EQ(z.rank, 1);
  EXPECT_EQ(z.points, 1.0);
  EXPECT_EQ(z.byes, 1);
  EXPECT_EQ(z.games, 0);
  EXPECT_EQ(z.wins, 0);
  EXPECT_EQ(z.sonneborn_berger, 0);
  EXPECT_EQ(row_of(s, 0).rank, 2);
  EXPECT_EQ(row_of(s, 1).rank, 2);
  EXPECT_EQ(s.games_played, 1);
  EXPECT_EQ(s.reasons.size(), 1u);
  EXPECT_EQ(s.pairs.size(), 1u);
}

TEST(Standings, RatingsAreTheBradleyTerryFitWithNinetyFivePercentErrors) {
  // 3 wins and a loss: 400 log10 3 = 190.85 apart; rating_error = 1.96 standard errors.
  const std::vector<std::string> names = {"strong", "weak"};
  std::vector<FinishedGame> games(3, {0, 1, 1, "rules"});
  games.push_back({1, 0, 1, "rules"});
  const Standings s = compute_standings(names, games);
  EXPECT_FALSE(s.ratings_regularised);
  const StandingsRow& strong = row_of(s, 0);
  const StandingsRow& weak = row_of(s, 1);
  EXPECT_NEAR(strong.rating - weak.rating, 190.85, 0.005);
  const double standard_error = 400 / std::log(10.0) / std::sqrt(4 * 0.75 * 0.25) / 2;
  EXPECT_NEAR(strong.rating_error, 1.96 * standard_error, 1e-6);
  // The pair's view agrees: 3-0-1 from the strong side.
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_EQ(s.pairs[0].stats.wins, 3);
  EXPECT_EQ(s.pairs[0].stats.losses, 1);
  EXPECT_NEAR(*s.pairs[0].stats.elo, 190.85, 0.005);

  const Standings anchored = compute_standings(names, games, {}, {.anchor = RatingAnchor{1, 1000}});
  EXPECT_NEAR(row_of(anchored, 1).rating, 1000, 1e-9);
  EXPECT_NEAR(row_of(anchored, 0).rating, 1190.85, 0.005);
}

TEST(Standings, NoGames) {
  const std::vector<std::string> names = {"a", "b", "c"};
  const Standings s = compute_standings(names, {});
  ASSERT_EQ(s.standings.size(), 3u);
  for (const StandingsRow& row : s.standings) {
    EXPECT_EQ(row.rank, 1);
    EXPECT_EQ(row.points, 0);
    EXPECT_TRUE(std::isfinite(row.rating_error));
  }
  EXPECT_EQ(s.standings[0].name, "a");
  EXPECT_TRUE(s.pairs.empty());
  EXPECT_TRUE(s.reasons.empty());
  EXPECT_EQ(s.games_played, 0);
  EXPECT_TRUE(compute_standings({}, {}).standings.empty());
}

}  // namespace
}  // namespace tabula
