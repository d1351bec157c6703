// The caches of costly HTTP answers: bounded in bytes, least recently used out,
// one computation per key however many ask at once.
#include "server/lru_cache.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace tabula::server {
namespace {

using namespace std::chrono_literals;

TEST(LruCache, StaysWithinItsBoundAndDropsTheLeastRecentlyUsed) {
  // Each entry costs its value, its key (2 bytes) and the 128 of bookkeeping.
  constexpr std::size_t kEntry = 1000 + 2 + 128;
  LruCache<std::string> cache(3 * kEntry);
  cache.put("k1", std::string(1000, 'a'), 1000);
  cache.put("k2", std::string(1000, 'b'), 1000);
  cache.put("k3", std::string(1000, 'c'), 1000);
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_EQ(cache.bytes(), 3 * kEntry);
  ASSERT_TRUE(cache.get("k1"));  // k1 is now the most recent; k2 the least
  cache.put("k4", std::string(1000, 'd'), 1000);
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_LE(cache.bytes(), cache.max_bytes());
  EXPECT_FALSE(cache.get("k2"));
  EXPECT_EQ(cache.get("k1").value(), std::string(1000, 'a'));
  EXPECT_TRUE(cache.get("k3"));
  EXPECT_TRUE(cache.get("k4"));
  // A value bigger than the whole cache is not kept, and drops nothing.
  cache.put("k5", std::string(5000, 'e'), 5000);
  EXPECT_FALSE(cache.get("k5"));
  EXPECT_EQ(cache.size(), 3u);
  // Replacing a key counts its new size only.
  cache.put("k1", "x", 1);
  EXPECT_EQ(cache.get("k1").value(), "x");
  EXPECT_EQ(cache.bytes(), 2 * kEntry + 1 + 2 + 128);
}

TEST(ComputedCache, ComputesAKeyOnceHoweverManyAskAtOnce) {
  ComputedCache<std::string> cache(1 << 20, [](const std::string& v) { return v.size(); });
  std::atomic<int> computed = 0;
  std::atomic<bool> release = false;
  const auto compute = [&] {
    ++computed;
    while (!release) std::this_thread::sleep_for(1ms);  // the others arrive meanwhile
    return std::string("trace");
  };
  std::vector<std::thread> callers;
  std::atomic<int> answered = 0;
  for (int i = 0; i < 6; ++i) {
    callers.emplace_back([&] {
      EXPECT_EQ(cache.get("q", compute), "trace");
      ++answered;
    });
  }
  while (computed == 0) std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(50ms);  // every caller is waiting now, on the one computation
  EXPECT_EQ(answered, 0);
  release = true;
  for (auto& caller : callers) caller.join();
  EXPECT_EQ(computed, 1);
  bool fresh = true;
  EXPECT_EQ(cache.get("q", compute, &fresh), "trace");
  EXPECT_FALSE(fresh);  // from the cache
  EXPECT_EQ(computed, 1);
}

TEST(ComputedCache, AValueNotToKeepAndAFailureAreComputedAgain) {
  ComputedCache<std::string> cache(1 << 20, [](const std::string& v) {
    return v == "transient" ? ComputedCache<std::string>::kDoNotKeep : v.size();
  });
  int computed = 0;
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(cache.get("k",
                        [&] {
                          ++computed;
                          return std::string("transient");
                        }),
              "transient");
  }
  EXPECT_EQ(computed, 2);
  EXPECT_THROW(cache.get("bad", []() -> std::string { throw std::runtime_error("disk"); }),
               std::runtime_error);
  EXPECT_EQ(cache.get("bad", [] { return std::string("ok"); }), "ok");  // not stuck in flight
}

TEST(ComputedCache, ManyDistinctKeysStayWithinTheBound) {
  constexpr std::size_t kBound = 64 * 1024;
  ComputedCache<std::string> cache(kBound, [](const std::string& v) { return v.size(); });
  for (int i = 0; i < 500; ++i) {
    const std::string key = "trace?seed=" + std::to_string(i);
    EXPECT_EQ(cache.get(key, [] { return std::string(4000, 't'); }).size(), 4000u);
    ASSERT_LE(cache.entries().bytes(), kBound) << i;
  }
  EXPECT_EQ(cache.entries().size(), kBound / (4000 + 128 + 14));
}

}  // namespace
}  // namespace tabula::server
