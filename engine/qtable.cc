#include "engine/qtable.h"

#include <algorithm>
#include <cassert>
#include <limits>

namespace tabula {

namespace {
constexpr std::size_t kInitialSlots = 1024;
}

QTable::QTable() {
  rehash(kInitialSlots);
}

int QTable::add_row(std::string_view key, std::uint64_t hash, std::uint16_t num_moves) {
  assert(find(key, hash) == kNotFound);
  assert(key.size() <= std::numeric_limits<std::uint16_t>::max());
  if ((rows_.size() + 1) * 2 > slots_.size()) rehash(slots_.size() * 2);
  const int r = static_cast<int>(rows_.size());
  rows_.push_back({hash, static_cast<std::uint32_t>(keys_.size()),
                   static_cast<std::uint32_t>(entries_.size()),
                   static_cast<std::uint16_t>(key.size()), num_moves, false});
  keys_.insert(keys_.end(), key.begin(), key.end());
  std::size_t slot = hash & mask_;
  while (slots_[slot].row != kNotFound) slot = (slot + 1) & mask_;
  slots_[slot] = {hash, r};
  return r;
}

int QTable::insert(std::string_view key, std::uint64_t hash, std::span<const Move> moves) {
  assert(std::is_sorted(moves.begin(), moves.end()));
  const int r = add_row(key, hash, static_cast<std::uint16_t>(moves.size()));
  for (Move move : moves) entries_.push_back({move, 0, 0.0});
  return r;
}

int QTable::insert_entries(std::string_view key, std::uint64_t hash,
                           std::span<const QEntry> entries) {
  const int r = add_row(key, hash, static_cast<std::uint16_t>(entries.size()));
  entries_.insert(entries_.end(), entries.begin(), entries.end());
  return r;
}

void QTable::rehash(std::size_t capacity) {
  slots_.assign(capacity, Slot{});
  mask_ = capacity - 1;
  for (int r = 0; r < num_rows(); ++r) {
    std::size_t slot = rows_[r].hash & mask_;
    while (slots_[slot].row != kNotFound) slot = (slot + 1) & mask_;
    slots_[slot] = {rows_[r].hash, r};
  }
}

void QTable::mark_all_dirty() {
  for (int r = 0; r < num_rows(); ++r) mark_dirty(r);
}

void QTable::clear_dirty() {
  for (int r : dirty_) rows_[r].dirty = false;
  dirty_.clear();
}

bool QTable::same_values(const QTable& other) const {
  if (num_rows() != other.num_rows() || entries_.size() != other.entries_.size()) return false;
  for (int r = 0; r < num_rows(); ++r) {
    const int o = other.find(key_of(r), hash_of(r));
    if (o == kNotFound) return false;
    const auto a = row(r), b = other.row(o);
    if (!std::equal(a.begin(), a.end(), b.begin(), b.end())) return false;
  }
  return true;
}

void QTable::clear() {
  rows_.clear();
  entries_.clear();
  keys_.clear();
  dirty_.clear();
  rehash(kInitialSlots);
}

void QTable::reserve(int rows, std::int64_t entries) {
  rows_.reserve(rows);
  entries_.reserve(static_cast<std::size_t>(entries));
  std::size_t capacity = slots_.size();
  while (static_cast<std::size_t>(rows) * 2 > capacity) capacity *= 2;
  if (capacity != slots_.size()) rehash(capacity);
}

}  // namespace tabula
