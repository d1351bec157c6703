// Caches for answers that are costly to make and the same for the same key (a
// grid-world trace for one query, a static file): least recently used first
// out, bounded in bytes (each entry counts its key and the size its owner
// gives), thread-safe. An entry larger than the whole bound is never kept.
//
// ComputedCache adds single flight: while one caller computes a key's value,
// the others asking for the same key wait for that value instead of computing
// it again, so a burst of identical requests costs one computation.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

namespace tabula::server {

template <class Value>
class LruCache {
 public:
  explicit LruCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}

  std::optional<Value> get(const std::string& key) {
    std::lock_guard lock(mutex_);
    const auto it = index_.find(key);
    if (it == index_.end()) return std::nullopt;
    entries_.splice(entries_.begin(), entries_, it->second);  // now the most recent
    return it->second->value;
  }

  // Keeps `value` under `key` (replacing what was there), then drops the least
  // recently used entries until the cache fits its bound again.
  void put(const std::string& key, Value value, std::size_t bytes) {
    const std::size_t cost = bytes + key.size() + kOverhead;
    std::lock_guard lock(mutex_);
    if (const auto it = index_.find(key); it != index_.end()) erase(it);
    if (cost > max_bytes_) return;
    entries_.push_front({key, std::move(value), cost});
    index_.emplace(key, entries_.begin());
    bytes_ += cost;
    while (bytes_ > max_bytes_) erase(index_.find(entries_.back().key));
  }

  std::size_t bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
  }
  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return entries_.size();
  }
  std::size_t max_bytes() const { return max_bytes_; }

 private:
  // What an entry costs beyond its key and value: list and index nodes.
  static constexpr std::size_t kOverhead = 128;
  struct Entry {
    std::string key;
    Value value;
    std::size_t cost;
  };
  using Entries = std::list<Entry>;

  void erase(typename std::unordered_map<std::string, typename Entries::iterator>::iterator it) {
    bytes_ -= it->second->cost;
    entries_.erase(it->second);
    index_.erase(it);
  }

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  Entries entries_;  // most recently used first
  std::unordered_map<std::string, typename Entries::iterator> index_;
  std::size_t bytes_ = 0;
};

template <class Value>
class ComputedCache {
 public:
  // What size_of returns for a value not to be kept (a failure that may pass).
  static constexpr std::size_t kDoNotKeep = static_cast<std::size_t>(-1);

  // `size_of(value)`: the bytes a value holds, or kDoNotKeep.
  ComputedCache(std::size_t max_bytes, std::function<std::size_t(const Value&)> size_of)
      : cache_(max_bytes), size_of_(std::move(size_of)) {}

  // The cached value of `key`, or the one `compute` makes (once, whoever asks
  // meanwhile); `computed`, if given, says which. `compute` runs on the
  // calling thread, without any lock held.
  Value get(const std::string& key, const std::function<Value()>& compute,
            bool* computed = nullptr) {
    if (computed) *computed = false;
    if (auto hit = cache_.get(key)) {
      hits_.fetch_add(1, std::memory_order_relaxed);
      return std::move(*hit);
    }
    std::promise<Value> promise;
    std::shared_future<Value> pending;
    {
      std::lock_guard lock(mutex_);
      if (auto hit = cache_.get(key)) {  // put while we looked
        hits_.fetch_add(1, std::memory_order_relaxed);
        return std::move(*hit);
      }
      if (const auto it = in_flight_.find(key); it != in_flight_.end()) {
        pending = it->second;
        hits_.fetch_add(1, std::memory_order_relaxed);  // computed once, for both
      } else {
        misses_.fetch_add(1, std::memory_order_relaxed);
        in_flight_.emplace(key, promise.get_future().share());
      }
    }
    if (pending.valid()) return pending.get();
    if (computed) *computed = true;
    const auto done = [&] {
      std::lock_guard lock(mutex_);
      in_flight_.erase(key);
    };
    std::optional<Value> value;
    try {
      value.emplace(compute());
    } catch (...) {  // the waiters get the failure too, and the next caller tries again
      done();
      promise.set_exception(std::current_exception());
      throw;
    }
    if (const std::size_t bytes = size_of_(*value); bytes != kDoNotKeep) {
      cache_.put(key, *value, bytes);
    }
    done();
    promise.set_value(*value);
    return std::move(*value);
  }

  const LruCache<Value>& entries() const { return cache_; }
  // Answers from the cache (or from another caller's computation), and computations.
  std::int64_t hits() const { return hits_.load(std::memory_order_relaxed); }
  std::int64_t misses() const { return misses_.load(std::memory_order_relaxed); }

 private:
  LruCache<Value> cache_;
  std::function<std::size_t(const Value&)> size_of_;
  std::mutex mutex_;  // in_flight_
  std::unordered_map<std::string, std::shared_future<Value>> in_flight_;
  std::atomic<std::int64_t> hits_{0}, misses_{0};
};

}  // namespace tabula::server
