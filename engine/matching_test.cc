// The blossom matching against exhaustive search: on random graphs of up to 12
// vertices the size of a maximum matching is computed independently by trying
// every way to match the lowest free vertex (memoised over vertex subsets).
#include "engine/matching.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "engine/rng.h"

namespace tabula {
namespace {

int brute_force_size(const Graph& g, unsigned mask, std::vector<int>& memo) {
  if (mask == 0) return 0;
  if (memo[mask] >= 0) return memo[mask];
  const int v = __builtin_ctz(mask);
  const unsigned rest = mask & ~(1u << v);
  int best = brute_force_size(g, rest, memo);  // v stays unmatched
  for (int u = 0; u < g.size; ++u)
    if ((rest >> u & 1) && g.has_edge(v, u))
      best = std::max(best, 1 + brute_force_size(g, rest & ~(1u << u), memo));
  return memo[mask] = best;
}

int checked_size(const Graph& g, const std::vector<int>& mate) {
  EXPECT_EQ(static_cast<int>(mate.size()), g.size);
  int matched = 0;
  for (int v = 0; v < g.size; ++v) {
    if (mate[v] == -1) continue;
    EXPECT_TRUE(g.has_edge(v, mate[v])) << v << "-" << mate[v];
    EXPECT_EQ(mate[mate[v]], v);
    ++matched;
  }
  return matched / 2;
}

TEST(Matching, MatchesExhaustiveSearchOnRandomGraphs) {
  Rng rng(2024);
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = static_cast<int>(rng.below(13));
    const double density = 0.1 + 0.8 * rng.uniform();
    Graph g(n);
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        if (rng.uniform() < density) g.add_edge(a, b);
    std::vector<int> memo(1u << n, -1);
    const int expected = brute_force_size(g, (1u << n) - 1, memo);
    ASSERT_EQ(checked_size(g, maximum_matching(g)), expected) << "trial " << trial;
    EXPECT_EQ(has_perfect_matching(g), 2 * expected == n);
  }
}

TEST(Matching, NeedsBlossoms) {
  // Two triangles joined through vertex 3, and 7 hanging off 6; the only perfect
  // matching is 0-1, 2-3, 4-5, 6-7, and the searches meet odd cycles on the way.
  //   0 - 1       4 - 5
  //    \ /         \ /
  //     2 --- 3 --- 6 - 7
  Graph g(8);
  for (auto [a, b] :
       {std::pair{0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 6}, {4, 5}, {5, 6}, {6, 4}, {6, 7}})
    g.add_edge(a, b);
  EXPECT_EQ(checked_size(g, maximum_matching(g)), 4);
  // The Petersen graph: 3-regular, bridgeless, so it has a perfect matching (Petersen 1891).
  Graph petersen(10);
  for (int i = 0; i < 5; ++i) {
    petersen.add_edge(i, (i + 1) % 5);
    petersen.add_edge(i, i + 5);
    petersen.add_edge(i + 5, (i + 2) % 5 + 5);
  }
  EXPECT_TRUE(has_perfect_matching(petersen));
  EXPECT_FALSE(has_perfect_matching(Graph(3)));
  EXPECT_TRUE(has_perfect_matching(Graph(0)));
}

}  // namespace
}  // namespace tabula
