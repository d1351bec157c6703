// The compressed endgame file's blocks (endgame_db.h, format version 2): runs
// of position codes compressed one by one with zstd, and the cache that keeps
// the most recently probed of them decompressed.
//
// Why blocks: a probe wants one byte, and the 6-piece file's 2.66 billion
// positions do not fit in memory uncompressed beside everything else a server
// holds; a block of a few thousand positions decompresses in microseconds, and
// a search's probes fall into few blocks (the positions of one subtree share
// their material and most of their squares), so a small cache answers nearly
// all of them. Each block is a zstd frame with its content checksum, so a
// damaged block is found when it is read, not played.
//
// zstd (Debian's libzstd) rather than hand-written run-length coding: it
// compresses the codes several times better than RLE and decompresses faster
// than the probe's other work; it is maintained and already on every Debian
// system (dpkg and systemd link it).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <unordered_map>
#include <vector>

#include "engine/result.h"

namespace tabula::checkers {

// One block's codes as a zstd frame with a content checksum, at `level`.
std::vector<std::uint8_t> compress_block(std::span<const std::uint8_t> codes, int level);

// Decompresses one frame into exactly `out.size()` codes; an error says what
// zstd found (a bad checksum, a truncated frame, another size).
Result<bool> decompress_block(std::span<const std::uint8_t> frame, std::span<std::uint8_t> out);

// Decompressed blocks by number, shared by every thread that probes one
// database: sharded by block number, each shard under its own mutex with a
// clock (second-chance) replacement, so probes from the searches of several
// games rarely wait on one another and never on a decompression.
class BlockCache {
 public:
  // Keeps up to `max_bytes` of decompressed blocks of `block_bytes` each.
  BlockCache(std::size_t max_bytes, std::size_t block_bytes);

  // The code at `offset` of block `block` when the block is cached.
  bool lookup(std::uint64_t block, std::size_t offset, std::uint8_t& code) const;
  // Keeps a decompressed block (of block_bytes or fewer codes).
  void insert(std::uint64_t block, std::vector<std::uint8_t> codes) const;

 private:
  static constexpr int kShards = 64;
  struct Slot {
    std::uint64_t block = 0;
    bool referenced = false;
    std::vector<std::uint8_t> codes;
  };
  struct Shard {
    std::mutex mutex;
    std::unordered_map<std::uint64_t, std::size_t> where;  // block -> slot
    std::vector<Slot> slots;
    std::size_t hand = 0;
  };
  std::size_t slots_per_shard_;
  std::unique_ptr<Shard[]> shards_;
};

}  // namespace tabula::checkers
