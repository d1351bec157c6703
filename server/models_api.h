// GET /api/models: the learned models in the server's database with their
// training runs, for the web client's training page and its choice of AI model
// (docs/protocol.md, "HTTP"). No sockets; the rows come from the store.
#pragma once

#include <string>

#include "engine/result.h"
#include "store/models.h"

namespace tabula::server {

// {"models":[{"name","game","episodes","states","entries","created_at",
// "updated_at","runs":[{"started_at","ended_at","episodes_start","episodes",
// "opponent","status","metrics":[...]}],"learner":"table"|"ntuple"}]}, the models
// by name, each one's runs oldest first; a value model ("ntuple") also lists its
// "checkpoints":[{"games","seconds","created_at","evaluation"}], oldest first,
// and the shipped default model its "ladder":{"command","machine","games",
// "reasons","standings":[{"name","rating","rating_error",...}]}.
// Times are ISO 8601 UTC. No database (null): no models.
Result<std::string> models_json(const store::ModelLibrary* models);

}  // namespace tabula::server
