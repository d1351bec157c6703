// The checkers endgame database: reading, probing and writing the file that
// `tabula endgame build` makes (endgame_build.h builds the values).
//
// File format (version 1; all integers little-endian):
//   bytes 0-7    "TABULAEG"
//   bytes 8-11   version, 1
//   bytes 12-15  N, the largest number of pieces
//   bytes 16-19  n, the number of signatures: every signature of 1..N pieces
//   bytes 20-23  0
//   then n entries of 32 bytes, in signatures_up_to(N) order:
//     4 bytes Black's men, Black's kings, White's men, White's kings; 4 zero bytes;
//     8 bytes the positions (the signature's index size, endgame_index.h);
//     8 bytes the offset of its values; 8 bytes the offset of its distances
//   then the data, each block starting at a multiple of 8:
//     values:    2 bits per position, position i in bits 2*(i%4) of byte i/4:
//                0 draw, 1 win, 2 loss, for Black to move (the side to move);
//     distances: 1 byte per position, the plies to the end under perfect play
//                (fastest win, slowest loss; 0 for a draw and for a position
//                without a legal move; a win's plies are odd, a loss's even).
// A position with White to move is read as its colour-flipped image (board.h
// flip()), so the file holds each position once. 1.25 bytes per position: 4
// pieces 8.9 MB, 5 pieces 186 MB (docs/benchmarks.md).
//
// Values are under the board rules alone: the 40-move and repetition rules of
// the real game are not applied (as in the published databases; a long win can
// be a draw by the 40-move rule in a real game).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/result.h"
#include "games/checkers/board.h"
#include "games/checkers/endgame_build.h"
#include "games/checkers/endgame_index.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers {

enum class EndgameOutcome : std::uint8_t { kDraw = 0, kWin = 1, kLoss = 2 };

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
  static Result<std::shared_ptr<const EndgameDb>> open(const std::string& path);
  // The largest checkers-N.edb in `dir`; nullptr (not an error) if there is none.
  static Result<std::shared_ptr<const EndgameDb>> open_in(const std::string& dir);
  // A database of freshly built values (no file).
  static std::shared_ptr<const EndgameDb> from_solved(const std::vector<SolvedSignature>& solved,
                                                      int max_pieces);

  ~EndgameDb();
  EndgameDb(const EndgameDb&) = delete;
  EndgameDb& operator=(const EndgameDb&) = delete;

  int max_pieces() const { return max_pieces_; }
  const std::string& path() const { return path_; }  // "" when not from a file

  // The value of `board` for its side to move (either colour); nullopt when the
  // board has no piece or more than max_pieces().
  std::optional<EndgameValue> probe(const Board& board) const;

  // The value the move leads to, from the mover's view (the child's value
  // turned around: a child lost in p plies is a win in p + 1).
  EndgameValue after_move(const Board& board, const NativeMove& move) const;

  // Every legal move of `board` (inside the database, with a legal move) that
  // keeps its value with the best distance: the fastest win, the slowest loss,
  // any drawing move.
  std::vector<NativeMove> best_moves(const Board& board) const;

 private:
  struct Entry {
    SignatureIndex index;
    const std::uint8_t* values = nullptr;
    const std::uint8_t* distances = nullptr;
  };
  EndgameDb() = default;
  static Result<std::shared_ptr<const EndgameDb>> read(std::shared_ptr<EndgameDb> db,
                                                       const std::string& name);

  int max_pieces_ = 0;
  std::string path_;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  void* mapping_ = nullptr;          // mmap'ed file, or
  std::vector<std::uint8_t> owned_;  // an image in memory
  std::vector<const Entry*> slots_;  // by material, as Tables in endgame_build.cc
  std::vector<Entry> entries_;
};

// Builds the database of up to options.max_pieces pieces and writes it to
// `path` (parent directories created). Finished signatures go to `path`.parts/
// as they finish, so a run that is stopped or killed continues from them when
// started again; the directory is removed once the file is written.
struct EndgameFileReport {
  std::string path;
  std::uint64_t positions = 0, bytes = 0;
  int signatures = 0, resumed = 0;
  double seconds = 0;
};
Result<EndgameFileReport> build_endgame_file(const std::string& path, EndgameBuildOptions options);

// The file image of a complete build (every signature of 1..max_pieces).
std::vector<std::uint8_t> endgame_image(const std::vector<SolvedSignature>& solved, int max_pieces);
// Writes the image to `path` (through a temporary file and a rename).
Result<std::uint64_t> write_endgame_file(const std::string& path,
                                         const std::vector<SolvedSignature>& solved,
                                         int max_pieces);

}  // namespace tabula::checkers
