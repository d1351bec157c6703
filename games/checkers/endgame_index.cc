#include "games/checkers/endgame_index.h"

#include <algorithm>
#include <cassert>
#include <cctype>

namespace tabula::checkers {
namespace {

inline constexpr Mask kBlackMenSquares = ~crown_row(kBlack);  // 1-28
inline constexpr Mask kWhiteMenSquares = ~crown_row(kWhite);  // 5-32

struct Binomials {
  std::array<std::array<std::uint64_t, 33>, 33> c{};
};
constexpr Binomials make_binomials() {
  Binomials b;
  for (int n = 0; n <= 32; ++n) {
    b.c[n][0] = 1;
    for (int k = 1; k <= n; ++k) b.c[n][k] = b.c[n - 1][k - 1] + (k < n ? b.c[n - 1][k] : 0);
  }
  return b;
}
inline constexpr Binomials kBinomials = make_binomials();
static_assert(kBinomials.c[32][4] == 35960 && kBinomials.c[28][5] == 98280);

// The colexicographic rank of `pieces` (a subset of `free`) among the
// combinations of the free squares: the sum of C(p_i, i) over the pieces in
// increasing order, p_i counting the free squares below the i-th piece.
std::uint64_t rank_among(Mask pieces, Mask free) {
  std::uint64_t rank = 0;
  int order = 1;
  for (Mask m = pieces; m; m &= m - 1, ++order) {
    rank += kBinomials.c[bit_count(free & ((m & (~m + 1)) - 1))][order];
  }
  return rank;
}

// The free square with `n` free squares below it.
Mask nth_free(Mask free, int n) {
  for (; n > 0; --n) free &= free - 1;
  return free & (~free + 1);
}

// The combination of `count` free squares with colex rank `rank`: the largest
// piece first, at the largest position p with C(p, count) <= rank.
Mask unrank_among(std::uint64_t rank, int count, Mask free) {
  Mask pieces = 0;
  int p = bit_count(free);
  for (int order = count; order >= 1; --order) {
    do --p;
    while (kBinomials.c[p][order] > rank);
    rank -= kBinomials.c[p][order];
    pieces |= nth_free(free, p);
  }
  return pieces;
}

// Reads a signature side: `0`, or `nK`, `nM`, `nKnM` (tokens already split).
struct Token {
  int count;
  char kind;  // 'K', 'M', or '0' for the empty side
};

bool side_of(const std::vector<Token>& tokens, std::size_t begin, std::size_t end, int& men,
             int& kings) {
  men = kings = 0;
  if (begin == end) return false;
  if (tokens[begin].kind == '0') return end - begin == 1;
  std::size_t i = begin;
  if (tokens[i].kind == 'K') kings = tokens[i++].count;
  if (i < end && tokens[i].kind == 'M') men = tokens[i++].count;
  return i == end;
}

}  // namespace

std::uint64_t binomial(int n, int k) {
  assert(n >= 0 && n <= 32 && k >= 0 && k <= 32);
  return k > n ? 0 : kBinomials.c[n][k];
}

Signature signature_of(const Board& b) {
  return {bit_count(b.black & ~b.kings), bit_count(b.black & b.kings),
          bit_count(b.white & ~b.kings), bit_count(b.white & b.kings)};
}

std::string to_string(const Signature& s) {
  const auto side = [](int men, int kings) {
    if (men == 0 && kings == 0) return std::string("0");
    std::string text;
    if (kings > 0) text += std::to_string(kings) + "K";
    if (men > 0) text += std::to_string(men) + "M";
    return text;
  };
  return side(s.black_men, s.black_kings) + side(s.white_men, s.white_kings);
}

Result<Signature> parse_signature(std::string_view text) {
  const auto fail = [&](const std::string& why) {
    return make_error("bad endgame signature '" + std::string(text) + "': " + why +
                      " (write Black's material then White's, kings first: 2K1K, 1K1M1K, 2M1K)");
  };
  std::vector<Token> tokens;
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '0') {  // a side without pieces (a count never starts with 0)
      tokens.push_back({0, '0'});
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
    if (j == i) return fail("expected a number at '" + std::string(text.substr(i)) + "'");
    if (j - i > 2) return fail("count '" + std::string(text.substr(i, j - i)) + "' is too large");
    const int count = std::stoi(std::string(text.substr(i, j - i)));
    const char kind =
        j < text.size() ? static_cast<char>(std::toupper(static_cast<unsigned char>(text[j]))) : 0;
    if (kind != 'K' && kind != 'M') {
      return fail("the count " + std::to_string(count) + " needs K (kings) or M (men)");
    }
    tokens.push_back({count, kind});
    i = j + 1;
  }
  Signature found;
  int splits = 0;
  for (std::size_t split = 1; split < tokens.size(); ++split) {
    Signature s;
    if (side_of(tokens, 0, split, s.black_men, s.black_kings) &&
        side_of(tokens, split, tokens.size(), s.white_men, s.white_kings)) {
      found = s;
      ++splits;
    }
  }
  if (splits != 1) return fail("it is not one side's material followed by the other's");
  if (found.pieces() == 0) return fail("there is no piece");
  if (found.black_men + found.black_kings > 12 || found.white_men + found.white_kings > 12) {
    return fail("a side has more than 12 pieces");
  }
  return found;
}

Result<std::vector<Signature>> parse_signatures(std::string_view text) {
  std::vector<Signature> signatures;
  constexpr std::string_view kPieces = "pieces<=";
  if (text.substr(0, kPieces.size()) == kPieces) {
    const std::string_view number = text.substr(kPieces.size());
    if (number.size() != 1 || number[0] < '2' || number[0] > '6') {
      return make_error("bad endgame signatures '" + std::string(text) +
                        "': pieces<=N takes N from 2 to 6");
    }
    for (const Signature& s : signatures_up_to(number[0] - '0')) {
      if (s.black_men + s.black_kings > 0 && s.white_men + s.white_kings > 0)
        signatures.push_back(s);
    }
    return signatures;
  }
  for (std::size_t begin = 0;;) {
    const std::size_t comma = text.find(',', begin);
    auto s = parse_signature(text.substr(begin, comma - begin));
    if (!s) return make_error(s.error());
    signatures.push_back(*s);
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  std::sort(signatures.begin(), signatures.end(), endgame_order);
  signatures.erase(std::unique(signatures.begin(), signatures.end()), signatures.end());
  return signatures;
}

bool endgame_order(const Signature& a, const Signature& b) {
  if (a.pieces() != b.pieces()) return a.pieces() < b.pieces();
  if (a.men() != b.men()) return a.men() < b.men();
  return a < b;
}

std::vector<Signature> signatures_up_to(int max_pieces) {
  std::vector<Signature> out;
  for (int bm = 0; bm <= max_pieces; ++bm)
    for (int bk = 0; bm + bk <= max_pieces; ++bk)
      for (int wm = 0; bm + bk + wm <= max_pieces; ++wm)
        for (int wk = 0; bm + bk + wm + wk <= max_pieces; ++wk)
          if (bm + bk + wm + wk > 0) out.push_back({bm, bk, wm, wk});
  std::sort(out.begin(), out.end(), endgame_order);
  return out;
}

SignatureIndex::SignatureIndex(Signature signature) : signature_(signature) {
  const Signature& s = signature_;
  assert(s.black_men <= 28 && s.white_men <= 28 && s.pieces() <= 32);
  const int free = 32 - s.black_men - s.white_men;
  black_kings_count_ = binomial(free, s.black_kings);
  white_kings_count_ = binomial(free - s.black_kings, s.white_kings);
  const std::uint64_t kings = black_kings_count_ * white_kings_count_;
  const std::uint64_t black_placements = binomial(28, s.black_men);
  men_offset_.resize(black_placements + 1);
  std::uint64_t offset = 0;
  for (std::uint64_t r = 0; r < black_placements; ++r) {
    men_offset_[r] = offset;
    const Mask black = unrank_among(r, s.black_men, kBlackMenSquares);
    offset += binomial(bit_count(kWhiteMenSquares & ~black), s.white_men) * kings;
  }
  men_offset_[black_placements] = offset;
  size_ = offset;
}

std::uint64_t SignatureIndex::index(const Board& b) const {
  const Mask black_men = b.black & ~b.kings, white_men = b.white & ~b.kings;
  const Mask black_kings = b.black & b.kings, white_kings = b.white & b.kings;
  const Mask free = ~(black_men | white_men);
  const std::uint64_t men = men_offset_[rank_among(black_men, kBlackMenSquares)];
  const std::uint64_t white = rank_among(white_men, kWhiteMenSquares & ~black_men);
  const std::uint64_t kings = rank_among(black_kings, free) * white_kings_count_ +
                              rank_among(white_kings, free & ~black_kings);
  return men + white * black_kings_count_ * white_kings_count_ + kings;
}

Board SignatureIndex::board(std::uint64_t i) const {
  assert(i < size_);
  const Signature& s = signature_;
  const auto r = static_cast<std::uint64_t>(
      std::upper_bound(men_offset_.begin(), men_offset_.end(), i) - men_offset_.begin() - 1);
  std::uint64_t rest = i - men_offset_[r];
  const std::uint64_t white_kings_rank = rest % white_kings_count_;
  rest /= white_kings_count_;
  const std::uint64_t black_kings_rank = rest % black_kings_count_;
  const std::uint64_t white_men_rank = rest / black_kings_count_;
  const Mask black_men = unrank_among(r, s.black_men, kBlackMenSquares);
  const Mask white_men = unrank_among(white_men_rank, s.white_men, kWhiteMenSquares & ~black_men);
  const Mask free = ~(black_men | white_men);
  const Mask black_kings = unrank_among(black_kings_rank, s.black_kings, free);
  const Mask white_kings = unrank_among(white_kings_rank, s.white_kings, free & ~black_kings);
  return {black_men | black_kings, white_men | white_kings, black_kings | white_kings, kBlack};
}

SignaturePositions::SignaturePositions(std::vector<Signature> signatures)
    : signatures_(std::move(signatures)), offsets_{0} {
  for (const Signature& s : signatures_) {
    black_to_move_.emplace_back(s);
    white_to_move_.emplace_back(s.flipped());
    offsets_.push_back(offsets_.back() + 2 * black_to_move_.back().size());
  }
}

Board SignaturePositions::board(std::uint64_t i) const {
  assert(i < size());
  const auto n = static_cast<std::size_t>(std::upper_bound(offsets_.begin(), offsets_.end(), i) -
                                          offsets_.begin() - 1);
  const std::uint64_t local = i - offsets_[n];
  return local % 2 == 0 ? black_to_move_[n].board(local / 2)
                        : flip(white_to_move_[n].board(local / 2));
}

std::uint64_t positions_with_pieces(int pieces) {
  std::uint64_t total = 0;
  for (const Signature& s : signatures_up_to(pieces))
    if (s.pieces() == pieces) total += SignatureIndex(s).size();
  return total;
}

}  // namespace tabula::checkers
