#include "clients/cli/common.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "clients/cli/data_paths.h"
#include "engine/registry.h"
#include "engine/solver.h"
#include "store/url.h"

namespace tabula::cli {

std::unique_ptr<DynGame> require_game(const std::string& name,
                                      const std::vector<std::string>& params) {
  auto parsed = parse_game_params(params);
  if (!parsed) throw UsageError(parsed.error());
  auto game = make_game(name, *parsed);
  if (!game) throw UsageError(game.error());
  return std::move(game).value();
}

void require_enumerable(const DynGame& game) {
  const auto refusal = too_large_to_enumerate(game.state_space_size());
  if (!refusal) return;
  throw UsageError(std::string(game.name()) + ": " + *refusal + "; use `tabula perft` to count " +
                   "its move tree, " +
                   (game.has_oracle() ? "`tabula endgame build` for exact endgame values, " : "") +
                   "or `tabula train` to learn a policy");
}

const CLI::Validator& database_url() {
  static const CLI::Validator validator(
      [](std::string& text) {
        auto parsed = store::parse_database_url(text);
        return parsed ? std::string() : parsed.error();
      },
      "URL");
  return validator;
}

CLI::Option* add_db_option(CLI::App& command, std::string& url, const std::string& what) {
  url = default_db_path();
  return command
      .add_option("--db", url,
                  what +
                      ": a SQLite file (or sqlite:FILE) or postgresql://user@host:port/dbname "
                      "(password from PGPASSWORD or ~/.pgpass)")
      ->check(database_url())
      ->capture_default_str();
}

std::shared_ptr<store::ModelLibrary> model_library(const std::string& url) {
  return store::ModelLibrary::at(url);
}

std::vector<std::string> stored_params(const std::string& url, const std::string& model) {
  auto info = model_library(url)->find_model(model);
  if (!info) throw RunError(info.error());
  if (!*info) throw RunError(url + ": no model named '" + model + "'");
  std::vector<std::string> params;
  const auto object = nlohmann::json::parse((*info)->game_params, nullptr, false);
  if (object.is_object())
    for (const auto& [key, value] : object.items())
      params.push_back(key + "=" + (value.is_string() ? value.get<std::string>() : value.dump()));
  return params;
}

void make_default_folders(const CLI::App& app) {
  for (const CLI::App* command : app.get_subcommands()) {
    for (const char* name : {"--db", "--models"}) {
      const CLI::Option* option = command->get_option_no_throw(name);
      if (option && option->count() == 0 && option->as<std::string>() == default_db_path()) {
        std::error_code ignored;  // a folder that cannot be made: the store says where
        std::filesystem::create_directories(user_data_dir(), ignored);
      }
    }
    make_default_folders(*command);
  }
}

CLI::Option* add_endgame_option(CLI::App& command, std::string& dir, const std::string& what) {
  dir = find_endgame_dir();
  return command.add_option("--endgame-dir,--endgame", dir, what + " (\"\": none)")
      ->capture_default_str();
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

std::string reason_in_words(const std::string& reason) {
  if (reason.empty()) return "";
  if (reason == "forty_move") return "by the 40-move rule";
  if (reason == "repetition") return "by threefold repetition";
  if (reason == "resign") return "by resignation";
  if (reason == "timeout") return "on time";
  if (reason == "illegal_move") return "by an illegal move";
  if (reason == "disconnect") return "by disconnection";
  if (reason == "cancelled") return "cancelled";
  return "(" + reason + ")";
}

void add_search_options(CLI::App& command, int& hash_mb, int& search_threads, bool& book,
                        const std::string& threads_flag) {
  command.add_option("--hash-mb", hash_mb, "Transposition table of a value model's search (MiB)")
      ->check(CLI::Range(1, 65536));
  command.add_option(threads_flag, search_threads, "Threads of one value model's search")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command.add_flag_function(
      "--no-book", [&book](std::int64_t) { book = false; },
      "Play without the value model's opening book");
}

}  // namespace tabula::cli
