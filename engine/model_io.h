// A model's Q-table as a text file, for moving it between databases without
// loss (`tabula export` / `tabula import`). Two formats:
//  - json: {"tabula_model": 1, "model": {name, game, game_params, hyperparams,
//    episodes}, "q_values": [{"state": HEX, "hash": HEX, "move": M, "q": Q,
//    "visits": N}, ...]}
//  - csv: a first line "# tabula_model 1 " + the model object as JSON, then the
//    header "state,hash,move,q,visits" and one line per entry.
// States are the exact canonical keys in hex; q is printed with 17 significant
// digits (JSON: the shortest exact form), so every double reads back identical.
#pragma once

#include <string>
#include <string_view>

#include "engine/model_source.h"
#include "engine/qtable.h"
#include "engine/result.h"

namespace tabula {

enum class ModelFormat { kJson, kCsv };

std::string export_model(const ModelInfo& model, const QTable& table, ModelFormat format);

struct ImportedModel {
  ModelInfo model;  // name, game, game_params, hyperparams, episodes
  QTable table;
};

// Parses either format (detected from the text); `source` names the input in
// errors, with the line or entry that is wrong.
Result<ImportedModel> import_model_text(std::string_view text, const std::string& source);

}  // namespace tabula
