#include "games/gridworld/gridworld.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <set>

namespace tabula::gridworld {
namespace {

constexpr std::array<std::string_view, 8> kParamNames = {
    "rows", "cols", "ball", "start", "slip", "step_cost", "cliffs", "max_steps"};

Error param_error(const std::string& name, const std::string& value, const std::string& why) {
  return make_error("gridworld parameter " + name + "='" + value + "': " + why);
}

Result<int> parse_int(const std::string& name, const std::string& value, int low, int high) {
  int number = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (ec != std::errc() || end != value.data() + value.size() || number < low || number > high) {
    return param_error(name, value,
                       "expected an integer " + std::to_string(low) + "-" + std::to_string(high));
  }
  return number;
}

Result<double> parse_double(const std::string& name, const std::string& value, double low,
                            double high, const std::string& range) {
  double number = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(number) ||
      number < low || number > high) {
    return param_error(name, value, "expected a number " + range);
  }
  return number;
}

// The two directions at right angles to `direction`.
std::array<Move, 2> perpendicular(Move direction) {
  return direction == kUp || direction == kDown ? std::array<Move, 2>{kLeft, kRight}
                                                : std::array<Move, 2>{kUp, kDown};
}

}  // namespace

Result<GridWorld> GridWorld::create(const GameParams& params) {
  GridWorld game;
  for (const auto& [name, value] : params) {
    bool known = false;
    for (std::string_view n : kParamNames) known = known || name == n;
    if (!known) {
      return make_error("unknown gridworld parameter '" + name +
                        "' (known: rows, cols, ball, start, slip, step_cost, cliffs, max_steps)");
    }
  }
  const auto get = [&](const std::string& name) -> const std::string* {
    const auto it = params.find(name);
    return it == params.end() ? nullptr : &it->second;
  };
  if (const auto* v = get("rows")) {
    auto n = parse_int("rows", *v, 1, kMaxSide);
    if (!n) return make_error(n.error());
    game.rows_ = *n;
  }
  if (const auto* v = get("cols")) {
    auto n = parse_int("cols", *v, 1, kMaxSide);
    if (!n) return make_error(n.error());
    game.cols_ = *n;
  }
  const std::string ball_text = get("ball") ? *get("ball") : "C7";
  auto ball = game.parse_field(ball_text);
  if (!ball) return param_error("ball", ball_text, ball.error());
  game.ball_ = *ball;
  if (const auto* v = get("cliffs")) {
    std::size_t begin = 0;
    while (begin <= v->size() && !v->empty()) {
      const std::size_t comma = std::min(v->find(',', begin), v->size());
      auto cell = game.parse_field(std::string_view(*v).substr(begin, comma - begin));
      if (!cell) return param_error("cliffs", *v, cell.error());
      if (*cell == game.ball_)
        return param_error("cliffs", *v, "the ball's field cannot be a cliff");
      if (game.cliff_[*cell]) {
        return param_error("cliffs", *v, game.field_name(*cell) + " is listed twice");
      }
      game.cliff_[*cell] = true;
      begin = comma + 1;
    }
  }
  if (const auto* v = get("start"); v && *v != "random") {
    auto cell = game.parse_field(*v);
    if (!cell) return param_error("start", *v, cell.error() + ", or 'random'");
    if (game.cliff_[*cell]) return param_error("start", *v, "the start field is a cliff");
    game.start_ = *cell;
  }
  // With a random start, initial_state() is the first safe field in reading order.
  game.initial_ = game.start_;
  for (int cell = 0; game.initial_ == kRandomStart; ++cell)
    if (!game.cliff_[cell]) game.initial_ = cell;
  if (const auto* v = get("slip")) {
    auto p = parse_double("slip", *v, 0.0, 1.0, "from 0 to 1");
    if (!p) return make_error(p.error());
    game.slip_ = *p;
  }
  if (const auto* v = get("step_cost")) {
    auto c = parse_double("step_cost", *v, 0.0, 100.0, "from 0 to 100");
    if (!c) return make_error(c.error());
    game.step_cost_ = *c;
  }
  if (const auto* v = get("max_steps")) {
    auto n = parse_int("max_steps", *v, 1, 1'000'000);
    if (!n) return make_error(n.error());
    game.max_steps_ = *n;
  }
  return game;
}

std::string GridWorld::field_name(int cell) const {
  return std::string(1, static_cast<char>('A' + cell / cols_)) + std::to_string(cell % cols_ + 1);
}

Result<int> GridWorld::parse_field(std::string_view text) const {
  const std::string last_row(1, static_cast<char>('A' + rows_ - 1));
  const auto fail = [&] {
    return make_error("bad field '" + std::string(text) + "': fields are A1-" + last_row +
                      std::to_string(cols_) + " (row letter A-" + last_row + ", column 1-" +
                      std::to_string(cols_) + ") on this " + std::to_string(rows_) + "x" +
                      std::to_string(cols_) + " field");
  };
  if (text.size() < 2 || text.size() > 3) return fail();
  const int row = std::toupper(static_cast<unsigned char>(text[0])) - 'A';
  int col = 0;
  const auto [end, ec] = std::from_chars(text.data() + 1, text.data() + text.size(), col);
  if (ec != std::errc() || end != text.data() + text.size() || text[1] == '0' || row < 0 ||
      row >= rows_ || col < 1 || col > cols_) {
    return fail();
  }
  return row * cols_ + col - 1;
}

int GridWorld::neighbour(int cell, Move action) const {
  const int row = cell / cols_, col = cell % cols_;
  switch (action) {
    case kUp:
      return row > 0 ? cell - cols_ : cell;
    case kDown:
      return row + 1 < rows_ ? cell + cols_ : cell;
    case kLeft:
      return col > 0 ? cell - 1 : cell;
    case kRight:
      return col + 1 < cols_ ? cell + 1 : cell;
    default:
      return cell;
  }
}

State GridWorld::sample_initial_state(Rng& rng) const {
  if (start_ != kRandomStart) return initial_state();
  const int safe = num_cells() - static_cast<int>(std::count(cliff_.begin(), cliff_.end(), true));
  int pick = static_cast<int>(rng.below(static_cast<std::uint32_t>(safe)));
  for (int cell = 0;; ++cell) {
    if (!cliff_[cell] && pick-- == 0) return {static_cast<std::int16_t>(cell), false};
  }
}

Transition<State> GridWorld::step(const State& s, Move direction, double probability) const {
  Transition<State> t{probability, s, -step_cost_, false};
  if (direction == kKick) {
    if (s.cell == ball_) t.reward += kGoalReward;
    t.terminal = s.cell == ball_;
  } else {
    t.next.cell = static_cast<std::int16_t>(neighbour(s.cell, direction));
    if (cliff_[t.next.cell]) t.reward += kCliffReward;
    t.terminal = cliff_[t.next.cell];
  }
  t.next.done = t.terminal;
  return t;
}

double GridWorld::apply(State& s, Move move, Rng& rng) const {
  assert(!s.done && move >= 0 && move < kNumActions);
  Move direction = move;
  if (move != kKick && slip_ > 0.0) {
    const double u = rng.uniform();
    if (u < slip_) direction = perpendicular(move)[u < slip_ / 2 ? 0 : 1];
  }
  const Transition<State> t = step(s, direction, 1.0);
  s = t.next;
  return t.reward;
}

std::vector<Transition<State>> GridWorld::transitions(const State& s, Move move) const {
  if (move == kKick || slip_ == 0.0) return {step(s, move, 1.0)};
  const auto side = perpendicular(move);
  return {step(s, move, 1.0 - slip_), step(s, side[0], slip_ / 2), step(s, side[1], slip_ / 2)};
}

std::vector<State> GridWorld::states() const {
  std::vector<State> all;
  for (int cell = 0; cell < num_cells(); ++cell)
    if (!cliff_[cell]) all.push_back({static_cast<std::int16_t>(cell), false});
  return all;
}

Result<Move> GridWorld::parse_move(const State& s, std::string_view text) const {
  std::string upper;
  for (char c : text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (Move m = 0; m < kNumActions; ++m) {
    if (upper != kActionNames[m]) continue;
    if (s.done) {
      return make_error("move '" + std::string(text) + "' at " + to_text(s) +
                        ": the episode is over");
    }
    return m;
  }
  return make_error("bad move '" + std::string(text) + "' at " + to_text(s) +
                    ": a grid-world action is UP, DOWN, LEFT, RIGHT or KICK");
}

Result<State> GridWorld::parse_state(std::string_view text) const {
  const bool done = !text.empty() && text.back() == '*';
  const std::string_view field = done ? text.substr(0, text.size() - 1) : text;
  auto cell = parse_field(field);
  if (!cell) {
    return make_error("bad grid-world state '" + std::string(text) +
                      "': the robot's field, with '*' after it once the episode is over (" +
                      cell.error() + ")");
  }
  const std::string name = field_name(*cell);
  if (done && *cell != ball_ && !cliff_[*cell]) {
    return make_error("bad grid-world state '" + std::string(text) + "': an episode ends only at " +
                      "the ball (" + field_name(ball_) + ") or on a cliff, not at " + name);
  }
  if (!done && cliff_[*cell]) {
    return make_error("bad grid-world state '" + std::string(text) + "': " + name +
                      " is a cliff, so a robot there has fallen and the episode is over (" + name +
                      "*)");
  }
  return State{static_cast<std::int16_t>(*cell), done};
}

// The field as rows of symbols: R robot, o ball, # cliff, . grass; the robot on
// the ball is @, a fallen robot X.
std::string GridWorld::render(const State& s) const {
  std::string out = "   ";
  for (int col = 1; col <= cols_; ++col) out += (col < 10 ? "  " : " ") + std::to_string(col);
  out += '\n';
  for (int row = 0; row < rows_; ++row) {
    out += std::string(" ") + static_cast<char>('A' + row) + ' ';
    for (int col = 0; col < cols_; ++col) {
      const int cell = row * cols_ + col;
      char symbol = cell == ball_ ? 'o' : cliff_[cell] ? '#' : '.';
      if (cell == s.cell) symbol = cell == ball_ ? '@' : cliff_[cell] ? 'X' : 'R';
      out += std::string("  ") + symbol;
    }
    out += '\n';
  }
  out += "R robot, o ball, @ robot on the ball, # cliff";
  out += s.done
             ? (s.cell == ball_ ? "; goal! the episode is over\n" : "; fell, the episode is over\n")
             : "\n";
  return out;
}

}  // namespace tabula::gridworld
