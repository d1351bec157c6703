#include "server/ai.h"

#include <algorithm>
#include <cassert>

namespace tabula::server {
namespace {

// Games small enough to solve exactly get the perfect player as their fallback
// and the solver's values for `analyze`; the others search with a time bound.
bool solvable(std::string_view game) {
  return game == "tictactoe";
}

// AiInfo::source of a move or analysis the game's oracle decided: the only
// oracles Tabula has are endgame databases (checkers, engine/oracle.h).
constexpr const char* kEndgameSource = "endgame_db";

}  // namespace

std::string default_model_name(std::string_view game) {
  return std::string(game);
}

Result<std::shared_ptr<Ai>> Ai::create(const DynGame& game, const std::string& model,
                                       const AiOptions& options) {
  std::shared_ptr<Ai> ai(new Ai(game));
  ai->agent_options_.models = options.models;
  ai->agent_options_.movetime = options.search_movetime;
  ai->agent_options_.oracle_dir = options.endgame_dir;
  ai->agent_options_.hash_mb = options.hash_mb;
  ai->agent_options_.search_threads = options.search_threads;
  ai->agent_options_.book = options.book;
  if (options.models) {
    const std::string name = model.empty() ? default_model_name(game.name()) : model;
    // A value model searches within the same move time as the fallback.
    auto loaded = load_model(*options.models, name, game, &ai->agent_options_);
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
  for (const char* spec : {solvable(game.name()) ? "minimax" : "alphabeta", "random"}) {
    auto agent = make_agent(game, spec, ai->agent_options_);
    if (agent) {
      ai->fallback_name_ = spec;
      ai->idle_agents_.push_back(std::move(agent).value());
      break;
    }
  }
  if (ai->fallback_name_.empty()) return make_error("no AI player for " + std::string(game.name()));
  return ai;
}

std::unique_ptr<Agent> Ai::borrow_agent() {
  {
    std::lock_guard lock(mutex_);
    if (!idle_agents_.empty()) {
      auto agent = std::move(idle_agents_.back());
      idle_agents_.pop_back();
      return agent;
    }
  }
  auto agent = make_agent(game_, fallback_name_, agent_options_);
  assert(agent.ok());  // the same spec worked in create()
  return std::move(agent).value();
}

void Ai::return_agent(std::unique_ptr<Agent> agent) {
  std::lock_guard lock(mutex_);
  idle_agents_.push_back(std::move(agent));
}

std::string Ai::model_name() const {
  return model_ ? model_->name() : "";
}

bool Ai::searches(const DynState& state) const {
  if (model_ && model_->knows(state)) return model_->searches();
  return fallback_name_ != "minimax";
}

AiChoice Ai::choose(const DynState& state, Rng& rng, double seconds) {
  if (model_ && model_->knows(state)) {
    const std::string source = model_->oracle_knows(state) ? kEndgameSource : model_->source();
    const Move move =
        seconds > 0 ? model_->greedy_move_within(state, seconds) : model_->greedy_move(state);
    return {move, {source, model_->name()}};
  }
  auto agent = borrow_agent();
  agent->set_movetime(seconds > 0 ? seconds : agent_options_.movetime);
  const Move move = agent->choose_move(state, rng);
  const bool from_oracle = agent->last_move_from_oracle();
  return_agent(std::move(agent));
  return {move, {from_oracle ? kEndgameSource : "search", fallback_name_}};
}

Result<protocol::Analysis> Ai::analyze(const DynState& state) {
  protocol::Analysis result;
  result.game = std::string(game_.name());
  result.position = game_.to_text(state);
  if (model_) {
    result.source = model_->oracle_knows(state) ? kEndgameSource : model_->source();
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
  std::lock_guard lock(mutex_);  // the solver's cache is not thread-safe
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
