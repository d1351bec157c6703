// The checkers endgame database: reading, probing and writing the file that
// `tabula endgame build` makes (endgame_build.h builds the values).
//
// Two file formats; `tabula endgame build` writes version 2 and both are read.
// All integers are little-endian. A position's code is the builder's
// (endgame_build.h): 0 a draw, else 1 + the plies to the end under perfect play
// (fastest win, slowest loss; odd plies a win for the side to move, even a
// loss; 1 lost now, no legal move).
//
// Version 2, compressed (EndgameFormat::kCompressed):
//   bytes 0-7    "TABULAEG"
//   bytes 8-11   version, 2
//   bytes 12-15  N, the largest number of pieces
//   bytes 16-19  n, the number of signatures: every signature of 1..N pieces
//   bytes 20-23  P, the positions of a block
//   then n entries of 32 bytes, in signatures_up_to(N) order:
//     4 bytes Black's men, Black's kings, White's men, White's kings; 4 zero bytes;
//     8 bytes the positions (the signature's index size, endgame_index.h);
//     8 bytes the number of its first block; 8 zero bytes
//   then B + 1 offsets of 8 bytes: where each block starts, then the file's end
//     (B: every signature's positions in blocks of P, its last block shorter);
//   then the blocks, each a zstd frame (with its checksum) of P codes
//     (endgame_blocks.h). A block is checked when it is first read: a probe
//     into a damaged one has no value (the search goes on without it) and
//     verify() names it.
// 6 pieces: 2.66 billion positions in 1.03 GB, 0.39 bytes a position (zstd level 9).
//
// Version 1, packed (EndgameFormat::kPacked; what earlier builds wrote):
//   bytes 0-23 as above with version 1 and bytes 20-23 zero; then n entries of
//   32 bytes: the signature as above; 8 bytes the positions; 8 bytes the offset
//   of its values; 8 bytes the offset of its distances; then the data, each
//   block at a multiple of 8:
//     values:    2 bits per position, position i in bits 2*(i%4) of byte i/4:
//                0 draw, 1 win, 2 loss, for Black to move (the side to move);
//     distances: 1 byte per position, the plies (0 for a draw and for a
//                position without a legal move).
//   1.25 bytes per position, every value checked when the file is opened.
//
// A position with White to move is read as its colour-flipped image (board.h
// flip()), so a file holds each position once.
//
// Values are under the board rules alone: the 40-move and repetition rules of
// the real game are not applied (as in the published databases; a long win can
// be a draw by the 40-move rule in a real game).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "engine/result.h"
#include "games/checkers/board.h"
#include "games/checkers/endgame_blocks.h"
#include "games/checkers/endgame_build.h"
#include "games/checkers/endgame_index.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers {

enum class EndgameOutcome : std::uint8_t { kDraw = 0, kWin = 1, kLoss = 2 };

// The file formats (the file comment); the number is the version in the header.
enum class EndgameFormat : std::uint32_t { kPacked = 1, kCompressed = 2 };

// Positions of a compressed block: a missed block costs about 12 microseconds
// (docs/benchmarks.md), and the 6-piece file is under a third of its packed size.
inline constexpr std::uint32_t kEndgameBlockPositions = 4096;
// Decompressed blocks kept by an open compressed database, by default.
inline constexpr std::size_t kEndgameCacheBytes = std::size_t{64} << 20;

struct EndgameValue {
  EndgameOutcome outcome = EndgameOutcome::kDraw;
  int plies = 0;  // to the end under perfect play; 0 for a draw
  // Plies signed for the side to move: > 0 a win, < 0 a loss, 0 a draw (and a
  // position already lost, which has no legal move).
  int signed_plies() const {
    return outcome == EndgameOutcome::kWin ? plies : outcome == EndgameOutcome::kLoss ? -plies : 0;
  }
  friend bool operator==(const EndgameValue&, const EndgameValue&) = default;
};

// "win", "draw", "loss".
const char* outcome_name(EndgameOutcome outcome);

// The file name of the N-piece database in a directory: checkers-N.edb.
std::string endgame_file_name(int max_pieces);

class EndgameDb {
 public:
  // The database file at `path`, mapped into memory. Errors name the file and
  // what is wrong: missing, not a database, truncated, a value out of range.
  static Result<std::shared_ptr<const EndgameDb>> open(
      const std::string& path, std::size_t cache_bytes = kEndgameCacheBytes);
  // The largest checkers-N.edb in `dir`; nullptr (not an error) if there is none.
  // Shared: while one caller holds it, another opening the same unchanged file
  // gets the same database (its mapping and its cache of blocks).
  static Result<std::shared_ptr<const EndgameDb>> open_in(const std::string& dir);
  // A database of freshly built values (no file).
  static std::shared_ptr<const EndgameDb> from_solved(const std::vector<SolvedSignature>& solved,
                                                      int max_pieces);

  ~EndgameDb();
  EndgameDb(const EndgameDb&) = delete;
  EndgameDb& operator=(const EndgameDb&) = delete;

  int max_pieces() const { return max_pieces_; }
  const std::string& path() const { return path_; }  // "" when not from a file
  EndgameFormat format() const { return format_; }
  std::uint64_t bytes() const { return size_; }

  // Reads every block of a compressed file (a packed one was checked when
  // opened): the positions checked, or an error naming the file, the signature
  // and the block that is damaged.
  Result<std::uint64_t> verify() const;

  // Position i of signature `s`'s index (Black to move) as the builder codes it
  // (endgame_build.h); nullopt outside the database or in a damaged block.
  std::optional<std::uint8_t> code_of(const Signature& s, std::uint64_t i) const;

  // The value of `board` for its side to move (either colour); nullopt when the
  // board has no piece or more than max_pieces(), or its block is damaged (the
  // first damaged block is reported once on stderr).
  std::optional<EndgameValue> probe(const Board& board) const;

  // The value the move leads to, from the mover's view (the child's value
  // turned around: a child lost in p plies is a win in p + 1).
  EndgameValue after_move(const Board& board, const NativeMove& move) const;

  // Every legal move of `board` (inside the database, with a legal move) that
  // keeps its value with the best distance: the fastest win, the slowest loss,
  // any drawing move. None when a value it needs is in a damaged block.
  std::vector<NativeMove> best_moves(const Board& board) const;

 private:
  struct Entry {
    SignatureIndex index;
    const std::uint8_t* values = nullptr;     // packed
    const std::uint8_t* distances = nullptr;  // packed
    std::uint64_t first_block = 0;            // compressed
  };
  EndgameDb() = default;
  static Result<std::shared_ptr<const EndgameDb>> read(std::shared_ptr<EndgameDb> db,
                                                       const std::string& name,
                                                       std::size_t cache_bytes);
  Result<bool> read_packed(const std::string& name);
  Result<bool> read_compressed(const std::string& name, std::size_t cache_bytes);
  // Position i's code (see the file comment), nullopt in a damaged block.
  std::optional<std::uint8_t> code(const Entry& entry, std::uint64_t i) const;
  Result<std::vector<std::uint8_t>> read_block(const Entry& entry, std::uint64_t block) const;

  int max_pieces_ = 0;
  EndgameFormat format_ = EndgameFormat::kPacked;
  std::uint32_t block_positions_ = 0;
  const std::uint8_t* block_offsets_ = nullptr;  // B + 1 offsets of 8 bytes
  std::uint64_t blocks_ = 0;
  std::unique_ptr<BlockCache> cache_;
  mutable std::once_flag damage_reported_;
  std::string path_;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  void* mapping_ = nullptr;          // mmap'ed file, or
  std::vector<std::uint8_t> owned_;  // an image in memory
  std::vector<const Entry*> slots_;  // by material, as Tables in endgame_build.cc
  std::vector<Entry> entries_;
};

// How a compressed file is written: zstd's level (1-22; higher is smaller and
// slower to write, not to read) and the threads compressing.
struct EndgameWriteOptions {
  EndgameFormat format = EndgameFormat::kCompressed;
  int level = 9;
  int threads = 1;
  std::uint32_t block_positions = kEndgameBlockPositions;
};

// Builds the database of up to options.max_pieces pieces and writes it to
// `path` (parent directories created). Finished signatures go to `path`.parts/
// as they finish, so a run that is stopped or killed continues from them when
// started again; the directory is removed once the file is written.
struct EndgameFileReport {
  std::string path;
  std::uint64_t positions = 0, bytes = 0;
  double compress_seconds = 0;  // of `seconds`, writing the compressed file
  int signatures = 0, resumed = 0;
  double seconds = 0;
};
// The file is compressed with `write`, on the build's threads.
Result<EndgameFileReport> build_endgame_file(const std::string& path, EndgameBuildOptions options,
                                             EndgameWriteOptions write = {});

// Every signature's codes read back from `db` (the builder's form, for
// rewriting a file in another format); a damaged block leaves its codes 0.
std::vector<SolvedSignature> solved_signatures(const EndgameDb& db);

// The file image of a complete build (every signature of 1..max_pieces).
std::vector<std::uint8_t> endgame_image(const std::vector<SolvedSignature>& solved, int max_pieces,
                                        const EndgameWriteOptions& options = {});
// Writes the image to `path` (through a temporary file and a rename).
Result<std::uint64_t> write_endgame_file(const std::string& path,
                                         const std::vector<SolvedSignature>& solved, int max_pieces,
                                         const EndgameWriteOptions& options = {});

}  // namespace tabula::checkers
