// Material signatures and the perfect index of checkers endgame positions.
//
// A signature is the material on the board: Black's men and kings, White's men
// and kings. The endgame database (endgame_db.h) keeps, for every signature of
// up to N pieces, the value of every placement of that material with Black to
// move; a position with White to move is looked up as its colour-flipped image
// (board.h flip(): Black's pieces become White's on the rotated squares), which
// has Black to move and the flipped signature. So the positions of a signature
// with Black to move are exactly the positions counted in Schaeffer et al.,
// "Checkers Is Solved" (Science 2007), Table 1 (side to move not counted): men
// never stand on the row where they would be crowned (Black's 29-32, White's
// 1-4), either side may have no piece.
//
// The index of a placement is a bijection onto [0, size()): Black's men are
// ranked as a combination of the 28 squares 1-28, White's men as a combination
// of the squares 5-32 that Black's men leave free (how many depends on Black's
// men, so an offset table by the rank of Black's men keeps the index dense),
// then Black's kings among the squares still free, then White's kings. A
// combination's rank is its colexicographic rank, sum over its squares of
// C(position among the free squares, 1-based order) (Knuth, TAOCP 7.2.1.3).
//
// Notation (the `start=endgame:...` parameter, `tabula endgame` output): Black's
// material then White's, each as a count of kings `nK` then a count of men `nM`
// (either may be left out, not both), or `0` for a side with no piece:
// `2K1K` two black kings against one white king, `1K1M1K` a black king and man
// against a white king, `2M1K`, `1K1M1M1K`, `3K0`. Within a side the kings come
// first, which makes the split between the sides unambiguous.
#pragma once

#include <array>
#include <compare>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/result.h"
#include "games/checkers/board.h"

namespace tabula::checkers {

// Population count (SWAR, Hacker's Delight 5-1): the portable x86-64 baseline
// has no POPCNT instruction and the library call is slow in the index's hot loop.
constexpr int bit_count(Mask x) {
  x = x - ((x >> 1) & 0x55555555u);
  x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
  x = (x + (x >> 4)) & 0x0F0F0F0Fu;
  return static_cast<int>((x * 0x01010101u) >> 24);
}
static_assert(bit_count(0xFFFFFFFFu) == 32 && bit_count(0x80000001u) == 2);

struct Signature {
  int black_men = 0, black_kings = 0, white_men = 0, white_kings = 0;
  friend auto operator<=>(const Signature&, const Signature&) = default;

  int pieces() const { return black_men + black_kings + white_men + white_kings; }
  int men() const { return black_men + white_men; }
  // The material of the colour-flipped position.
  Signature flipped() const { return {white_men, white_kings, black_men, black_kings}; }
};

Signature signature_of(const Board& board);

// A dense number for signatures with at most 6 of each kind, for tables by
// material: 0 <= signature_slot(s) < kSignatureSlots.
inline constexpr int kSignatureSlots = 7 * 7 * 7 * 7;
constexpr int signature_slot(const Signature& s) {
  return ((s.black_men * 7 + s.black_kings) * 7 + s.white_men) * 7 + s.white_kings;
}

// `2K1K`, `1K1M1K`, `3K0` (see the file comment).
std::string to_string(const Signature& signature);

// One signature in the notation above (both sides may not be empty).
Result<Signature> parse_signature(std::string_view text);

// A list of signatures: comma-separated signatures, or `pieces<=N` for every
// signature of 2..N pieces with pieces on both sides (1 <= N <= 6). Duplicates
// are dropped; the order is that of endgame_order().
Result<std::vector<Signature>> parse_signatures(std::string_view text);

// Every signature of 1..max_pieces pieces, in build order: by pieces, then by
// men (a capture lowers the pieces, a crowning the men, so every signature a
// move can lead to comes earlier or has the same material), then by counts.
std::vector<Signature> signatures_up_to(int max_pieces);
bool endgame_order(const Signature& a, const Signature& b);

// C(n, k) for 0 <= n <= 32, 0 <= k <= 32 (0 when k > n).
std::uint64_t binomial(int n, int k);

// The perfect index of one signature's placements (Black to move).
class SignatureIndex {
 public:
  explicit SignatureIndex(Signature signature);

  const Signature& signature() const { return signature_; }
  std::uint64_t size() const { return size_; }
  // The index of `board`, which has this signature (its side to move is ignored).
  std::uint64_t index(const Board& board) const;
  // The placement with index i < size(), Black to move.
  Board board(std::uint64_t i) const;

 private:
  Signature signature_;
  std::uint64_t size_ = 0;
  std::uint64_t black_kings_count_ = 0;  // C(free after the men, black kings)
  std::uint64_t white_kings_count_ = 0;  // C(free after the black kings, white kings)
  // By the rank of Black's men: the first index of those placements (one more
  // entry, size(), at the end).
  std::vector<std::uint64_t> men_offset_;
};

// The positions of a list of signatures with either side to move, numbered
// densely: the starts of `start=endgame:...` episodes (checkers.h) and the
// positions `tabula eval --vs endgame-db` goes through. Position 2i of a
// signature S is S's placement i with Black to move, 2i + 1 the flip of
// placement i of S's flip (White to move, S's material).
class SignaturePositions {
 public:
  explicit SignaturePositions(std::vector<Signature> signatures);
  const std::vector<Signature>& signatures() const { return signatures_; }
  std::uint64_t size() const { return offsets_.back(); }
  Board board(std::uint64_t i) const;

 private:
  std::vector<Signature> signatures_;
  std::vector<SignatureIndex> black_to_move_, white_to_move_;  // S's index, its flip's
  std::vector<std::uint64_t> offsets_;  // first position of each, then size()
};

// The number of positions with `pieces` pieces (side to move not counted): the
// sum of the index sizes of its signatures.
std::uint64_t positions_with_pieces(int pieces);

}  // namespace tabula::checkers
