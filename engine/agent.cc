#include "engine/agent.h"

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

}  // namespace

Result<std::unique_ptr<Agent>> make_agent(const DynGame& game, std::string_view spec,
                                          const AgentOptions& options) {
  (void)options;
  if (spec == "random") return std::unique_ptr<Agent>(std::make_unique<RandomAgent>(game));
  if (spec == "minimax") {
    auto solver = game.make_solver();
    if (!solver) return make_error("minimax opponent unavailable: " + solver.error());
    return std::unique_ptr<Agent>(std::make_unique<MinimaxAgent>(std::move(solver).value()));
  }
  return make_error("unknown opponent '" + std::string(spec) + "' for " + std::string(game.name()) +
                    " (known: random, minimax)");
}

}  // namespace tabula
