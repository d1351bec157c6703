#include "clients/cli/shipped_models.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "engine/registry.h"
#include "engine/value_training.h"
#include "store/models.h"
#include "store/url.h"

namespace tabula::cli {
namespace {

using nlohmann::json;

// The one shipped model: its manifest and the game it plays.
constexpr const char* kManifest = "checkers-ntuple.json";
constexpr const char* kName = "checkers";  // server::default_model_name("checkers")
constexpr const char* kGame = "checkers";

// The manifest read into what install_value_model takes; nullopt when the
// shipped folder has no model (a build without data files).
std::optional<ShippedValueModel> read_manifest() {
  const std::filesystem::path path = shipped_file(kManifest);
  std::error_code error;
  if (!std::filesystem::exists(path, error)) return std::nullopt;
  std::ifstream file(path);
  json meta = json::parse(file, nullptr, false);
  if (!meta.is_object()) throw RunError(path.string() + ": not a JSON object (the shipped model)");
  const auto in_data = [&](const json& relative) {
    if (!relative.is_string()) throw RunError(path.string() + ": a checkpoint without \"weights\"");
    return (path.parent_path() / relative.get<std::string>()).string();
  };
  ShippedValueModel model;
  model.name = kName;
  if (meta.contains("checkpoints")) {
    for (const json& c : meta["checkpoints"]) {
      model.checkpoints.push_back({c.value("games", std::int64_t{0}), c.value("seconds", 0.0),
                                   in_data(c["weights"]),
                                   c.value("evaluation", json::object()).dump()});
    }
  } else {  // a manifest of one checkpoint (before the ladder)
    model.checkpoints.push_back({meta.value("episodes", std::int64_t{0}),
                                 meta.value("seconds", 0.0),
                                 (path.parent_path() / "checkers-ntuple.weights").string(), "{}"});
  }
  // The newest checkpoint's opening book, when it ships one.
  if (meta.contains("book_file")) model.book_path = in_data(meta["book_file"]);
  if (meta.contains("run") && meta["run"].is_object()) {
    const json& run = meta["run"];
    model.run_metrics = run.value("metrics", json::array()).dump();
    model.seed = run.value("seed", std::uint64_t{0});
    model.threads = run.value("threads", 1);
  }
  // The model's hyperparams are how it was made: the manifest without the
  // lists of files and metrics.
  meta.erase("checkpoints");
  meta.erase("run");
  model.hyperparams = meta.dump();
  return model;
}

// Whether the database `url` lacks some of `model`, asked without write access
// (a bot may be given a read-only database): true for a SQLite file that is not
// there yet, and for a database Tabula has not written to (nothing to read).
bool to_install(const std::string& url, const ShippedValueModel& model) {
  auto parsed = store::parse_database_url(url);
  if (!parsed) throw UsageError(parsed.error());
  std::error_code error;
  if (parsed->backend == store::Backend::kSqlite && !std::filesystem::exists(parsed->path, error)) {
    return true;
  }
  if (auto present = store::model_exists(url, model.name); present && !*present) return true;
  auto missing = value_model_to_install(*store::ModelLibrary::at(url), model);
  if (!missing) throw RunError(missing.error());
  return *missing;
}

bool install(const std::string& db_path, std::ostream& out) {
  const auto model = read_manifest();
  if (!model) return false;
  if (!to_install(db_path, *model)) return false;
  auto game = make_game(kGame);
  if (!game) throw RunError(game.error());
  auto sink = store::TrainingStore::open(db_path);
  if (!sink) throw RunError(sink.error());
  auto installed = install_value_model(**game, **sink, *model);
  if (!installed) throw RunError(installed.error());
  if (*installed) {
    out << "Installed the default checkers model '" << model->name << "' in " << db_path << " ("
        << model->checkpoints.size() << " checkpoints up to " << model->checkpoints.back().games
        << " self-play games, from " << shipped_data_dir().string() << ")." << std::endl;
  }
  return *installed;
}

}  // namespace

void install_shipped_models(const std::string& db_path) {
  install(db_path, std::cout);
}

void ensure_shipped_model(const std::string& db_path, std::string_view game,
                          const std::string& spec) {
  const std::string name = spec.rfind("model:", 0) == 0 ? spec.substr(6) : spec;
  auto parsed = parse_model_spec(name);
  if (game != kGame || !parsed || parsed->name != kName || db_path.empty()) return;
  install(db_path, std::cerr);
}

}  // namespace tabula::cli
