// A transposition table shared by the threads of one search (engine/pvs.h).
//
// Entries are three 64-bit words written and read with relaxed atomics, the
// first holding the position's hash xor the other two (R. Hyatt and T. Mann,
// "A lockless transposition table implementation for parallel search", ICGA J.
// 2002): a read torn by another thread's write fails the check and is a miss,
// so threads share the table without locks and without a data race. Two
// entries per bucket: one kept by depth (the deeper search, or an older
// search's entry, is not overwritten by a shallow one), one always replaced.
#pragma once

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "engine/game.h"

namespace tabula {

enum class Bound : std::uint8_t { kExact, kLower, kUpper };

struct TableHit {
  Move move = kNoMove;
  double value = 0;
  int depth = -1;
  Bound bound = Bound::kExact;
};

class TranspositionTable {
 public:
  // `megabytes` MiB (at least 1) of 48-byte buckets.
  explicit TranspositionTable(int megabytes)
      : count_((std::size_t(megabytes > 0 ? megabytes : 1) << 20) / sizeof(Bucket)),
        buckets_(std::make_unique<Bucket[]>(count_)) {}

  std::size_t entries() const { return 2 * count_; }
  std::size_t bytes() const { return count_ * sizeof(Bucket); }

  // A new search: older entries may be overwritten by shallower ones.
  void new_search() { generation_ = (generation_ + 1) & 0xFF; }

  bool probe(std::uint64_t hash, TableHit& hit) const {
    const Bucket& bucket = buckets_[slot_of(hash)];
    for (const Slot& slot : bucket.slots) {
      const std::uint64_t data = slot.data.load(std::memory_order_relaxed);
      const std::uint64_t value = slot.value.load(std::memory_order_relaxed);
      if ((slot.check.load(std::memory_order_relaxed) ^ data ^ value) != hash) continue;
      hit.move = static_cast<Move>(static_cast<std::uint32_t>(data));
      hit.depth = static_cast<std::int8_t>(data >> 32);
      hit.bound = static_cast<Bound>((data >> 40) & 3);
      hit.value = std::bit_cast<double>(value);
      return true;
    }
    return false;
  }

  void store(std::uint64_t hash, Move move, double value, int depth, Bound bound) {
    Bucket& bucket = buckets_[slot_of(hash)];
    Slot& deep = bucket.slots[0];
    Slot* target = &bucket.slots[1];
    const std::uint64_t deep_data = deep.data.load(std::memory_order_relaxed);
    const bool same = (deep.check.load(std::memory_order_relaxed) ^ deep_data ^
                       deep.value.load(std::memory_order_relaxed)) == hash;
    const int deep_depth = static_cast<std::int8_t>(deep_data >> 32);
    const int deep_generation = static_cast<int>((deep_data >> 48) & 0xFF);
    if (same || depth >= deep_depth || deep_generation != generation_) target = &deep;
    const std::uint64_t data =
        std::uint64_t{static_cast<std::uint32_t>(move)} |
        std::uint64_t{static_cast<std::uint8_t>(static_cast<std::int8_t>(depth))} << 32 |
        std::uint64_t{static_cast<std::uint8_t>(bound)} << 40 | std::uint64_t(generation_) << 48;
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(value);
    target->data.store(data, std::memory_order_relaxed);
    target->value.store(bits, std::memory_order_relaxed);
    target->check.store(hash ^ data ^ bits, std::memory_order_relaxed);
  }

 private:
  struct Slot {
    std::atomic<std::uint64_t> check{0}, data{0}, value{0};
  };
  struct Bucket {
    Slot slots[2];
  };
  // The bucket of a hash: its high bits scaled to the count (no power of two needed).
  std::size_t slot_of(std::uint64_t hash) const {
    __extension__ typedef unsigned __int128 Wide;  // GCC and Clang (quiet under -Wpedantic)
    return static_cast<std::size_t>((static_cast<Wide>(hash) * count_) >> 64);
  }
  std::size_t count_;
  std::unique_ptr<Bucket[]> buckets_;
  int generation_ = 0;
};

}  // namespace tabula
