#include "games/checkers/endgame_blocks.h"

#include <zstd.h>

#include <algorithm>
#include <string>

namespace tabula::checkers {

namespace {
// One context per thread and direction: creating one (at level 9, megabytes
// of tables) costs more than compressing or decoding a small block.
struct CompressContext {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ~CompressContext() { ZSTD_freeCCtx(cctx); }
};
struct DecompressContext {
  ZSTD_DCtx* dctx = ZSTD_createDCtx();
  ~DecompressContext() { ZSTD_freeDCtx(dctx); }
};
}  // namespace

std::vector<std::uint8_t> compress_block(std::span<const std::uint8_t> codes, int level) {
  thread_local CompressContext context;
  std::vector<std::uint8_t> frame(ZSTD_compressBound(codes.size()));
  ZSTD_CCtx_setParameter(context.cctx, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(context.cctx, ZSTD_c_checksumFlag, 1);
  const std::size_t size =
      ZSTD_compress2(context.cctx, frame.data(), frame.size(), codes.data(), codes.size());
  // Compressing into a buffer of ZSTD_compressBound cannot fail.
  frame.resize(ZSTD_isError(size) ? 0 : size);
  return frame;
}

Result<bool> decompress_block(std::span<const std::uint8_t> frame, std::span<std::uint8_t> out) {
  thread_local DecompressContext context;
  const std::uint64_t declared = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (declared != out.size()) {
    return make_error("the block does not hold " + std::to_string(out.size()) + " positions");
  }
  const std::size_t size =
      ZSTD_decompressDCtx(context.dctx, out.data(), out.size(), frame.data(), frame.size());
  if (ZSTD_isError(size)) return make_error(std::string("zstd: ") + ZSTD_getErrorName(size));
  if (size != out.size()) {
    return make_error("the block holds " + std::to_string(size) + " positions, not " +
                      std::to_string(out.size()));
  }
  return true;
}

BlockCache::BlockCache(std::size_t max_bytes, std::size_t block_bytes)
    : slots_per_shard_(
          std::max<std::size_t>(1, max_bytes / std::max<std::size_t>(1, block_bytes) / kShards)),
      shards_(new Shard[kShards]) {}

bool BlockCache::lookup(std::uint64_t block, std::size_t offset, std::uint8_t& code) const {
  Shard& shard = shards_[block % kShards];
  std::lock_guard lock(shard.mutex);
  const auto found = shard.where.find(block);
  if (found == shard.where.end()) return false;
  Slot& slot = shard.slots[found->second];
  slot.referenced = true;
  code = slot.codes[offset];
  return true;
}

void BlockCache::insert(std::uint64_t block, std::vector<std::uint8_t> codes) const {
  Shard& shard = shards_[block % kShards];
  std::lock_guard lock(shard.mutex);
  if (shard.where.contains(block)) return;  // another thread decompressed it too
  std::size_t at = shard.slots.size();
  if (at < slots_per_shard_) {
    shard.slots.emplace_back();
  } else {
    // Clock: pass over referenced slots once, clearing their bit.
    while (shard.slots[shard.hand].referenced) {
      shard.slots[shard.hand].referenced = false;
      shard.hand = (shard.hand + 1) % shard.slots.size();
    }
    at = shard.hand;
    shard.hand = (shard.hand + 1) % shard.slots.size();
    shard.where.erase(shard.slots[at].block);
  }
  Slot& slot = shard.slots[at];
  slot = {block, true, std::move(codes)};
  shard.where[block] = at;
}

}  // namespace tabula::checkers
