#include "server/http.h"

#include <fstream>
#include <sstream>

#include "engine/registry.h"
#include "games/gridworld/trace.h"
#include "server/models_api.h"
#include "server/static_files.h"

namespace tabula::server {

namespace http = boost::beast::http;

namespace {

http::message_generator respond(const HttpRequest& request, http::status status,
                                std::string_view content_type, std::string body) {
  http::response<http::string_body> response{status, request.version()};
  response.set(http::field::server, "tabula");
  response.set(http::field::content_type, content_type);
  response.set(http::field::cache_control, "no-cache");
  response.set("X-Content-Type-Options", "nosniff");
  response.keep_alive(request.keep_alive());
  const std::size_t size = body.size();
  if (request.method() != http::verb::head) response.body() = std::move(body);
  response.content_length(size);
  return response;
}

}  // namespace

http::message_generator http_text(const HttpRequest& request, http::status status,
                                  std::string text) {
  return respond(request, status, "text/plain; charset=utf-8", std::move(text) + "\n");
}

http::message_generator answer_http(ServerContext& context, HttpRequest&& request) {
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    return http_text(request, http::status::method_not_allowed, "only GET and HEAD are served");
  }
  const std::string_view target = request.target();
  const std::string_view path = target.substr(0, target.find('?'));
  if (path == "/healthz") {
    std::int64_t connections = 0;
    {
      std::lock_guard lock(context.mutex);
      connections = context.connections;
    }
    const GameStore* store = context.lobby->store();
    return respond(request, http::status::ok, "application/json",
                   protocol::health(connections, context.lobby->stats().ongoing,
                                    store ? std::optional(store->health()) : std::nullopt));
  }
  if (path == "/api/games") {
    std::vector<std::pair<std::string, std::string>> games;
    for (const GameInfo& info : registered_games()) {
      const auto& playable = context.lobby->playable_games();
      if (std::find(playable.begin(), playable.end(), info.name) != playable.end()) {
        games.emplace_back(info.name, info.description);
      }
    }
    return respond(request, http::status::ok, "application/json",
                   protocol::api_games(games, context.lobby->list_games()));
  }
  if (path == "/api/models") {  // the web client's training page and model choice
    auto models = models_json(context.models.get());
    if (!models) return http_text(request, http::status::internal_server_error, models.error());
    return respond(request, http::status::ok, "application/json", std::move(*models));
  }
  if (path == "/api/gridworld/trace") {  // the robot-football page's recorded run (issue 6)
    auto trace = gridworld::trace_json(target.substr(path.size()));
    if (!trace) return http_text(request, http::status::bad_request, trace.error());
    return respond(request, http::status::ok, "application/json", std::move(*trace));
  }
  if (path == "/ws") {
    return http_text(request, http::status::upgrade_required,
                     "/ws is the WebSocket endpoint (protocol v1, docs/protocol.md)");
  }
  auto file = resolve_static_file(context.options.web_root, target);
  if (!file) {
    const bool refused = file.error().rfind("bad target", 0) == 0;
    return http_text(request, refused ? http::status::bad_request : http::status::not_found,
                     file.error());
  }
  std::ifstream in(*file, std::ios::binary);
  std::ostringstream body;
  body << in.rdbuf();
  if (!in) return http_text(request, http::status::internal_server_error, "cannot read file");
  return respond(request, http::status::ok, mime_type(*file), std::move(body).str());
}

}  // namespace tabula::server
