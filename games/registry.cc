// The one list of Tabula's games. Every tool finds a game here by name.
#include "engine/registry.h"

#include "engine/dyn_game_impl.h"
#include "games/checkers/checkers.h"
#include "games/gridworld/gridworld.h"
#include "games/tictactoe/tictactoe.h"

namespace tabula {
namespace {

using Factory = Result<std::unique_ptr<DynGame>> (*)(const GameParams&);

struct Entry {
  GameInfo info;
  Factory make;
};

template <Game G>
Result<std::unique_ptr<DynGame>> make(const GameParams& params) {
  auto game = G::create(params);
  if (!game) return make_error(game.error());
  return std::unique_ptr<DynGame>(std::make_unique<DynGameOf<G>>(std::move(game).value(), params));
}

const std::vector<Entry>& entries() {
  static const std::vector<Entry> kEntries = {
      {{"tictactoe", "Tic-tac-toe on a 3x3 board; X moves first"}, &make<tictactoe::TicTacToe>},
      {{"gridworld", "Robot football: one robot learns to walk to the ball and kick"},
       &make<gridworld::GridWorld>},
      {{"checkers", "English draughts (American checkers); Black moves first"},
       &make<checkers::Checkers>},
  };
  return kEntries;
}

}  // namespace

const std::vector<GameInfo>& registered_games() {
  static const std::vector<GameInfo> kInfos = [] {
    std::vector<GameInfo> infos;
    for (const Entry& entry : entries()) infos.push_back(entry.info);
    return infos;
  }();
  return kInfos;
}

Result<std::unique_ptr<DynGame>> make_game(std::string_view name, const GameParams& params) {
  std::string known;
  for (const Entry& entry : entries()) {
    if (entry.info.name == name) return entry.make(params);
    known += (known.empty() ? "" : ", ") + entry.info.name;
  }
  return make_error("unknown game '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace tabula
