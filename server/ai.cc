#include "server/ai.h"

#include <algorithm>

namespace tabula::server {
namespace {

// Games small enough to solve exactly get the perfect player as their fallback
// and the solver's values for `analyze`; the others search with a time bound.
bool solvable(std::string_view game) {
  return game == "tictactoe";
}

}  // namespace

std::string default_model_name(std::string_view game) {
  return std::string(game);
}

Result<std::shared_ptr<Ai>> Ai::create(const DynGame& game, const std::string& model,
                                       const AiOptions& options) {
  std::shared_ptr<Ai> ai(new Ai(game));
  if (!options.db_path.empty()) {
    const std::string name = model.empty() ? default_model_name(game.name()) : model;
    auto loaded = load_model(options.db_path, name, game);
    if (loaded) {
      ai->model_ = std::move(loaded).value();
    } else if (!model.empty()) {
      return make_error(loaded.error());
    }
  } else if (!model.empty()) {
    return make_error("model '" + model + "': the server has no model database");
  }
  if (solvable(game.name())) {
    auto solver = game.make_solver();
    if (solver) ai->solver_ = std::move(solver).value();
  }
  AgentOptions agent_options;
  agent_options.db_path = options.db_path;
  agent_options.movetime = options.search_movetime;
  for (const char* spec : {solvable(game.name()) ? "minimax" : "alphabeta", "random"}) {
    auto agent = make_agent(game, spec, agent_options);
    if (agent) {
      ai->fallback_ = std::move(agent).value();
      ai->fallback_name_ = spec;
      break;
    }
  }
  if (!ai->fallback_) return make_error("no AI player for " + std::string(game.name()));
  return ai;
}

std::string Ai::model_name() const {
  return model_ ? model_->name() : "";
}

AiChoice Ai::choose(const DynState& state, Rng& rng) {
  std::lock_guard lock(mutex_);
  if (model_ && model_->knows(state)) {
    return {model_->greedy_move(state), {"q_table", model_->name()}};
  }
  return {fallback_->choose_move(state, rng), {"search", fallback_name_}};
}

Result<protocol::Analysis> Ai::analyze(const DynState& state) {
  std::lock_guard lock(mutex_);
  protocol::Analysis result;
  result.game = std::string(game_.name());
  result.position = game_.to_text(state);
  if (model_) {
    result.source = "q_table";
    result.model = model_->name();
    const auto values = model_->move_values(state);
    for (const MoveValue& value : values) {
      result.moves.push_back({game_.move_to_text(state, value.move), value.q, value.visits});
    }
    result.best = game_.move_to_text(state, model_->greedy_move(state));
    return result;
  }
  if (!solver_) {
    return make_error("no learned model for " + std::string(game_.name()) +
                      " and the game is too large to solve exactly");
  }
  result.source = "solver";
  Rng unused(0);
  double best = -2.0;
  for (Move move : game_.legal_moves(state)) {
    auto next = state.clone();
    const double reward = game_.apply(*next, move, unused);
    // Negamax: the mover's value is its reward, minus the opponent's value of
    // what is left when the opponent moves next.
    double value = reward;
    if (!game_.is_terminal(*next)) {
      const double rest = solver_->value(*next);
      value += game_.current_player(*next) == game_.current_player(state) ? rest : -rest;
    }
    const std::string text = game_.move_to_text(state, move);
    result.moves.push_back({text, value, 0});
    if (value > best) {
      best = value;
      result.best = text;
    }
  }
  return result;
}

}  // namespace tabula::server
