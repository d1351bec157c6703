// Deterministic pseudo-random numbers. Every random choice in Tabula (exploration,
// random opponents, Zobrist keys) draws from these so that a seed fixes a whole
// run bit for bit on every platform; std::mt19937 would do, but its distributions
// are implementation-defined, so we derive integers and doubles ourselves.
#pragma once

#include <array>
#include <cstdint>

namespace tabula {

// SplitMix64 (Steele, Lea, Flood 2014): seeds other generators and fills tables.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// xoshiro256** (Blackman, Vigna 2018): fast, small state, good statistical quality.
class Rng {
 public:
  explicit constexpr Rng(std::uint64_t seed = 0) {
    for (auto& word : state_) word = splitmix64(seed);
  }

  constexpr std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; the tiny bias
  // for n far below 2^64 is irrelevant here and keeps it branch-free).
  constexpr std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>(((next() >> 32) * n) >> 32);
  }

  // Uniform double in [0, 1) with 53 random bits.
  constexpr double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // An independent stream for worker `index` (threads, per-game generators).
  constexpr Rng fork(std::uint64_t index) const {
    std::uint64_t seed = state_[0] ^ (0xD1B54A32D192ED03ULL * (index + 1));
    return Rng(splitmix64(seed));
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> state_{};
};

// A table of N Zobrist keys, generated at compile time from a fixed seed so hashes
// are identical across builds and runs (never std::hash, which may differ).
template <std::size_t N>
constexpr std::array<std::uint64_t, N> zobrist_keys(std::uint64_t seed) {
  std::array<std::uint64_t, N> keys{};
  for (auto& key : keys) key = splitmix64(seed);
  return keys;
}

}  // namespace tabula
