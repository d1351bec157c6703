#include "games/gridworld/trace.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>

#include "engine/qlearner.h"
#include "engine/value_iteration.h"
#include "games/gridworld/gridworld.h"

namespace tabula::gridworld {
namespace {

// What one episode did, filled in by Recording as the learner plays.
struct StepLog {
  std::vector<int> cells;
  std::vector<int> actions;
  std::vector<double> q;
  bool pending = false;  // the last step's Q is still to be read
  State pending_state;
  Move pending_action = kNoMove;
  std::function<double(const State&, Move)> read_q;

  // Reads the Q of the previous step; the learner has updated it by the time it
  // applies the next move or returns from the episode.
  void flush() {
    if (!pending) return;
    q.push_back(read_q(pending_state, pending_action));
    pending = false;
  }
};

// The grid world with every apply() logged; the rules are GridWorld's own.
class Recording {
 public:
  using State = GridWorld::State;
  using Moves = GridWorld::Moves;
  static constexpr std::string_view kName = GridWorld::kName;
  static constexpr int kNumPlayers = GridWorld::kNumPlayers;

  Recording(const GridWorld& game, StepLog& log) : game_(game), log_(&log) {}

  double apply(State& s, Move move, Rng& rng) const {
    log_->flush();
    if (log_->cells.empty()) log_->cells.push_back(s.cell);
    log_->pending = true;
    log_->pending_state = s;
    log_->pending_action = move;
    log_->actions.push_back(move);
    const double reward = game_.apply(s, move, rng);
    log_->cells.push_back(s.cell);
    return reward;
  }

  int num_distinct_moves() const { return game_.num_distinct_moves(); }
  double state_space_size() const { return game_.state_space_size(); }
  State initial_state() const { return game_.initial_state(); }
  State sample_initial_state(Rng& rng) const { return game_.sample_initial_state(rng); }
  int current_player(const State& s) const { return game_.current_player(s); }
  bool is_terminal(const State& s) const { return game_.is_terminal(s); }
  void legal_moves(const State& s, Moves& out) const { game_.legal_moves(s, out); }
  double result(const State& s, int player) const { return game_.result(s, player); }
  std::string move_to_text(const State& s, Move m) const { return game_.move_to_text(s, m); }
  Result<Move> parse_move(const State& s, std::string_view t) const {
    return game_.parse_move(s, t);
  }
  std::string to_text(const State& s) const { return game_.to_text(s); }
  Result<State> parse_state(std::string_view text) const { return game_.parse_state(text); }
  std::string render(const State& s) const { return game_.render(s); }
  std::uint64_t hash(const State& s) const { return game_.hash(s); }
  std::string key(const State& s) const { return game_.key(s); }
  Canonical canonical(const State& s) const { return game_.canonical(s); }
  Move to_canonical(Move m, int t) const { return game_.to_canonical(m, t); }
  Move from_canonical(Move m, int t) const { return game_.from_canonical(m, t); }

 private:
  const GridWorld& game_;
  StepLog* log_;
};
static_assert(Game<Recording> && HasRandomStart<Recording>);

// %XX escapes and '+' of a URL query component.
Result<std::string> url_decode(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '+') {
      out += ' ';
    } else if (text[i] != '%') {
      out += text[i];
    } else {
      int byte = 0;
      if (i + 2 >= text.size()) {
        return make_error("bad escape in query '" + std::string(text) + "'");
      }
      const auto [end, ec] = std::from_chars(text.data() + i + 1, text.data() + i + 3, byte, 16);
      if (ec != std::errc() || end != text.data() + i + 3) {
        return make_error("bad escape in query '" + std::string(text) + "'");
      }
      out += static_cast<char>(byte);
      i += 2;
    }
  }
  return out;
}

template <class T>
Result<T> parse_number(const std::string& name, const std::string& value, T low, T high) {
  T number{};
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (ec != std::errc() || end != value.data() + value.size() || !(number >= low) ||
      !(number <= high)) {
    return make_error("trace parameter " + name + "='" + value + "': expected a number from " +
                      std::to_string(low) + " to " + std::to_string(high));
  }
  return number;
}

nlohmann::json q_rows(const GridWorld& game, const std::function<double(const State&, Move)>& q) {
  nlohmann::json rows = nlohmann::json::array();
  for (int cell = 0; cell < game.num_cells(); ++cell) {
    if (game.is_cliff(cell)) {
      rows.push_back(nullptr);
      continue;
    }
    nlohmann::json row = nlohmann::json::array();
    for (Move m = 0; m < kNumActions; ++m)
      row.push_back(q({static_cast<std::int16_t>(cell), false}, m));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

Result<TraceOptions> parse_trace_query(std::string_view query) {
  if (!query.empty() && query.front() == '?') query.remove_prefix(1);
  TraceOptions options;
  while (!query.empty()) {
    const std::size_t amp = std::min(query.find('&'), query.size());
    const std::string_view pair = query.substr(0, amp);
    query.remove_prefix(std::min(amp + 1, query.size()));
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      return make_error("bad trace parameter '" + std::string(pair) + "': expected NAME=VALUE");
    }
    auto name = url_decode(pair.substr(0, eq));
    auto value = url_decode(pair.substr(eq + 1));
    if (!name) return make_error(name.error());
    if (!value) return make_error(value.error());
    const auto number = [&](double& field, double low, double high) -> std::optional<Error> {
      auto parsed = parse_number<double>(*name, *value, low, high);
      if (!parsed) return make_error(parsed.error());
      field = *parsed;
      return std::nullopt;
    };
    std::optional<Error> error;
    if (*name == "episodes") {
      auto n = parse_number<int>(*name, *value, 1, kMaxTraceEpisodes);
      if (!n) return make_error(n.error());
      options.episodes = *n;
    } else if (*name == "seed") {
      auto n = parse_number<std::uint64_t>(*name, *value, 0, UINT64_MAX);
      if (!n) return make_error(n.error());
      options.seed = *n;
    } else if (*name == "alpha") {
      error = number(options.alpha, 0.0, 1.0);
    } else if (*name == "omega") {
      error = number(options.omega, 0.0, 1.0);
    } else if (*name == "gamma") {
      error = number(options.gamma, 0.0, 0.999);
    } else if (*name == "epsilon") {
      error = number(options.epsilon, 0.0, 1.0);
    } else if (*name == "epsilon_min") {
      error = number(options.epsilon_min, 0.0, 1.0);
    } else if (options.game.contains(*name)) {
      return make_error("trace parameter '" + *name + "' given twice");
    } else {
      options.game[*name] = *value;  // the game checks its own parameters
    }
    if (error) return *error;
  }
  return options;
}

Result<nlohmann::json> record_trace(const TraceOptions& options) {
  auto made = GridWorld::create(options.game);
  if (!made) return make_error(made.error());
  const GridWorld& game = *made;
  if (options.epsilon_min > options.epsilon) {
    return make_error("trace parameter epsilon_min must not exceed epsilon");
  }
  LearnerParams params;
  params.alpha = options.alpha;
  params.omega = options.omega;
  params.gamma = options.gamma;
  params.epsilon = options.epsilon;
  params.epsilon_min = options.epsilon_min;
  params.schedule = EpsilonSchedule::kLinear;
  params.max_steps = game.default_max_steps();

  StepLog log;
  const Recording recording(game, log);
  QTable table;
  QLearner<Recording> learner(recording, table, params);
  log.read_q = [&](const State& s, Move m) { return learner.q(s, m); };

  nlohmann::json episodes = nlohmann::json::array();
  Rng rng(options.seed);
  std::int64_t total_steps = 0;
  for (int e = 0; e < options.episodes; ++e) {
    log.cells.clear();
    log.actions.clear();
    log.q.clear();
    const double epsilon = epsilon_at(params, e, options.episodes);
    const EpisodeStats stats = learner.run_episode(rng, epsilon);
    log.flush();
    total_steps += static_cast<std::int64_t>(log.actions.size());
    if (total_steps > options.max_steps) {
      return make_error("trace too long: over " + std::to_string(options.max_steps) +
                        " steps by episode " + std::to_string(e + 1) +
                        "; ask for fewer episodes or a lower max_steps");
    }
    episodes.push_back({{"epsilon", epsilon},
                        {"return", stats.outcome},
                        {"cells", log.cells},
                        {"actions", log.actions},
                        {"q", log.q}});
  }

  auto exact = value_iteration(game, {.gamma = options.gamma});
  if (!exact) return make_error("value iteration: " + exact.error());
  nlohmann::json fields = nlohmann::json::array(), cliffs = nlohmann::json::array();
  for (int cell = 0; cell < game.num_cells(); ++cell) {
    fields.push_back(game.field_name(cell));
    if (game.is_cliff(cell)) cliffs.push_back(game.field_name(cell));
  }
  nlohmann::json actions = nlohmann::json::array();
  for (std::string_view name : kActionNames) actions.push_back(name);
  return nlohmann::json{
      {"game",
       {{"rows", game.rows()},
        {"cols", game.cols()},
        {"ball", game.field_name(game.ball())},
        {"start",
         game.start() == GridWorld::kRandomStart ? "random" : game.field_name(game.start())},
        {"slip", game.slip()},
        {"step_cost", game.step_cost()},
        {"max_steps", game.default_max_steps()},
        {"cliffs", cliffs},
        {"fields", fields},
        {"actions", actions}}},
      {"learner",
       {{"alpha", options.alpha},
        {"omega", options.omega},
        {"gamma", options.gamma},
        {"epsilon", options.epsilon},
        {"epsilon_min", options.epsilon_min},
        {"episodes", options.episodes},
        {"seed", options.seed}}},
      {"episodes", std::move(episodes)},
      {"q_final", q_rows(game, [&](const State& s, Move m) { return learner.q(s, m); })},
      {"q_star", q_rows(game, [&](const State& s, Move m) { return exact->q(game, s, m); })}};
}

std::string trace_key(const TraceOptions& options) {
  // %.17g: every double apart from another prints apart.
  char numbers[256];
  std::snprintf(numbers, sizeof numbers,
                "episodes=%d&seed=%llu&alpha=%.17g&omega=%.17g&gamma=%.17g"
                "&epsilon=%.17g&epsilon_min=%.17g&max_steps=%lld",
                options.episodes, static_cast<unsigned long long>(options.seed), options.alpha,
                options.omega, options.gamma, options.epsilon, options.epsilon_min,
                static_cast<long long>(options.max_steps));
  // Names and values escaped, so that no two parameter sets give one key.
  const auto escaped = [](const std::string& text) {
    std::string out;
    for (const char c : text) {
      if (c == '%' || c == '&' || c == '=') {
        char hex[4];
        std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
        out += hex;
      } else {
        out += c;
      }
    }
    return out;
  };
  std::string key = numbers;
  for (const auto& [name, value] : options.game) {  // a std::map: in name order
    key += '&';
    key += escaped(name);
    key += '=';
    key += escaped(value);
  }
  return key;
}

Result<std::string> trace_json(std::string_view query) {
  auto options = parse_trace_query(query);
  if (!options) return make_error(options.error());
  auto trace = record_trace(*options);
  if (!trace) return make_error(trace.error());
  return trace->dump();
}

}  // namespace tabula::gridworld
