// English draughts (American checkers) as a Tabula game.
//
// Rules and numbering: board.h and movegen.h (bitboards, 1-32 PDN squares,
// Black moves first), notation: notation.h (PDN moves and FEN), move integers:
// move_code.h (start square + direction sequence; a pure function of the path).
// Black is player 0, White player 1. A player with no legal move loses.
//
// Draw rules (ACF/WCDF), each switchable off with a GameParam:
//   forty_move  (default 1)  80 plies (40 moves each) with no capture and no man
//                            move end the game drawn;
//   repetition  (default 1)  the third occurrence of a position with the same side
//                            to move ends the game drawn.
// A move that leaves the opponent without a legal move wins even when it also
// completes a repetition or the 80th reversible ply.
//
// Endgame starts, for learning endgames (issue 13):
//   start=endgame:SIGS   every episode (sample_initial_state) starts from a
//                        position drawn uniformly from the non-terminal
//                        positions of the signatures SIGS, either side to move:
//                        `2K1K`, `1K1M1K,2K1K`, `pieces<=3` (notation in
//                        endgame_index.h). The draw rules are off by default
//                        with it (the endgame database's values are under the
//                        board rules) and may not be switched on.
//   max_steps=N          the episode step limit the learner applies (default
//                        10000; 100 with endgame starts, where a drawn
//                        position would otherwise loop for 10000 plies).
//
// What the state carries for them, and the keys: a capture or a man move can
// never be undone, so only the positions since the last one can recur and the
// 40-move count restarts with it. The state holds that count and (repetition on)
// those reversible king moves, one byte each; together with the board they fix
// the game's future, so key() is the 12 bytes of the three masks, one byte of
// side to move + count, and the history bytes (13 bytes, no allocation, except
// while kings shuffle). The position text is the FEN, followed by
// `;COUNT MOVE MOVE ...` when the count or history is not empty, e.g.
// `B:WK28:BK5;2 1-5 32-28`.
//
// Symmetry: only the colour flip with the 180-degree rotation preserves the rules.
// canonical() folds it so the side to move is always Black (transform 1 flips),
// and maps moves by square s <-> 33 - s.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/features.h"
#include "engine/game.h"
#include "engine/oracle.h"
#include "games/checkers/board.h"
#include "games/checkers/endgame_index.h"
#include "games/checkers/move_code.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers {

enum Outcome : std::uint8_t {
  kOngoing = 0,
  kDrawn = 1,
  kLost = 2
};  // kLost: the side to move lost

inline constexpr int kFortyMovePlies = 80;

struct State {
  Board board = kStartBoard;
  std::uint8_t reversible = 0;      // plies since the last capture or man move (forty_move on)
  std::uint8_t outcome = kOngoing;  // derived from the rest, kept so is_terminal is cheap
  std::string
      history;  // repetition on: those plies' king moves, oldest first, 4 * from + direction
  friend bool operator==(const State&, const State&) = default;
};

struct Rules {
  bool forty_move = true;
  bool repetition = true;
};

class Checkers {
 public:
  using State = checkers::State;
  using Moves = MoveList<kMaxMoves>;
  static constexpr std::string_view kName = "checkers";
  static constexpr int kNumPlayers = 2;

  // Parameters: forty_move=0|1, repetition=0|1, start=endgame:SIGS, max_steps=N.
  static Result<Checkers> create(const GameParams& params);
  Checkers() = default;
  explicit Checkers(Rules rules) : rules_(rules) {}
  const Rules& rules() const { return rules_; }

  int num_distinct_moves() const { return kNumMoveCodes; }
  State initial_state() const { return {}; }
  // Board positions (Schaeffer et al., "Checkers Is Solved", Science 2007:
  // 500,995,484,682,338,672,639); the draw rules' counters only add to them.
  double state_space_size() const { return 5.0e20; }
  // With endgame starts a uniformly random one, else the initial state (and
  // `rng` is not used).
  State sample_initial_state(Rng& rng) const;
  int default_max_steps() const { return max_steps_; }
  // The signatures of `start=endgame:...`, empty without it.
  const std::vector<Signature>& endgame_start() const;
  int current_player(const State& s) const { return s.board.side; }
  bool is_terminal(const State& s) const { return s.outcome != kOngoing; }
  void legal_moves(const State& s, Moves& out) const;
  double apply(State& s, Move move, Rng& rng) const;
  double result(const State& s, int player) const;
  // "forty_move" or "repetition" for a drawn game, "" otherwise (engine/game.h).
  std::string_view end_reason(const State& s) const;

  std::string move_to_text(const State& s, Move move) const;
  Result<Move> parse_move(const State& s, std::string_view text) const;
  std::string to_text(const State& s) const;
  Result<State> parse_state(std::string_view text) const;
  std::string render(const State& s) const;

  std::uint64_t hash(const State& s) const;
  std::string key(const State& s) const;
  Canonical canonical(const State& s) const;
  Move to_canonical(Move move, int transform) const { return transform ? flip_code(move) : move; }
  Move from_canonical(Move move, int transform) const { return transform ? flip_code(move) : move; }

  // Material and advancement from the view of the side to move, in men: a man
  // is 1, a king 1.5, and a man gains 0.05 per row advanced (the classic terms
  // of Samuel's 1959 evaluation, without its learned weights).
  double evaluate(const State& s) const;
  // No capture is pending (HasQuietness, engine/game.h): captures are forced,
  // so a position with one is searched on rather than evaluated.
  bool is_quiet(const State& s) const { return !has_captures(s.board); }

  // The position for a learned value function (engine/features.h): the cells
  // and tuples of features.cc, from the view of the side to move.
  NTupleLayout ntuple_layout() const;
  void encode_cells(const State& s, std::uint8_t* cells) const;
  // The same from `player`'s view, and the cells a move changes in it
  // (HasIncrementalFeatures: the search updates the tuples they touch).
  void encode_cells_as(const State& s, int player, std::uint8_t* cells) const;
  int cell_changes(const State& before, const State& after, int player, CellChange* out) const;

  // The endgame database in `dir` (the largest checkers-N.edb, endgame_db.h) as
  // the search's oracle: its values under the board rules, used as exact even
  // where this game's draw rules could end a long win sooner (the published
  // databases ignore them too). nullptr when `dir` holds none.
  Result<std::shared_ptr<const Oracle<State>>> open_oracle(const std::string& dir) const;

  // Native perft over the board rules (draw rules do not cut the tree, as in the
  // published tables); 0 for depth > 0 from a finished game.
  std::uint64_t perft(const State& s, int depth, bool bulk) const {
    if (depth > 0 && is_terminal(s)) return 0;
    return checkers::perft(s.board, depth, bulk);
  }

  // The native move a legal code names in `s`.
  NativeMove native_move(const State& s, Move move) const;
  // Plays a legal native move (the one place a move is applied).
  double play(State& s, const NativeMove& move) const;

 private:
  Outcome outcome_of(const State& s) const;

  Rules rules_;
  std::shared_ptr<const SignaturePositions> starts_;  // start=endgame:...
  int max_steps_ = 10000;
};

static_assert(Game<Checkers> && HasEndReason<Checkers>);
static_assert(HasOracle<Checkers>);
static_assert(HasRandomStart<Checkers>);
static_assert(HasFeatures<Checkers>);
static_assert(HasIncrementalFeatures<Checkers>);
static_assert(HasQuietness<Checkers>);

}  // namespace tabula::checkers
