#include "engine/model_source.h"

#include <charconv>

#include <nlohmann/json.hpp>

namespace tabula {

std::string_view run_status_name(RunStatus status) {
  switch (status) {
    case RunStatus::kFinished:
      return "finished";
    case RunStatus::kInterrupted:
      return "interrupted";
    case RunStatus::kRunning:
      break;
  }
  return "running";
}

RunStatus run_status_of(std::string_view name) {
  return name == "finished"      ? RunStatus::kFinished
         : name == "interrupted" ? RunStatus::kInterrupted
                                 : RunStatus::kRunning;
}

Result<ModelSpec> parse_model_spec(const std::string& spec) {
  const auto at = spec.rfind('@');
  if (at == std::string::npos) return ModelSpec{spec, std::nullopt};
  const std::string count = spec.substr(at + 1);
  std::int64_t games = 0;
  const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), games);
  if (at == 0 || count.empty() || ec != std::errc() || end != count.data() + count.size() ||
      games < 0) {
    return make_error("model '" + spec +
                      "': a checkpoint is NAME@GAMES, GAMES the self-play games it had learned "
                      "(tabula models --checkpoints NAME lists them)");
  }
  return ModelSpec{spec.substr(0, at), games};
}

bool is_value_model(const ModelInfo& model) {
  const auto json = nlohmann::json::parse(model.hyperparams, nullptr, false);
  if (!json.is_object()) return false;
  const std::string learner = json.value("learner", "");
  return learner == "ntuple" || learner == "mlp";
}

Result<ModelInfo> require_model(const ModelSource& source, std::string_view name) {
  auto found = source.find_model(name);
  if (!found) return found.failure();
  if (!*found) {
    return make_error(source.where() + ": no model named '" + std::string(name) +
                      "' (see tabula models)");
  }
  return **found;
}

}  // namespace tabula
