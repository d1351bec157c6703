// Maximum-cardinality matching in a general (non-bipartite) graph: Edmonds' blossom
// algorithm (J. Edmonds, "Paths, trees, and flowers", Canad. J. Math. 17, 1965) in
// its O(V^3) form with blossoms contracted by relabelling bases (Gabow 1976). The
// Swiss pairing asks it whether a set of entrants can still be paired completely.
#pragma once

#include <vector>

namespace tabula {

// A symmetric adjacency matrix over vertices 0..size-1 (no self-loops).
struct Graph {
  int size = 0;
  std::vector<char> adjacent;  // size * size, row-major
  explicit Graph(int n) : size(n), adjacent(static_cast<std::size_t>(n) * n, 0) {}
  bool has_edge(int a, int b) const { return adjacent[static_cast<std::size_t>(a) * size + b]; }
  void add_edge(int a, int b) {
    adjacent[static_cast<std::size_t>(a) * size + b] = 1;
    adjacent[static_cast<std::size_t>(b) * size + a] = 1;
  }
};

// A matching of maximum size: mate[v] is v's partner, or -1 if v is unmatched.
// Every matched pair is an edge of the graph and mate is symmetric.
std::vector<int> maximum_matching(const Graph& graph);

// Whether every vertex can be matched (false for an odd number of vertices).
bool has_perfect_matching(const Graph& graph);

}  // namespace tabula
