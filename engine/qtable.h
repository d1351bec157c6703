// QTable: the learner's in-memory Q-table. One row per state, keyed by the game's
// exact canonical key (symmetries folded); a row holds an entry for each legal move
// of the canonical image (moves in the canonical frame, ascending), created on the
// first visit with q 0 and visits 0.
//
// The index is a flat open-addressing table (linear probing, load <= 1/2) on the
// caller's 64-bit hash (the learner passes the game's Zobrist hash of the canonical
// image); a probe compares the hash and then the exact key bytes, so a hash
// collision can never mix two states. Rows, entries and keys live in three flat
// arrays in insertion order: iteration (and so saving) is deterministic, and once
// every state has been seen the hot loop never allocates.
//
// Row indices stay valid while rows are added; spans returned by row() do not
// (adding a row may grow the entry array).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "engine/game.h"

namespace tabula {

struct QEntry {
  Move move = kNoMove;  // in the canonical frame
  std::int64_t visits = 0;
  double q = 0.0;
  friend bool operator==(const QEntry&, const QEntry&) = default;
};

class QTable {
 public:
  static constexpr int kNotFound = -1;

  QTable();

  // The row of `key`, or kNotFound.
  int find(std::string_view key, std::uint64_t hash) const {
    for (std::size_t slot = hash & mask_;; slot = (slot + 1) & mask_) {
      const Slot& s = slots_[slot];
      if (s.row == kNotFound) return kNotFound;
      if (s.hash == hash && key_of(s.row) == key) return s.row;
    }
  }

  // Adds a row for `key` (which must not be present) with one zeroed entry per
  // move of `moves` (canonical frame, strictly ascending). Returns the row.
  int insert(std::string_view key, std::uint64_t hash, std::span<const Move> moves);

  // Adds a row with the given entries (from the store or a merge).
  int insert_entries(std::string_view key, std::uint64_t hash, std::span<const QEntry> entries);

  std::span<QEntry> row(int r) {
    const Row& info = rows_[r];
    return {entries_.data() + info.first_entry, info.num_moves};
  }
  std::span<const QEntry> row(int r) const {
    const Row& info = rows_[r];
    return {entries_.data() + info.first_entry, info.num_moves};
  }
  std::string_view key_of(int r) const {
    const Row& info = rows_[r];
    return {keys_.data() + info.key_offset, info.key_size};
  }
  std::uint64_t hash_of(int r) const { return rows_[r].hash; }

  int num_rows() const { return static_cast<int>(rows_.size()); }
  std::int64_t num_entries() const { return static_cast<std::int64_t>(entries_.size()); }

  // Rows changed since the last clear_dirty(), in the order first changed; the
  // store writes only these at a checkpoint.
  void mark_dirty(int r) {
    if (!rows_[r].dirty) {
      rows_[r].dirty = true;
      dirty_.push_back(r);
    }
  }
  void mark_all_dirty();
  const std::vector<int>& dirty_rows() const { return dirty_; }
  void clear_dirty();

  // The same states with identical entries, in any row order (dirty flags ignored).
  bool same_values(const QTable& other) const;

  void clear();
  void reserve(int rows, std::int64_t entries);

 private:
  struct Slot {
    std::uint64_t hash = 0;
    int row = kNotFound;
  };
  struct Row {
    std::uint64_t hash;
    std::uint32_t key_offset;
    std::uint32_t first_entry;
    std::uint16_t key_size;
    std::uint16_t num_moves;
    bool dirty;
  };

  int add_row(std::string_view key, std::uint64_t hash, std::uint16_t num_moves);
  void rehash(std::size_t capacity);

  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  std::vector<Row> rows_;
  std::vector<QEntry> entries_;
  std::vector<char> keys_;
  std::vector<int> dirty_;
};

// Index of the greedy entry of a row with the deterministic tie-break: the first
// highest q, i.e. the lowest move in the canonical frame. `row` is not empty.
inline int greedy_index(std::span<const QEntry> row) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(row.size()); ++i)
    if (row[i].q > row[best].q) best = i;
  return best;
}

}  // namespace tabula
