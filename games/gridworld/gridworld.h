// Robot football: the textbook first example of Q-learning (issue 6).
//
// A robot stands on a field of `rows` x `cols` squares (default 6 x 8) named like a
// spreadsheet: rows A, B, C, ... from the top, columns 1, 2, 3, ... from the left,
// so A1 is the top-left field. It does not know the rules; each step it moves
// UP, DOWN, LEFT or RIGHT (moves 0-3; into the edge it stays where it is) or KICKs
// (move 4). A KICK on the ball's field (default C7) pays 10 and ends the episode;
// a KICK anywhere else does nothing. Nothing else pays, unless these options say so:
//   slip=P       a move goes, with probability P, to one of the two perpendicular
//                directions instead (P/2 each); KICK never slips. apply() draws
//                from the rng only when P > 0.
//   cliffs=D3,D4 fields that end the episode with reward -10 when stepped on.
//   step_cost=C  every action, the kick included, also pays -C.
//   start=A1     the start field, or `random` (the default): each episode starts on
//                a uniformly random field that is not a cliff (sample_initial_state).
//   max_steps=N  the episode step limit the learner applies (default 1000; the
//                game itself never truncates an episode).
// All options are GameParams (`--param slip=0.2 --param ball=C7`), stored with a
// model, and create() rejects unknown names and bad values with a clear error.
//
// A state's text is the robot's field ("B7"); a terminal state, reached by the
// kick on the ball or a fall on a cliff, is the field with a trailing '*' ("C7*").
// There are no symmetries (a ball off the centre breaks them): canonical = key.
// transitions() is the exact model for value iteration (engine/value_iteration.h);
// the Q-learner never sees it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/game.h"
#include "engine/value_iteration.h"

namespace tabula::gridworld {

enum Action : Move { kUp = 0, kDown = 1, kLeft = 2, kRight = 3, kKick = 4 };
inline constexpr int kNumActions = 5;
inline constexpr std::array<std::string_view, kNumActions> kActionNames = {"UP", "DOWN", "LEFT",
                                                                           "RIGHT", "KICK"};
inline constexpr int kMaxSide = 26;  // one letter per row
inline constexpr int kMaxCells = kMaxSide * kMaxSide;

struct State {
  std::int16_t cell = 0;  // row * cols + col, both from 0
  bool done = false;      // the episode has ended (kicked the ball or fell)
  friend bool operator==(const State&, const State&) = default;
};

namespace detail {
inline constexpr auto kZobrist = zobrist_keys<2 * kMaxCells>(0x9D2C5680A1B2C3D4ULL);
}  // namespace detail

class GridWorld {
 public:
  using State = gridworld::State;
  using Moves = MoveList<kNumActions>;
  static constexpr std::string_view kName = "gridworld";
  static constexpr int kNumPlayers = 1;
  static constexpr double kGoalReward = 10.0;
  static constexpr double kCliffReward = -10.0;
  static constexpr int kRandomStart = -1;

  static Result<GridWorld> create(const GameParams& params);

  // --- layout ---
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  int num_cells() const { return rows_ * cols_; }
  int ball() const { return ball_; }
  int start() const { return start_; }  // kRandomStart or a cell
  double slip() const { return slip_; }
  double step_cost() const { return step_cost_; }
  bool is_cliff(int cell) const { return cliff_[cell]; }
  int default_max_steps() const { return max_steps_; }
  std::string field_name(int cell) const;
  Result<int> parse_field(std::string_view text) const;
  // The cell one step from `cell` in direction `action` (itself at the edge).
  int neighbour(int cell, Move action) const;

  // --- the Game concept (engine/game.h) ---
  int num_distinct_moves() const { return kNumActions; }
  double state_space_size() const { return 2.0 * num_cells(); }  // a cell, done or not
  State initial_state() const { return {static_cast<std::int16_t>(initial_), false}; }
  State sample_initial_state(Rng& rng) const;
  int current_player(const State&) const { return 0; }
  bool is_terminal(const State& s) const { return s.done; }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    if (s.done) return;
    for (Move m = 0; m < kNumActions; ++m) out.push_back(m);
  }
  double apply(State& s, Move move, Rng& rng) const;
  // The terminal reward that ended the episode: 10 at the ball, -10 on a cliff.
  double result(const State& s, int) const {
    return !s.done ? 0.0 : s.cell == ball_ ? kGoalReward : kCliffReward;
  }
  std::string move_to_text(const State&, Move move) const {
    return std::string(kActionNames[move]);
  }
  Result<Move> parse_move(const State& s, std::string_view text) const;
  std::string to_text(const State& s) const { return field_name(s.cell) + (s.done ? "*" : ""); }
  Result<State> parse_state(std::string_view text) const;
  std::string render(const State& s) const;
  std::uint64_t hash(const State& s) const { return detail::kZobrist[code(s)]; }
  std::string key(const State& s) const {
    const int c = code(s);
    return std::string{static_cast<char>(c & 0xFF), static_cast<char>(c >> 8)};
  }
  Canonical canonical(const State& s) const { return {key(s), hash(s), 0}; }
  Move to_canonical(Move move, int) const { return move; }
  Move from_canonical(Move move, int) const { return move; }

  // --- the model, for value iteration only (FiniteModel) ---
  // Every non-terminal state: the robot on each field that is not a cliff.
  std::vector<State> states() const;
  // The outcomes of `move` in the non-terminal state `s`, one per direction the
  // robot may actually go (probabilities sum to 1).
  std::vector<Transition<State>> transitions(const State& s, Move move) const;

 private:
  static int code(const State& s) { return s.cell * 2 + (s.done ? 1 : 0); }
  // Where the robot lands going `direction` from s, with the reward, as apply() does.
  Transition<State> step(const State& s, Move direction, double probability) const;

  int rows_ = 6, cols_ = 8;
  int ball_ = 2 * 8 + 6;  // C7
  int start_ = kRandomStart;
  int initial_ = 0;  // initial_state()'s field
  double slip_ = 0.0;
  double step_cost_ = 0.0;
  int max_steps_ = 1000;
  std::array<bool, kMaxCells> cliff_{};
};

static_assert(Game<GridWorld>);
static_assert(HasRandomStart<GridWorld>);
static_assert(FiniteModel<GridWorld>);

}  // namespace tabula::gridworld
