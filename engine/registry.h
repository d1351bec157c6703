// The game registry: every tool finds games by name through these functions. The
// one list of games lives in games/registry.cc, so engine/ never names a concrete
// game.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/result.h"

namespace tabula {

struct GameInfo {
  std::string name;
  std::string description;
};

// Registered games in registration order.
const std::vector<GameInfo>& registered_games();

// The game `name` with `params` (unknown name or bad params give an error that
// lists what is allowed).
Result<std::unique_ptr<DynGame>> make_game(std::string_view name, const GameParams& params = {});

// Parses "key=value" strings (from --param) into GameParams.
Result<GameParams> parse_game_params(const std::vector<std::string>& assignments);

}  // namespace tabula
