#include "engine/agent.h"

#include "engine/model.h"

namespace tabula {
namespace {

class RandomAgent final : public Agent {
 public:
  explicit RandomAgent(const DynGame& game) : game_(game) {}
  std::string name() const override { return "random"; }
  Move choose_move(const DynState& state, Rng& rng) override {
    const auto moves = game_.legal_moves(state);
    return moves[rng.below(static_cast<std::uint32_t>(moves.size()))];
  }

 private:
  const DynGame& game_;
};

class MinimaxAgent final : public Agent {
 public:
  explicit MinimaxAgent(std::unique_ptr<DynSolver> solver) : solver_(std::move(solver)) {}
  std::string name() const override { return "minimax"; }
  Move choose_move(const DynState& state, Rng& rng) override {
    const auto moves = solver_->optimal_moves(state);
    return moves[rng.below(static_cast<std::uint32_t>(moves.size()))];
  }

 private:
  std::unique_ptr<DynSolver> solver_;
};

// The greedy policy of a learned model (deterministic: ties go to the lowest
// canonical move). Under a clock (set_movetime) a model that searches stops at
// each move's limit; before one is set it keeps the limits it was loaded with.
class ModelAgent final : public Agent {
 public:
  explicit ModelAgent(std::unique_ptr<LearnedModel> model) : model_(std::move(model)) {}
  std::string name() const override { return model_->name(); }
  Move choose_move(const DynState& state, Rng&) override {
    from_oracle_ = model_->oracle_knows(state);
    return movetime_ > 0 ? model_->greedy_move_within(state, movetime_)
                         : model_->greedy_move(state);
  }
  void set_movetime(double seconds) override { movetime_ = seconds; }
  bool last_move_from_oracle() const override { return from_oracle_; }

 private:
  std::unique_ptr<LearnedModel> model_;
  double movetime_ = 0;  // 0: the model's own limits
  bool from_oracle_ = false;
};

}  // namespace

std::unique_ptr<Agent> model_agent(std::unique_ptr<LearnedModel> model) {
  return std::make_unique<ModelAgent>(std::move(model));
}

Result<std::unique_ptr<Agent>> make_agent(const DynGame& game, std::string_view spec,
                                          const AgentOptions& options) {
  if (spec == "random") return std::unique_ptr<Agent>(std::make_unique<RandomAgent>(game));
  if (spec == "minimax") {
    auto solver = game.make_solver();
    if (!solver) return make_error("minimax opponent unavailable: " + solver.error());
    return std::unique_ptr<Agent>(std::make_unique<MinimaxAgent>(std::move(solver).value()));
  }
  if (spec == "alphabeta") return game.make_search_agent(options);
  // Anything else names a learned model in options.models ("model:NAME" or NAME).
  const bool prefixed = spec.substr(0, 6) == "model:";
  const std::string name(prefixed ? spec.substr(6) : spec);
  if (!options.models) {
    const std::string why = "model '" + name + "': no model database given (--db)";
    if (prefixed) return make_error(why);
    return make_error("unknown opponent '" + std::string(spec) + "' for " +
                      std::string(game.name()) +
                      " (known: random, minimax, alphabeta, or a model: " + why + ")");
  }
  auto model = load_model(*options.models, name, game, &options);
  if (model) return std::unique_ptr<Agent>(std::make_unique<ModelAgent>(std::move(model).value()));
  if (prefixed) return make_error(model.error());
  return make_error("unknown opponent '" + std::string(spec) + "' for " + std::string(game.name()) +
                    " (known: random, minimax, alphabeta, or a model: " + model.error() + ")");
}

}  // namespace tabula
