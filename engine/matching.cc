#include "engine/matching.h"

#include <numeric>

namespace tabula {

namespace {

// One search for an augmenting path from a free root, growing an alternating tree
// breadth-first. Vertices of the tree at even depth ("outer") are in `outer`; an
// edge between two outer vertices of the same tree closes an odd cycle, which is
// contracted by giving all its vertices the same base. parent[] on inner vertices
// records the edge the tree reached them by, so a path can be read back.
class AugmentingSearch {
 public:
  AugmentingSearch(const Graph& graph, std::vector<int>& mate)
      : graph_(graph), mate_(mate), n_(graph.size) {}

  // Returns the free vertex that ends an augmenting path from root, or -1.
  int find(int root) {
    outer_.assign(n_, 0);
    parent_.assign(n_, -1);
    base_.resize(n_);
    std::iota(base_.begin(), base_.end(), 0);
    queue_.assign(1, root);
    outer_[root] = 1;
    for (std::size_t head = 0; head < queue_.size(); ++head) {
      const int v = queue_[head];
      for (int to = 0; to < n_; ++to) {
        if (!graph_.has_edge(v, to) || base_[v] == base_[to] || mate_[v] == to) continue;
        const bool to_is_outer = to == root || (mate_[to] != -1 && parent_[mate_[to]] != -1);
        if (to_is_outer) {
          contract(v, to);
        } else if (parent_[to] == -1) {
          parent_[to] = v;
          if (mate_[to] == -1) return to;
          outer_[mate_[to]] = 1;
          queue_.push_back(mate_[to]);
        }
      }
    }
    return -1;
  }

  // Flips the matching along the path that find() returned.
  void augment(int end) {
    while (end != -1) {
      const int via = parent_[end];
      const int next = mate_[via];
      mate_[end] = via;
      mate_[via] = end;
      end = next;
    }
  }

 private:
  // The base of the innermost blossom holding both a and b: the first common
  // vertex on their paths to the root.
  int common_base(int a, int b) const {
    std::vector<char> on_path(n_, 0);
    for (;;) {
      a = base_[a];
      on_path[a] = 1;
      if (mate_[a] == -1) break;
      a = parent_[mate_[a]];
    }
    for (;;) {
      b = base_[b];
      if (on_path[b]) return b;
      b = parent_[mate_[b]];
    }
  }

  // Walks from v down to the blossom base, marking the blossoms passed and
  // pointing parents along the cycle so augmenting paths can go round it.
  void mark_cycle(int v, int base, int child) {
    while (base_[v] != base) {
      in_blossom_[base_[v]] = 1;
      in_blossom_[base_[mate_[v]]] = 1;
      parent_[v] = child;
      child = mate_[v];
      v = parent_[mate_[v]];
    }
  }

  void contract(int v, int to) {
    const int base = common_base(v, to);
    in_blossom_.assign(n_, 0);
    mark_cycle(v, base, to);
    mark_cycle(to, base, v);
    for (int i = 0; i < n_; ++i) {
      if (!in_blossom_[base_[i]]) continue;
      base_[i] = base;
      if (!outer_[i]) {
        outer_[i] = 1;
        queue_.push_back(i);
      }
    }
  }

  const Graph& graph_;
  std::vector<int>& mate_;
  int n_;
  std::vector<char> outer_, in_blossom_;
  std::vector<int> parent_, base_, queue_;
};

}  // namespace

std::vector<int> maximum_matching(const Graph& graph) {
  const int n = graph.size;
  std::vector<int> mate(n, -1);
  // A greedy start; the searches below complete it to a maximum matching (Berge:
  // a matching is maximum iff it has no augmenting path).
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n && mate[a] == -1; ++b)
      if (mate[b] == -1 && graph.has_edge(a, b)) {
        mate[a] = b;
        mate[b] = a;
      }
  AugmentingSearch search(graph, mate);
  for (int root = 0; root < n; ++root) {
    if (mate[root] != -1) continue;
    const int end = search.find(root);
    if (end != -1) search.augment(end);
  }
  return mate;
}

bool has_perfect_matching(const Graph& graph) {
  if (graph.size % 2 != 0) return false;
  for (int partner : maximum_matching(graph))
    if (partner == -1) return false;
  return true;
}

}  // namespace tabula
