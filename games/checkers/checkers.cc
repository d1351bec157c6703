#include "games/checkers/checkers.h"

#include <cctype>

#include "games/checkers/endgame_db.h"
#include "games/checkers/notation.h"

namespace tabula::checkers {
namespace {

// Zobrist keys (fixed seed): 4 piece kinds x 32 squares, side to move, the
// 40-move count, and one per history byte value.
enum : int {
  kSideKey = 128,
  kCountKeys = 129,
  kHistoryKeys = kCountKeys + 256,
  kNumKeys = kHistoryKeys + 128
};
inline constexpr auto kZobrist = zobrist_keys<kNumKeys>(0xC0DEC4EC4E250001ULL);

std::uint64_t board_hash(const Board& b) {
  std::uint64_t h = b.side == kWhite ? kZobrist[kSideKey] : 0;
  const Mask masks[4] = {b.black & ~b.kings, b.white & ~b.kings, b.black & b.kings,
                         b.white & b.kings};
  for (int kind = 0; kind < 4; ++kind)
    for (Mask m = masks[kind]; m; m &= m - 1) h ^= kZobrist[kind * 32 + std::countr_zero(m)];
  return h;
}

// Takes back a reversible king move (history byte `code`); false if the board
// does not fit it (no king of the side that moved on its end square, or its
// start square occupied).
bool undo_king_move(Board& b, int code) {
  const int from = code / kNumDirections, to = kGeometry.neighbour[from][code % kNumDirections];
  if (to < 0) return false;
  const int mover = b.side ^ 1;
  Mask& pieces = mover == kBlack ? b.black : b.white;
  if (!(pieces & b.kings & bit(to)) || !(b.empty() & bit(from))) return false;
  pieces = (pieces & ~bit(to)) | bit(from);
  b.kings = (b.kings & ~bit(to)) | bit(from);
  b.side = static_cast<std::uint8_t>(mover);
  return true;
}

// How often the current position (board and side to move) has occurred since
// the last irreversible move, counting itself.
int occurrences(const State& s) {
  int count = 1;
  Board b = s.board;
  for (std::size_t back = 1; back <= s.history.size(); ++back) {
    const bool undone =
        undo_king_move(b, static_cast<unsigned char>(s.history[s.history.size() - back]));
    assert(undone);
    (void)undone;
    if (back % 2 == 0 && b == s.board) ++count;
  }
  return count;
}

void append_bytes(std::string& out, Mask mask) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((mask >> (8 * i)) & 0xFF);
}

Result<bool> parse_switch(const std::string& name, const std::string& value) {
  if (value == "1" || value == "true" || value == "on") return true;
  if (value == "0" || value == "false" || value == "off") return false;
  return make_error("checkers parameter " + name + "='" + value + "': use 1 (on) or 0 (off)");
}

// The endgame database as the search sees it.
class EndgameOracle final : public Oracle<State> {
 public:
  explicit EndgameOracle(std::shared_ptr<const EndgameDb> db) : db_(std::move(db)) {}
  std::optional<int> probe(const State& s) const override {
    const auto value = db_->probe(s.board);
    if (!value) return std::nullopt;
    return value->signed_plies();
  }

 private:
  std::shared_ptr<const EndgameDb> db_;
};

}  // namespace

Result<std::shared_ptr<const Oracle<State>>> Checkers::open_oracle(const std::string& dir) const {
  auto db = EndgameDb::open_in(dir);
  if (!db) return make_error(db.error());
  if (!*db) return std::shared_ptr<const Oracle<State>>();
  return std::shared_ptr<const Oracle<State>>(std::make_shared<EndgameOracle>(std::move(*db)));
}

Result<Checkers> Checkers::create(const GameParams& params) {
  Rules rules;
  bool draw_rules_given = false;
  std::shared_ptr<const SignaturePositions> starts;
  int max_steps = 0;
  for (const auto& [name, value] : params) {
    if (name == "start") {
      constexpr std::string_view kPrefix = "endgame:";
      if (value.rfind(kPrefix, 0) != 0) {
        return make_error("checkers parameter start='" + value +
                          "': use endgame:SIGNATURES, e.g. endgame:2K1K or endgame:pieces<=3");
      }
      auto signatures = parse_signatures(std::string_view(value).substr(kPrefix.size()));
      if (!signatures) return make_error("checkers parameter start: " + signatures.error());
      starts = std::make_shared<const SignaturePositions>(std::move(signatures).value());
      continue;
    }
    if (name == "max_steps") {
      if (value.empty() || value.size() > 7 ||
          value.find_first_not_of("0123456789") != std::string::npos || std::stoi(value) < 1) {
        return make_error("checkers parameter max_steps='" + value + "': use 1 to 9999999");
      }
      max_steps = std::stoi(value);
      continue;
    }
    bool* target = name == "forty_move"   ? &rules.forty_move
                   : name == "repetition" ? &rules.repetition
                                          : nullptr;
    if (!target) {
      return make_error("unknown checkers parameter '" + name +
                        "' (known: forty_move, repetition, start, max_steps)");
    }
    auto on = parse_switch(name, value);
    if (!on) return make_error(on.error());
    *target = *on;
    draw_rules_given = draw_rules_given || *on;
  }
  Checkers game(rules);
  if (starts) {
    if (draw_rules_given) {
      return make_error(
          "checkers parameter start=endgame: plays by the board rules alone, as the endgame "
          "database does: leave forty_move and repetition off");
    }
    game.rules_ = Rules{false, false};
    for (const Signature& s : starts->signatures()) {
      if (s.pieces() > 6 || s.black_men + s.black_kings == 0 || s.white_men + s.white_kings == 0) {
        return make_error("checkers parameter start: " + to_string(s) +
                          " needs pieces on both sides and 6 at most");
      }
    }
    game.starts_ = std::move(starts);
    game.max_steps_ = 100;
  }
  if (max_steps > 0) game.max_steps_ = max_steps;
  return game;
}

const std::vector<Signature>& Checkers::endgame_start() const {
  static const std::vector<Signature> kNone;
  return starts_ ? starts_->signatures() : kNone;
}

State Checkers::sample_initial_state(Rng& rng) const {
  if (!starts_) return initial_state();
  // Terminal positions (the side to move has no move) are drawn again: an
  // episode from one would teach nothing. Every signature with pieces on both
  // sides has far more positions with a move than without.
  for (;;) {
    State s;
    s.board = starts_->board(rng.next() % starts_->size());
    s.outcome = outcome_of(s);
    if (!is_terminal(s)) return s;
  }
}

void Checkers::legal_moves(const State& s, Moves& out) const {
  out.clear();
  if (is_terminal(s)) return;
  MoveBuffer moves;
  generate_moves(s.board, moves);
  for (int i = 0; i < moves.size; ++i) out.push_back(encode(path_of(moves.moves[i])));
}

NativeMove Checkers::native_move(const State& s, Move move) const {
  assert(move >= 0 && move < kNumMoveCodes);
  (void)s;
  const Path path = decode(move);
  NativeMove native{0, path.directions, static_cast<std::uint8_t>(path.from), 0,
                    static_cast<std::uint8_t>(path.jumps)};
  int square = path.from;
  if (path.jumps == 0) {
    square = kGeometry.neighbour[square][direction_at(path.directions, 0)];
  }
  for (int j = 0; j < path.jumps; ++j) {
    const int d = direction_at(path.directions, j);
    native.captured |= bit(kGeometry.neighbour[square][d]);
    square = kGeometry.jump_land[square][d];
  }
  assert(square >= 0);
  native.to = static_cast<std::uint8_t>(square);
  return native;
}

double Checkers::apply(State& s, Move move, Rng&) const {
  return play(s, native_move(s, move));
}

double Checkers::play(State& s, const NativeMove& move) const {
  const bool reversible = move.jumps == 0 && (s.board.kings & bit(move.from));
  s.board = make_move(s.board, move);
  if (reversible) {
    if (rules_.forty_move && s.reversible < 255) ++s.reversible;
    if (rules_.repetition)
      s.history += static_cast<char>(move.from * kNumDirections + move.directions);
  } else {
    s.reversible = 0;
    s.history.clear();
  }
  s.outcome = outcome_of(s);
  return s.outcome == kLost ? 1.0 : 0.0;
}

Outcome Checkers::outcome_of(const State& s) const {
  if (!has_moves(s.board)) return kLost;
  if (rules_.repetition && !s.history.empty() && occurrences(s) >= 3) return kDrawn;
  if (rules_.forty_move && s.reversible >= kFortyMovePlies) return kDrawn;
  return kOngoing;
}

std::string_view Checkers::end_reason(const State& s) const {
  if (s.outcome != kDrawn) return {};
  // The order of outcome_of: a third occurrence is named even on the 80th ply.
  return rules_.repetition && !s.history.empty() && occurrences(s) >= 3 ? "repetition"
                                                                        : "forty_move";
}

double Checkers::result(const State& s, int player) const {
  if (s.outcome != kLost) return 0.0;
  return player == s.board.side ? -1.0 : 1.0;
}

std::string Checkers::move_to_text(const State& s, Move move) const {
  return move_text_in(s.board, native_move(s, move));
}

Result<Move> Checkers::parse_move(const State& s, std::string_view text) const {
  if (is_terminal(s)) {
    return make_error("move '" + std::string(text) + "' in " + to_text(s) + ": the game is over");
  }
  auto move = parse_move_text(s.board, text);
  if (!move) return make_error(move.error());
  return encode(path_of(*move));
}

std::string Checkers::to_text(const State& s) const {
  std::string text = board_to_fen(s.board);
  if (s.reversible == 0 && s.history.empty()) return text;
  text += ';' + std::to_string(s.reversible);
  for (char byte : s.history) {
    const int code = static_cast<unsigned char>(byte);
    const int from = code / kNumDirections;
    text += ' ' + std::to_string(from + 1) + '-' +
            std::to_string(kGeometry.neighbour[from][code % kNumDirections] + 1);
  }
  return text;
}

Result<State> Checkers::parse_state(std::string_view text) const {
  const std::size_t semicolon = text.find(';');
  auto board = parse_fen(text.substr(0, semicolon));
  if (!board) return make_error(board.error());
  State s;
  s.board = *board;
  if (semicolon != std::string_view::npos) {
    const auto fail = [&](const std::string& why) {
      return make_error("bad checkers position '" + std::string(text) + "': " + why);
    };
    // ";COUNT MOVE ...": the reversible plies since the last capture or man move.
    std::vector<std::string> words;
    std::string word;
    for (char c : text.substr(semicolon + 1)) {
      if (std::isspace(static_cast<unsigned char>(c))) {
        if (!word.empty()) words.push_back(std::move(word));
        word.clear();
      } else {
        word += c;
      }
    }
    if (!word.empty()) words.push_back(word);
    if (words.empty() || words[0].size() > 3 ||
        words[0].find_first_not_of("0123456789") != std::string::npos) {
      return fail("after ';' comes the number of plies since the last capture or man move");
    }
    const int count = std::stoi(words[0]);
    if (count > kFortyMovePlies) return fail("the count " + words[0] + " is over 80 plies");
    if (rules_.forty_move) s.reversible = static_cast<std::uint8_t>(count);
    std::string history;
    for (std::size_t w = 1; w < words.size(); ++w) {
      const std::size_t dash = words[w].find('-');
      const std::string_view move = words[w];
      int from = 0, to = 0;
      if (dash == std::string::npos || dash == 0 || dash + 1 == move.size() ||
          move.find_first_not_of("0123456789-") != std::string_view::npos ||
          move.find('-', dash + 1) != std::string_view::npos || move.size() > 5 ||
          (from = std::stoi(words[w].substr(0, dash))) < 1 || from > kNumSquares ||
          (to = std::stoi(words[w].substr(dash + 1))) < 1 || to > kNumSquares) {
        return fail("history move '" + words[w] + "' is not a king move like 1-5");
      }
      int direction = -1;
      for (int d = 0; d < kNumDirections; ++d)
        if (kGeometry.neighbour[from - 1][d] == to - 1) direction = d;
      if (direction < 0)
        return fail("history move '" + words[w] + "' is not a one-square diagonal move");
      history += static_cast<char>((from - 1) * kNumDirections + direction);
    }
    if (rules_.forty_move && static_cast<int>(history.size()) > count) {
      return fail("more history moves than the count of reversible plies");
    }
    Board b = s.board;
    for (std::size_t back = 1; back <= history.size(); ++back) {
      if (!undo_king_move(b, static_cast<unsigned char>(history[history.size() - back]))) {
        return fail("history move '" + words[words.size() - back] +
                    "' does not fit the position (each is a king move, oldest first)");
      }
    }
    if (rules_.repetition) s.history = std::move(history);
  }
  s.outcome = outcome_of(s);
  return s;
}

std::string Checkers::render(const State& s) const {
  std::string out = "   a  b  c  d  e  f  g  h\n";
  for (int row = 0; row < 8; ++row) {
    const std::string rank = std::to_string(8 - row);
    std::string board = rank + " ", numbers = "      ";
    for (int column = 0; column < 8; ++column) {
      const int i = index_at(row, column);
      if (i < 0) {
        board += "   ";
        numbers += "   ";
        continue;
      }
      const Mask b = bit(i);
      char piece = s.board.black & b ? 'b' : s.board.white & b ? 'w' : '.';
      if (s.board.kings & b) piece = static_cast<char>(std::toupper(piece));
      board += ' ';
      board += piece;
      board += ' ';
      numbers += ' ';
      numbers += std::to_string(i + 1);
      if (i + 1 < 10) numbers += ' ';
    }
    std::string line = board + " " + rank + numbers;
    line.erase(line.find_last_not_of(' ') + 1);
    out += line + "\n";
  }
  out += "   a  b  c  d  e  f  g  h      (b w men, B W kings; Black moves down the numbers)\n";
  if (s.outcome == kLost) {
    out += std::string(s.board.side == kBlack ? "Black" : "White") + " has no move and loses.\n";
  } else if (s.outcome == kDrawn) {
    out += "Drawn (" +
           std::string(s.reversible >= kFortyMovePlies ? "40-move rule" : "threefold repetition") +
           ").\n";
  } else {
    out += std::string(s.board.side == kBlack ? "Black" : "White") + " to move";
    if (s.reversible > 0)
      out += " (" + std::to_string(s.reversible) + " of 80 plies without a capture or man move)";
    out += ".\n";
  }
  return out;
}

std::uint64_t Checkers::hash(const State& s) const {
  std::uint64_t h = board_hash(s.board) ^ kZobrist[kCountKeys + s.reversible];
  std::uint64_t history = 0;
  for (char byte : s.history) {
    history =
        (history ^ kZobrist[kHistoryKeys + static_cast<unsigned char>(byte)]) * 0x100000001B3ULL;
  }
  return h ^ history;
}

std::string Checkers::key(const State& s) const {
  std::string bytes;
  bytes.reserve(13 + s.history.size());
  append_bytes(bytes, s.board.black);
  append_bytes(bytes, s.board.white);
  append_bytes(bytes, s.board.kings);
  bytes += static_cast<char>((s.board.side << 7) | (s.reversible & 0x7F));
  bytes += s.history;
  return bytes;
}

Canonical Checkers::canonical(const State& s) const {
  if (s.board.side == kBlack) return {key(s), hash(s), 0};
  State image = s;
  image.board = flip(s.board);
  for (char& byte : image.history) {
    const int code = static_cast<unsigned char>(byte);
    const int from = kNumSquares - 1 - code / kNumDirections;
    byte = static_cast<char>(from * kNumDirections + opposite(code % kNumDirections));
  }
  return {key(image), hash(image), 1};
}

double Checkers::evaluate(const State& s) const {
  double score[2] = {0.0, 0.0};
  for (int side : {kBlack, kWhite}) {
    const Mask pieces = side == kBlack ? s.board.black : s.board.white;
    score[side] += 1.5 * std::popcount(pieces & s.board.kings);
    for (Mask m = men(s.board, side); m; m &= m - 1) {
      const int row = row_of(std::countr_zero(m));
      score[side] += 1.0 + 0.05 * (side == kBlack ? row : 7 - row);
    }
  }
  const int me = s.board.side;
  return score[me] - score[me ^ 1];
}

}  // namespace tabula::checkers
