// Schedules and Swiss pairings. Ground truth: FIDE's published Berger tables,
// counting properties of complete schedules, exhaustive enumeration of every
// possible pairing of small fields, and 500-tournament property runs of the Swiss.
#include "engine/pairing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "engine/rng.h"

namespace tabula {
namespace {

std::vector<std::vector<std::pair<int, int>>> as_pairs(const std::vector<Round>& rounds) {
  std::vector<std::vector<std::pair<int, int>>> out;
  for (const Round& r : rounds) {
    out.emplace_back();
    for (const Pairing& p : r.pairings) out.back().push_back({p.first, p.second});
  }
  return out;
}

// ---------------------------------------------------------------------------
// Round robin and gauntlet

TEST(RoundRobin, IsFidesBergerTableForSix) {
  // FIDE Handbook C.05 Annex 1, Berger table for 5 or 6 players (1-based, white first):
  //   1: 1-6 2-5 3-4   2: 6-4 5-3 1-2   3: 2-6 3-1 4-5   4: 6-5 1-4 2-3   5: 3-6 4-2 5-1
  const std::vector<std::vector<std::pair<int, int>>> berger = {{{1, 6}, {2, 5}, {3, 4}},
                                                                {{6, 4}, {5, 3}, {1, 2}},
                                                                {{2, 6}, {3, 1}, {4, 5}},
                                                                {{6, 5}, {1, 4}, {2, 3}},
                                                                {{3, 6}, {4, 2}, {5, 1}}};
  std::vector<std::vector<std::pair<int, int>>> expected;
  for (const auto& round : berger) {
    expected.emplace_back();
    for (auto [w, b] : round) expected.back().push_back({w - 1, b - 1});
  }
  EXPECT_EQ(as_pairs(round_robin_schedule(6, 1)), expected);

  // With five players, player 6 is the bye.
  const std::vector<Round> five = round_robin_schedule(5, 1);
  ASSERT_EQ(five.size(), 5u);
  for (std::size_t r = 0; r < 5; ++r) {
    std::vector<std::pair<int, int>> without_six;
    std::optional<int> bye;
    for (auto [w, b] : expected[r]) {
      if (w == 5 || b == 5) {
        bye = w == 5 ? b : w;
      } else {
        without_six.push_back({w, b});
      }
    }
    EXPECT_EQ(as_pairs({five[r]})[0], without_six) << "round " << r + 1;
    EXPECT_EQ(five[r].bye, bye);
  }
}

TEST(RoundRobin, IsFidesBergerTableForFour) {
  // 1: 1-4 2-3   2: 4-3 1-2   3: 2-4 3-1
  EXPECT_EQ(as_pairs(round_robin_schedule(4, 1)),
            (std::vector<std::vector<std::pair<int, int>>>{
                {{0, 3}, {1, 2}}, {{3, 2}, {0, 1}}, {{1, 3}, {2, 0}}}));
}

TEST(RoundRobin, EveryPairOncePerCycleInValidRounds) {
  for (int n = 2; n <= 16; ++n) {
    for (int cycles = 1; cycles <= 3; ++cycles) {
      const std::vector<Round> rounds = round_robin_schedule(n, cycles);
      const int per_cycle = n % 2 == 0 ? n - 1 : n;
      ASSERT_EQ(static_cast<int>(rounds.size()), per_cycle * cycles) << n;
      std::map<std::pair<int, int>, int> met, first_seats;
      for (int c = 0; c < cycles; ++c) {
        std::vector<int> balance(n, 0), byes(n, 0);
        for (int r = c * per_cycle; r < (c + 1) * per_cycle; ++r) {
          std::vector<int> seen(n, 0);
          for (const Pairing& p : rounds[r].pairings) {
            ASSERT_NE(p.first, p.second);
            ++seen[p.first];
            ++seen[p.second];
            ++met[{std::min(p.first, p.second), std::max(p.first, p.second)}];
            ++first_seats[{p.first, p.second}];
            ++balance[p.first];
            --balance[p.second];
          }
          if (rounds[r].bye) ++seen[*rounds[r].bye], ++byes[*rounds[r].bye];
          for (int e = 0; e < n; ++e) EXPECT_EQ(seen[e], 1) << n << " round " << r << " " << e;
          EXPECT_EQ(rounds[r].bye.has_value(), n % 2 == 1);
        }
        for (int e = 0; e < n; ++e) {
          EXPECT_LE(std::abs(balance[e]), 1) << "n " << n << " cycle " << c << " entrant " << e;
          EXPECT_EQ(byes[e], n % 2) << n;
        }
      }
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) {
          EXPECT_EQ((met[{a, b}]), cycles) << n;
          // Over each two cycles both entrants have the first seat once.
          EXPECT_EQ(std::abs(first_seats[{a, b}] - first_seats[{b, a}]), cycles % 2) << n;
        }
    }
  }
  EXPECT_TRUE(round_robin_schedule(1, 1).empty());
  EXPECT_TRUE(round_robin_schedule(0, 1).empty());
  EXPECT_TRUE(round_robin_schedule(4, 0).empty());
}

TEST(Gauntlet, FirstEntrantMeetsEachOtherWithAlternatingSeats) {
  for (int n = 2; n <= 9; ++n) {
    const std::vector<Round> rounds = gauntlet_schedule(n, 2);
    ASSERT_EQ(static_cast<int>(rounds.size()), 2 * (n - 1));
    std::map<int, int> champion_first;
    int balance = 0, running_max = 0;
    for (const Round& r : rounds) {
      ASSERT_EQ(r.pairings.size(), 1u);
      EXPECT_FALSE(r.bye);
      const Pairing p = r.pairings[0];
      ASSERT_TRUE(p.first == 0 || p.second == 0);
      const int opponent = p.first == 0 ? p.second : p.first;
      ASSERT_GE(opponent, 1);
      ASSERT_LT(opponent, n);
      champion_first[opponent] += p.first == 0 ? 1 : -1;
      balance += p.first == 0 ? 1 : -1;
      running_max = std::max(running_max, std::abs(balance));
    }
    EXPECT_LE(running_max, 1);
    for (int o = 1; o < n; ++o) EXPECT_EQ(champion_first[o], 0) << "each seat once over 2 cycles";
  }
  EXPECT_TRUE(gauntlet_schedule(1, 3).empty());
}

// ---------------------------------------------------------------------------
// Swiss: an independent statement of the constraints, for checking.

bool seating_ok(int balance, int step) {
  return std::abs(balance + step) <= 2 || std::abs(balance + step) < std::abs(balance);
}

// Score-group numbers over the entrants paired in `round` (bye excluded).
std::map<int, int> groups_of(const std::vector<SwissEntrant>& state, std::optional<int> bye) {
  std::set<double, std::greater<>> scores;
  for (int e = 0; e < static_cast<int>(state.size()); ++e)
    if (e != bye) scores.insert(state[e].score);
  std::map<int, int> group;
  for (int e = 0; e < static_cast<int>(state.size()); ++e)
    if (e != bye)
      group[e] = static_cast<int>(std::distance(scores.begin(), scores.find(state[e].score)));
  return group;
}

bool met(const SwissEntrant& e, int other) {
  return std::count(e.opponents.begin(), e.opponents.end(), other) > 0;
}

// How far a candidate round is from perfect: the most serious constraint other
// than floats it breaks (kNone, kColours, kByes or kRepeats), and its float
// distance (the most score groups between two paired entrants). Colours are judged
// on the best seating of each pair.
struct Quality {
  SwissRelaxation other = SwissRelaxation::kNone;
  int distance = 0;
  // The order swiss_round minimises: the other constraints first, then floats
  // beyond adjacent groups.
  auto key() const { return std::pair{other, std::max(distance, 1)}; }
};

Quality quality(const std::vector<SwissEntrant>& state,
                const std::vector<std::pair<int, int>>& pairs, std::optional<int> bye) {
  Quality q;
  const auto note = [&](SwissRelaxation r) { q.other = std::max(q.other, r); };
  const std::map<int, int> group = groups_of(state, bye);
  int fewest = 1 << 30;
  for (const SwissEntrant& e : state) fewest = std::min(fewest, e.byes);
  if (bye && state[*bye].byes > fewest) note(SwissRelaxation::kByes);
  for (auto [a, b] : pairs) {
    if (met(state[a], b)) note(SwissRelaxation::kRepeats);
    const int ba = state[a].colour_balance, bb = state[b].colour_balance;
    if (!(seating_ok(ba, 1) && seating_ok(bb, -1)) && !(seating_ok(bb, 1) && seating_ok(ba, -1)))
      note(SwissRelaxation::kColours);
    q.distance = std::max(q.distance, std::abs(group.at(a) - group.at(b)));
  }
  return q;
}

// Every perfect matching of `members`, by exhaustive enumeration.
void all_matchings(std::vector<int> members, std::vector<std::pair<int, int>>& current,
                   const std::function<void(const std::vector<std::pair<int, int>>&)>& visit) {
  if (members.empty()) return visit(current);
  const int a = members[0];
  for (std::size_t i = 1; i < members.size(); ++i) {
    std::vector<int> rest;
    for (std::size_t j = 1; j < members.size(); ++j)
      if (j != i) rest.push_back(members[j]);
    current.push_back({a, members[i]});
    all_matchings(rest, current, visit);
    current.pop_back();
  }
}

// The best key any complete round reaches, over every bye and every matching.
std::pair<SwissRelaxation, int> best_possible(const std::vector<SwissEntrant>& state) {
  const int n = static_cast<int>(state.size());
  std::pair best{SwissRelaxation::kRepeats, n + 1};
  std::vector<std::optional<int>> byes;
  if (n % 2 == 0) byes.push_back(std::nullopt);
  for (int e = 0; n % 2 == 1 && e < n; ++e) byes.push_back(e);
  for (std::optional<int> bye : byes) {
    std::vector<int> members;
    for (int e = 0; e < n; ++e)
      if (e != bye) members.push_back(e);
    std::vector<std::pair<int, int>> current;
    all_matchings(members, current, [&](const std::vector<std::pair<int, int>>& pairs) {
      best = std::min(best, quality(state, pairs, bye).key());
    });
  }
  return best;
}

// Checks one returned round against the state it was paired from: everyone once,
// the seats as promised, and `relaxed` and `float_distance` honest.
void check_round(const std::vector<SwissEntrant>& state, const SwissRound& result) {
  const int n = static_cast<int>(state.size());
  std::vector<int> seen(n, 0);
  std::vector<std::pair<int, int>> pairs;
  for (const Pairing& p : result.round.pairings) {
    ASSERT_NE(p.first, p.second);
    ++seen[p.first];
    ++seen[p.second];
    pairs.push_back({p.first, p.second});
    if (result.relaxed < SwissRelaxation::kColours) {
      EXPECT_TRUE(seating_ok(state[p.first].colour_balance, 1));
      EXPECT_TRUE(seating_ok(state[p.second].colour_balance, -1));
    }
  }
  if (result.round.bye) ++seen[*result.round.bye];
  for (int e = 0; e < n; ++e) ASSERT_EQ(seen[e], 1) << "entrant " << e;
  EXPECT_EQ(result.round.bye.has_value(), n % 2 == 1);
  const Quality q = quality(state, pairs, result.round.bye);
  EXPECT_EQ(q.distance, result.float_distance);
  const SwissRelaxation other =
      result.relaxed == SwissRelaxation::kFloats ? SwissRelaxation::kNone : result.relaxed;
  EXPECT_LE(q.other, other);
  EXPECT_EQ(result.relaxed == SwissRelaxation::kFloats,
            other == SwissRelaxation::kNone && result.float_distance > 1);
}

// A Swiss of `rounds` rounds with random results (first seat wins, draws or loses,
// a third each); a bye is one point. Calls `inspect` with each state and result.
void play_swiss(
    int n, int rounds, std::uint64_t seed,
    const std::function<void(const std::vector<SwissEntrant>&, const SwissRound&)>& inspect) {
  Rng rng(seed);
  std::vector<Round> played;
  std::vector<double> points(n, 0.0);
  for (int r = 0; r < rounds; ++r) {
    const std::vector<SwissEntrant> state = swiss_entrants(n, played, points);
    const SwissRound result = swiss_round(state);
    inspect(state, result);
    for (const Pairing& p : result.round.pairings) {
      const double score = 0.5 * rng.below(3);
      points[p.first] += score;
      points[p.second] += 1 - score;
    }
    if (result.round.bye) points[*result.round.bye] += 1;
    played.push_back(result.round);
  }
}

TEST(Swiss, FirstRoundIsTopHalfAgainstBottomHalf) {
  const SwissRound result = swiss_round(std::vector<SwissEntrant>(8));
  EXPECT_EQ(result.relaxed, SwissRelaxation::kNone);
  EXPECT_FALSE(result.round.bye);
  // Board 1: the top seed in the first seat, then alternating (FIDE Dutch).
  EXPECT_EQ(as_pairs({result.round})[0],
            (std::vector<std::pair<int, int>>{{0, 4}, {5, 1}, {2, 6}, {7, 3}}));
  // Odd: the lowest seed sits out.
  const SwissRound odd = swiss_round(std::vector<SwissEntrant>(7));
  EXPECT_EQ(odd.round.bye, 6);
  EXPECT_EQ(as_pairs({odd.round})[0], (std::vector<std::pair<int, int>>{{0, 3}, {4, 1}, {2, 5}}));
}

TEST(Swiss, TinyFields) {
  EXPECT_TRUE(swiss_round({}).round.pairings.empty());
  const SwissRound one = swiss_round(std::vector<SwissEntrant>(1));
  EXPECT_EQ(one.round.bye, 0);
  EXPECT_TRUE(one.round.pairings.empty());
  // Four entrants after a full round robin: a fourth round must repeat a pair.
  std::vector<Round> played = round_robin_schedule(4, 1);
  const std::vector<double> points = {2, 1.5, 1.5, 1};
  const std::vector<SwissEntrant> state = swiss_entrants(4, played, points);
  const SwissRound fourth = swiss_round(state);
  EXPECT_EQ(fourth.relaxed, SwissRelaxation::kRepeats);
  check_round(state, fourth);
}

TEST(Swiss, PropertiesOverManyTournaments) {
  // The check (7 entrants, 4 rounds) and the brief's 8 and 9 over 5 rounds,
  // 500 tournaments each: no pair meets twice, byes go to a different entrant each
  // round, colour balances stay within +-2, and every pairing is within a score
  // group or between adjacent ones, except in rounds where no complete pairing
  // (any bye, any matching, enumerated) allows that; those float the least possible.
  for (auto [n, rounds] : {std::pair{7, 4}, {8, 5}, {9, 5}}) {
    int far_floats = 0, total = 0;
    for (std::uint64_t seed = 1; seed <= 500; ++seed) {
      std::set<std::pair<int, int>> pairs_seen;
      std::set<int> bye_takers;
      play_swiss(n, rounds, seed, [&](const std::vector<SwissEntrant>& state, const SwissRound& r) {
        check_round(state, r);
        ++total;
        ASSERT_LE(r.relaxed, SwissRelaxation::kFloats) << "seed " << seed;
        for (const Pairing& p : r.round.pairings) {
          const auto key = std::pair{std::min(p.first, p.second), std::max(p.first, p.second)};
          EXPECT_TRUE(pairs_seen.insert(key).second) << "pair met twice, seed " << seed;
          EXPECT_LE(std::abs(state[p.first].colour_balance + 1), 2);
          EXPECT_LE(std::abs(state[p.second].colour_balance - 1), 2);
        }
        if (r.round.bye) {
          EXPECT_TRUE(bye_takers.insert(*r.round.bye).second) << seed;
        }
        if (r.float_distance > 1) {
          ++far_floats;
          EXPECT_EQ(best_possible(state), (std::pair{SwissRelaxation::kNone, r.float_distance}))
              << "seed " << seed;
        }
      });
    }
    // How often adjacency is impossible (documented in docs/tournaments.md).
    std::printf("%d entrants, %d rounds: %d of %d rounds float past the adjacent group\n", n,
                rounds, far_floats, total);
  }
}

TEST(Swiss, LoneLeaderFloatsPastAMetGroup) {
  // Round 4 of a 7-entrant Swiss (scores, colour balance, last seat, byes, met):
  // entrant 6 leads alone on 3 and has met both entrants on 2, so whoever of 2 and 3
  // does not take the bye is two groups down, and still its only new opponent.
  std::vector<SwissEntrant> state(7);
  const auto set = [&](int e, double score, int balance, int last, int byes, std::vector<int> met) {
    state[e] = {score, met, balance, last, byes};
  };
  set(0, 2.0, -1, -1, 0, {3, 6, 5});
  set(1, 2.0, 1, 1, 0, {4, 2, 6});
  set(2, 1.5, 1, 1, 0, {5, 1, 3});
  set(3, 1.5, -1, -1, 0, {0, 4, 2});
  set(4, 1.0, 0, -1, 1, {1, 3});
  set(5, 1.0, 0, 1, 1, {2, 0});
  set(6, 3.0, 0, -1, 1, {0, 1});
  const SwissRound r = swiss_round(state);
  check_round(state, r);
  EXPECT_EQ(r.relaxed, SwissRelaxation::kFloats);
  EXPECT_EQ(r.float_distance, 2);
  EXPECT_EQ(best_possible(state), (std::pair{SwissRelaxation::kNone, 2}));
}

TEST(Swiss, RelaxesOnlyWhatNoPairingCanKeep) {
  // Against exhaustive enumeration of every bye and every perfect matching: what
  // swiss_round gives up is the least any complete round must. In particular a
  // repeat happens only when no repeat-free round exists. Histories come from
  // random Swiss tournaments of 4 to 10 entrants, played up to n rounds deep so that
  // late, cramped rounds occur.
  std::map<SwissRelaxation, int> by_level;
  for (std::uint64_t seed = 1; seed <= 120; ++seed) {
    Rng pick(seed * 7919);
    const int n = 4 + static_cast<int>(pick.below(7));
    play_swiss(n, n, seed, [&](const std::vector<SwissEntrant>& state, const SwissRound& r) {
      check_round(state, r);
      const SwissRelaxation other =
          r.relaxed == SwissRelaxation::kFloats ? SwissRelaxation::kNone : r.relaxed;
      ASSERT_EQ((std::pair{other, std::max(r.float_distance, 1)}), best_possible(state))
          << "seed " << seed << " n " << n;
      ++by_level[r.relaxed];
    });
  }
  // The histories reach every level, so each branch was compared.
  for (SwissRelaxation level :
       {SwissRelaxation::kNone, SwissRelaxation::kFloats, SwissRelaxation::kColours,
        SwissRelaxation::kByes, SwissRelaxation::kRepeats})
    EXPECT_GT(by_level[level], 0) << "level " << static_cast<int>(level);
}

TEST(Swiss, Deterministic) {
  std::vector<std::vector<std::pair<int, int>>> first, second;
  play_swiss(11, 6, 99, [&](const std::vector<SwissEntrant>&, const SwissRound& r) {
    first.push_back(as_pairs({r.round})[0]);
  });
  play_swiss(11, 6, 99, [&](const std::vector<SwissEntrant>&, const SwissRound& r) {
    second.push_back(as_pairs({r.round})[0]);
  });
  EXPECT_EQ(first, second);
}

TEST(Swiss, LargerFieldsStayValid) {
  // 40 entrants, 9 rounds: fast, no repeats, colours within +-2.
  play_swiss(40, 9, 5, [&](const std::vector<SwissEntrant>& state, const SwissRound& r) {
    check_round(state, r);
    EXPECT_LE(r.relaxed, SwissRelaxation::kFloats);
  });
}

}  // namespace
}  // namespace tabula
