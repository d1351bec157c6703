#include "engine/standings.h"

#include <algorithm>
#include <cassert>
#include <numeric>
#include <tuple>

namespace tabula {

namespace {

// Points scored by `entrant` against the members of `group` (itself excluded).
double points_within(std::span<const FinishedGame> games, int entrant,
                     const std::vector<int>& group) {
  const auto member = [&](int e) {
    return std::find(group.begin(), group.end(), e) != group.end();
  };
  double points = 0;
  for (const FinishedGame& g : games) {
    if (g.a == entrant && member(g.b)) points += g.score_a;
    if (g.b == entrant && member(g.a)) points += 1 - g.score_a;
  }
  return points;
}

}  // namespace

Standings compute_standings(std::span<const std::string> entrants,
                            std::span<const FinishedGame> games, std::span<const int> byes,
                            BradleyTerryOptions ratings) {
  const int n = static_cast<int>(entrants.size());
  Standings out;
  out.games_played = static_cast<int>(games.size());
  std::vector<StandingsRow> rows(n);
  for (int e = 0; e < n; ++e) {
    rows[e].entrant = e;
    rows[e].name = entrants[e];
  }

  // Counts, points, per-pair W/D/L (from the lower index's view) and reasons.
  std::map<std::pair<int, int>, std::tuple<int, int, int>> pair_counts;
  std::vector<GameResult> results;
  for (const FinishedGame& g : games) {
    assert(g.a >= 0 && g.a < n && g.b >= 0 && g.b < n && g.a != g.b);
    assert(g.score_a == 0 || g.score_a == 0.5 || g.score_a == 1);
    results.push_back({g.a, g.b, g.score_a});
    ++out.reasons[g.reason];
    for (auto [self, score] : {std::pair{g.a, g.score_a}, {g.b, 1 - g.score_a}}) {
      StandingsRow& row = rows[self];
      ++row.games;
      row.points += score;
      if (score == 1) ++row.wins;
      if (score == 0.5) ++row.draws;
      if (score == 0) ++row.losses;
    }
    const int low = std::min(g.a, g.b);
    const double low_score = low == g.a ? g.score_a : 1 - g.score_a;
    auto& [w, d, l] = pair_counts[{low, std::max(g.a, g.b)}];
    (low_score == 1 ? w : low_score == 0.5 ? d : l) += 1;
  }
  for (int e : byes) {
    assert(e >= 0 && e < n);
    ++rows[e].byes;
    rows[e].points += 1;
  }
  for (const auto& [pair, counts] : pair_counts) {
    const auto [w, d, l] = counts;
    out.pairs.push_back({pair.first, pair.second, match_stats(w, d, l)});
  }

  // Tie-breaks from the final points.
  for (const FinishedGame& g : games) {
    rows[g.a].sonneborn_berger += g.score_a * rows[g.b].points;
    rows[g.b].sonneborn_berger += (1 - g.score_a) * rows[g.a].points;
    rows[g.a].buchholz += rows[g.b].points;
    rows[g.b].buchholz += rows[g.a].points;
  }

  const FieldRatings fit = bradley_terry(n, results, ratings);
  out.ratings_regularised = fit.regularised;
  for (int e = 0; e < n; ++e) {
    rows[e].rating = fit.entrants[e].rating;
    rows[e].rating_error = 1.96 * fit.entrants[e].standard_error;
  }

  // Sort by points, SB, Buchholz; then head to head inside each group still tied.
  const auto key = [&](int e) {
    return std::tuple{rows[e].points, rows[e].sonneborn_berger, rows[e].buchholz};
  };
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) > key(b); });
  std::vector<double> head_to_head(n, 0.0);
  for (int begin = 0; begin < n;) {
    int end = begin;
    while (end < n && key(order[end]) == key(order[begin])) ++end;
    const std::vector<int> group(order.begin() + begin, order.begin() + end);
    for (int e : group) head_to_head[e] = points_within(games, e, group);
    std::stable_sort(order.begin() + begin, order.begin() + end,
                     [&](int a, int b) { return head_to_head[a] > head_to_head[b]; });
    begin = end;
  }
  for (int place = 0; place < n; ++place) {
    StandingsRow row = rows[order[place]];
    const bool tied = place > 0 && key(order[place]) == key(order[place - 1]) &&
                      head_to_head[order[place]] == head_to_head[order[place - 1]];
    row.rank = tied ? out.standings.back().rank : place + 1;
    out.standings.push_back(std::move(row));
  }
  return out;
}

}  // namespace tabula
