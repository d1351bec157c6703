#include "clients/cli/common.h"

#include "engine/registry.h"

namespace tabula::cli {

std::unique_ptr<DynGame> require_game(const std::string& name,
                                      const std::vector<std::string>& params) {
  auto parsed = parse_game_params(params);
  if (!parsed) throw UsageError(parsed.error());
  auto game = make_game(name, *parsed);
  if (!game) throw UsageError(game.error());
  return std::move(game).value();
}

void add_game_options(CLI::App& command, std::string& game, std::vector<std::string>& params) {
  command.add_option("--game", game, "Game name (see `tabula games`)")->required();
  command.add_option("--param", params, "Game parameter NAME=VALUE (repeatable)");
}

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

}  // namespace tabula::cli
