#include "engine/registry.h"

namespace tabula {

Result<GameParams> parse_game_params(const std::vector<std::string>& assignments) {
  GameParams params;
  for (const std::string& assignment : assignments) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) {
      return make_error("bad game parameter '" + assignment + "': expected NAME=VALUE");
    }
    const std::string name = assignment.substr(0, eq);
    if (params.contains(name)) return make_error("game parameter '" + name + "' given twice");
    params[name] = assignment.substr(eq + 1);
  }
  return params;
}

}  // namespace tabula
