#include "engine/pairing.h"

#include <algorithm>
#include <cassert>
#include <cstdlib>
#include <numeric>

#include "engine/matching.h"

namespace tabula {

std::vector<Round> round_robin_schedule(int entrants, int cycles) {
  std::vector<Round> rounds;
  if (entrants < 2 || cycles < 1) return rounds;
  // Berger tables: with m = n rounded up to even, entrant m-1 (or, for odd n, the
  // virtual entrant that means a bye) stays at table 1; the other m-1 go round a
  // ring that turns by m/2 places each round. Table 1 alternates its first seat;
  // on table k the ring's k-th place has the first seat against place m-1-k. This
  // reproduces the published tables (FIDE Handbook C.05, Annex 1) exactly.
  const int m = entrants + entrants % 2;
  const int fixed = m - 1;
  const int ring = m - 1;
  for (int cycle = 0; cycle < cycles; ++cycle) {
    for (int r = 0; r < ring; ++r) {
      const auto place = [&](int k) { return (k + r * (m / 2)) % ring; };
      Round round;
      const auto add = [&](int first, int second) {
        if (first == entrants || second == entrants) {
          round.bye = first == entrants ? second : first;
          return;
        }
        if (cycle % 2 == 1) std::swap(first, second);
        round.pairings.push_back({first, second});
      };
      if (r % 2 == 0) {
        add(place(0), fixed);
      } else {
        add(fixed, place(0));
      }
      for (int k = 1; k < m / 2; ++k) add(place(k), place(ring - k));
      rounds.push_back(std::move(round));
    }
  }
  return rounds;
}

std::vector<Round> gauntlet_schedule(int entrants, int cycles) {
  std::vector<Round> rounds;
  if (entrants < 2 || cycles < 1) return rounds;
  for (int cycle = 0; cycle < cycles; ++cycle) {
    for (int opponent = 1; opponent < entrants; ++opponent) {
      const bool champion_first = (opponent - 1 + cycle) % 2 == 0;
      Round round;
      round.pairings.push_back(champion_first ? Pairing{0, opponent} : Pairing{opponent, 0});
      rounds.push_back(std::move(round));
    }
  }
  return rounds;
}

namespace {

constexpr int kColourLimit = 2;

bool have_met(const SwissEntrant& a, int b) {
  return std::find(a.opponents.begin(), a.opponents.end(), b) != a.opponents.end();
}

// Whether an entrant may move from `balance` by `step`: it stays within the limit,
// or (if history already took it past) at least does not get worse.
bool colour_allows(int balance, int step) {
  const int after = balance + step;
  return std::abs(after) <= kColourLimit || std::abs(after) < std::abs(balance);
}

bool colours_allow(const SwissEntrant& a, const SwissEntrant& b) {
  return (colour_allows(a.colour_balance, 1) && colour_allows(b.colour_balance, -1)) ||
         (colour_allows(b.colour_balance, 1) && colour_allows(a.colour_balance, -1));
}

// The seat an entrant would like: +1 first, -1 second, 0 indifferent.
int preferred_seat(const SwissEntrant& e) {
  if (e.colour_balance != 0) return e.colour_balance < 0 ? 1 : -1;
  return -e.last_seat;
}

// The pairing of `higher` (ranked above) and `lower` on board `board`.
Pairing seat(const std::vector<SwissEntrant>& all, int higher, int lower, int board) {
  const SwissEntrant& h = all[higher];
  const SwissEntrant& l = all[lower];
  bool higher_first;
  if (h.colour_balance != l.colour_balance) {
    higher_first = h.colour_balance < l.colour_balance;
  } else if (h.last_seat != l.last_seat) {
    higher_first = h.last_seat < l.last_seat;
  } else if (h.last_seat != 0) {
    higher_first = h.last_seat < 0;
  } else {
    higher_first = board % 2 == 0;
  }
  return higher_first ? Pairing{higher, lower} : Pairing{lower, higher};
}

// The entrants to pair this round (ranked) with their score-group numbers, and
// the constraints of one relaxation level.
struct Field {
  const std::vector<SwissEntrant>* all;
  std::vector<int> ranked;  // entrant indices, best first
  std::vector<int> group;   // by entrant index: 0 for the top score group
  int groups = 0;           // how many score groups
  SwissRelaxation level;    // kFloats is never used here: see max_distance
  int max_distance = 1;     // the farthest apart two paired groups may be

  bool allowed(int a, int b) const {
    const SwissEntrant& x = (*all)[a];
    const SwissEntrant& y = (*all)[b];
    if (level < SwissRelaxation::kRepeats && have_met(x, b)) return false;
    if (level < SwissRelaxation::kColours && !colours_allow(x, y)) return false;
    if (std::abs(group[a] - group[b]) > max_distance) return false;
    return true;
  }

  // Whether the entrants in `members` can all be paired under the constraints.
  bool completable(const std::vector<int>& members) const {
    const int n = static_cast<int>(members.size());
    Graph graph(n);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (allowed(members[i], members[j])) graph.add_edge(i, j);
    return has_perfect_matching(graph);
  }
};

Field make_field(const std::vector<SwissEntrant>& all, const std::vector<int>& ranked,
                 std::optional<int> bye, SwissRelaxation level, int max_distance) {
  Field field{&all, {}, std::vector<int>(all.size(), 0), 0, level, max_distance};
  for (int e : ranked)
    if (e != bye) field.ranked.push_back(e);
  int number = -1;
  double previous = 0;
  for (int e : field.ranked) {
    if (number < 0 || all[e].score != previous) ++number;
    previous = all[e].score;
    field.group[e] = number;
  }
  field.groups = number + 1;
  return field;
}

// The opponents of `top` (the best-ranked unpaired entrant) in the order it wants
// them: its score group, S2 before the rest of S1, differing colour preferences
// first; then lower groups, nearest first, each from its top.
std::vector<int> preferences(const Field& field, const std::vector<int>& unpaired) {
  const std::vector<SwissEntrant>& all = *field.all;
  const int top = unpaired[0];
  std::vector<int> same;
  std::vector<int> lower;
  for (std::size_t i = 1; i < unpaired.size(); ++i)
    (all[unpaired[i]].score == all[top].score ? same : lower).push_back(unpaired[i]);
  // In a group of g (top included) S2 starts at place g/2; the top's place is 0.
  std::vector<int> order;
  if (!same.empty()) {
    const std::size_t s2 = (same.size() + 1) / 2 - 1;  // index in `same`, top excluded
    order.assign(same.begin() + s2, same.end());
    for (std::size_t i = s2; i-- > 0;) order.push_back(same[i]);
  }
  const int wants = preferred_seat(all[top]);
  const auto clashes = [&](int e) { return wants != 0 && preferred_seat(all[e]) == wants; };
  std::stable_partition(order.begin(), order.end(), [&](int e) { return !clashes(e); });
  // Lower entrants are already in rank order; group by group, clashes last.
  for (std::size_t begin = 0; begin < lower.size();) {
    std::size_t end = begin;
    while (end < lower.size() && all[lower[end]].score == all[lower[begin]].score) ++end;
    std::stable_partition(lower.begin() + begin, lower.begin() + end,
                          [&](int e) { return !clashes(e); });
    begin = end;
  }
  order.insert(order.end(), lower.begin(), lower.end());
  // When repeats are allowed, a new opponent still comes before an old one.
  if (field.level == SwissRelaxation::kRepeats)
    std::stable_partition(order.begin(), order.end(),
                          [&](int e) { return !have_met(all[top], e); });
  return order;
}

// Pairs the field from the top; the field must be completable.
std::vector<Pairing> pair_from_top(const Field& field) {
  std::vector<Pairing> pairings;
  std::vector<int> unpaired = field.ranked;
  while (!unpaired.empty()) {
    const int top = unpaired[0];
    bool paired = false;
    for (int opponent : preferences(field, unpaired)) {
      if (!field.allowed(top, opponent)) continue;
      std::vector<int> rest;
      for (int e : unpaired)
        if (e != top && e != opponent) rest.push_back(e);
      if (!field.completable(rest)) continue;
      pairings.push_back(seat(*field.all, top, opponent, static_cast<int>(pairings.size())));
      unpaired = std::move(rest);
      paired = true;
      break;
    }
    assert(paired && "pair_from_top needs a completable field");
    if (!paired) break;
  }
  return pairings;
}

}  // namespace

SwissRound swiss_round(std::span<const SwissEntrant> entrants) {
  const std::vector<SwissEntrant> all(entrants.begin(), entrants.end());
  const int n = static_cast<int>(all.size());
  std::vector<int> ranked(n);
  std::iota(ranked.begin(), ranked.end(), 0);
  std::stable_sort(ranked.begin(), ranked.end(),
                   [&](int a, int b) { return all[a].score > all[b].score; });

  // Bye candidates, most deserving first: fewest byes, then lowest ranked.
  std::vector<int> bye_order(ranked.rbegin(), ranked.rend());
  std::stable_sort(bye_order.begin(), bye_order.end(),
                   [&](int a, int b) { return all[a].byes < all[b].byes; });
  const int fewest_byes = n > 0 ? all[bye_order[0]].byes : 0;

  // The constraints other than floats, dropped one by one; within each set, the
  // smallest float distance that works, then the most deserving bye.
  for (SwissRelaxation level : {SwissRelaxation::kNone, SwissRelaxation::kColours,
                                SwissRelaxation::kByes, SwissRelaxation::kRepeats}) {
    std::vector<std::optional<int>> byes;
    if (n % 2 == 0) {
      byes.push_back(std::nullopt);
    } else {
      for (int e : bye_order)
        if (level >= SwissRelaxation::kByes || all[e].byes == fewest_byes) byes.push_back(e);
    }
    for (int distance = 1; distance < std::max(n, 2); ++distance) {
      for (std::optional<int> bye : byes) {
        const Field field = make_field(all, ranked, bye, level, distance);
        if (distance > 1 && distance >= field.groups) continue;  // tried with less already
        if (!field.completable(field.ranked)) continue;
        SwissRound result{{pair_from_top(field), bye}, level, 0};
        for (const Pairing& p : result.round.pairings)
          result.float_distance = std::max(result.float_distance,
                                           std::abs(field.group[p.first] - field.group[p.second]));
        if (level == SwissRelaxation::kNone && result.float_distance > 1)
          result.relaxed = SwissRelaxation::kFloats;
        return result;
      }
    }
  }
  // Unreachable: with repeats allowed any even set is completable.
  assert(false);
  return {};
}

std::vector<SwissEntrant> swiss_entrants(int entrants, std::span<const Round> played,
                                         std::span<const double> points) {
  assert(static_cast<int>(points.size()) == entrants);
  std::vector<SwissEntrant> state(entrants);
  for (int e = 0; e < entrants; ++e) state[e].score = points[e];
  for (const Round& round : played) {
    for (const Pairing& p : round.pairings) {
      assert(p.first >= 0 && p.first < entrants && p.second >= 0 && p.second < entrants);
      state[p.first].opponents.push_back(p.second);
      state[p.second].opponents.push_back(p.first);
      ++state[p.first].colour_balance;
      --state[p.second].colour_balance;
      state[p.first].last_seat = 1;
      state[p.second].last_seat = -1;
    }
    if (round.bye) ++state[*round.bye].byes;
  }
  return state;
}

}  // namespace tabula
