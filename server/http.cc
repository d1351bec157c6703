#include "server/http.h"

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "engine/registry.h"
#include "games/gridworld/trace.h"
#include "server/cluster.h"
#include "server/gzip.h"
#include "server/models_api.h"
#include "server/static_files.h"

namespace tabula::server {

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

// A body that is a shared, immutable string: a cached file or trace goes out
// to every client that asks for it without a copy per answer. It is handed to
// the socket a piece at a time: each piece is one write of the I/O thread, and
// between two the thread serves the other connections (one write of a whole
// 4 MB trace held it for milliseconds, copying into the socket).
struct SharedBody {
  static constexpr std::size_t kPiece = 64 * 1024;
  using value_type = std::shared_ptr<const std::string>;

  static std::uint64_t size(const value_type& body) { return body ? body->size() : 0; }

  class writer {
   public:
    using const_buffers_type = boost::asio::const_buffer;
    template <bool isRequest, class Fields>
    writer(const http::header<isRequest, Fields>&, const value_type& body) : body_(body) {}
    void init(beast::error_code& ec) { ec = {}; }
    boost::optional<std::pair<const_buffers_type, bool>> get(beast::error_code& ec) {
      ec = {};
      if (!body_ || sent_ >= body_->size()) return boost::none;
      const std::size_t piece = std::min(kPiece, body_->size() - sent_);
      const const_buffers_type buffer(body_->data() + sent_, piece);
      sent_ += piece;
      return {{buffer, sent_ < body_->size()}};
    }

   private:
    const value_type& body_;
    std::size_t sent_ = 0;
  };
};

// How a cached answer's representation goes out.
struct Representation {
  std::string_view etag;  // "" for none
  bool gzipped = false;   // Content-Encoding: gzip
  bool varies = false;    // another encoding exists: Vary: Accept-Encoding
};

http::message_generator respond(const HttpRequest& request, http::status status,
                                std::string_view content_type,
                                std::shared_ptr<const std::string> body,
                                const Representation& representation = {}) {
  http::response<SharedBody> response{status, request.version()};
  response.set(http::field::server, "tabula");
  response.set(http::field::content_type, content_type);
  // Revalidated at every use: the ETag makes that a 304 without a body.
  response.set(http::field::cache_control, "no-cache");
  response.set("X-Content-Type-Options", "nosniff");
  if (!representation.etag.empty()) response.set(http::field::etag, representation.etag);
  if (representation.gzipped) response.set(http::field::content_encoding, "gzip");
  if (representation.varies) response.set(http::field::vary, "Accept-Encoding");
  response.keep_alive(request.keep_alive());
  const std::size_t size = body ? body->size() : 0;
  if (request.method() != http::verb::head) response.body() = std::move(body);
  response.content_length(size);
  return response;
}

http::message_generator respond(const HttpRequest& request, http::status status,
                                std::string_view content_type, std::string body) {
  return respond(request, status, content_type,
                 std::make_shared<const std::string>(std::move(body)));
}

http::message_generator not_modified(const HttpRequest& request,
                                     const Representation& representation) {
  http::response<http::empty_body> response{http::status::not_modified, request.version()};
  response.set(http::field::server, "tabula");
  response.set(http::field::cache_control, "no-cache");
  response.set(http::field::etag, representation.etag);
  if (representation.varies) response.set(http::field::vary, "Accept-Encoding");
  response.keep_alive(request.keep_alive());
  return response;
}

// The cached answer in the encoding the client accepts, or 304 when the
// client's copy (If-None-Match) is that one.
http::message_generator from_cache(const HttpRequest& request, const CachedAnswer& answer) {
  const bool gzipped = answer.gzipped && accepts_gzip(request[http::field::accept_encoding]);
  const Representation representation{gzipped ? answer.gzipped_etag : answer.etag, gzipped,
                                      answer.gzipped != nullptr};
  if (!representation.etag.empty() &&
      etag_matches(request[http::field::if_none_match], representation.etag)) {
    return not_modified(request, representation);
  }
  return respond(request, static_cast<http::status>(answer.status), answer.content_type,
                 gzipped ? answer.gzipped : answer.body, representation);
}

CachedAnswer text_answer(int status, std::string text) {
  return {status,
          "text/plain; charset=utf-8",
          std::make_shared<const std::string>(text + "\n"),
          "",
          nullptr,
          ""};
}

// A 200 worth keeping: its ETag, and for text of 1 KiB or more that gzip
// shrinks by a tenth at least, the gzipped body too.
CachedAnswer ok_answer(std::string content_type, std::string body) {
  CachedAnswer answer{200,
                      std::move(content_type),
                      std::make_shared<const std::string>(std::move(body)),
                      "",
                      nullptr,
                      ""};
  answer.etag = etag_of(*answer.body);
  const std::string_view type = answer.content_type;
  const bool text = type.starts_with("text/") || type.starts_with("application/json") ||
                    type.starts_with("image/svg+xml");
  if (text && answer.body->size() >= 1024) {
    std::string packed = gzip(*answer.body);
    if (packed.size() * 10 <= answer.body->size() * 9) {
      answer.gzipped = std::make_shared<const std::string>(std::move(packed));
      // The plain ETag with -gz before its closing quote.
      answer.gzipped_etag = answer.etag.substr(0, answer.etag.size() - 1) + "-gz\"";
    }
  }
  return answer;
}

// A caller that shows a player's token (Authorization: Bearer TOKEN, the one
// `hello` gave) may ask for more than one who does not.
bool caller_known(ServerContext& context, const HttpRequest& request) {
  const std::string_view authorization = request[http::field::authorization];
  constexpr std::string_view kBearer = "Bearer ";
  if (!authorization.starts_with(kBearer)) return false;
  const std::string token(authorization.substr(kBearer.size()));
  return !token.empty() && context.lobby->knows_token(token);
}

// GET /api/gridworld/trace (issue 6): the same query is computed once and kept
// (the cache's key is the parsed options with the caller's step limit).
http::message_generator trace(ServerContext& context, const HttpRequest& request,
                              std::string_view query) {
  auto options = gridworld::parse_trace_query(query);
  if (!options) return http_text(request, http::status::bad_request, options.error());
  const bool known = caller_known(context, request);
  options->max_steps =
      known ? context.options.trace_max_steps : context.options.trace_anonymous_steps;
  const CachedAnswer answer = context.answers.get("trace?" + gridworld::trace_key(*options), [&] {
    auto run = gridworld::record_trace(*options);
    if (!run) {
      std::string error = run.error();
      if (!known && error.starts_with("trace too long")) {
        error += " (a caller with a player's token, Authorization: Bearer TOKEN, may ask for " +
                 std::to_string(context.options.trace_max_steps) + ")";
      }
      return text_answer(400, error);
    }
    return ok_answer("application/json", run->dump());
  });
  return from_cache(request, answer);
}

// A file of the web client, read once and kept while its size and time stay
// the same (both are in the cache's key, so a changed file is read anew).
http::message_generator static_file(ServerContext& context, const HttpRequest& request) {
  auto file = resolve_static_file(context.options.web_root, request.target());
  if (!file) {
    const bool refused = file.error().rfind("bad target", 0) == 0;
    return http_text(request, refused ? http::status::bad_request : http::status::not_found,
                     file.error());
  }
  struct stat info {};
  if (::stat(file->c_str(), &info) != 0) {
    return http_text(request, http::status::not_found, "not found");
  }
  const std::string key = "file:" + *file + "|" + std::to_string(info.st_size) + "|" +
                          std::to_string(info.st_mtim.tv_sec) + "." +
                          std::to_string(info.st_mtim.tv_nsec);
  const CachedAnswer answer = context.answers.get(key, [&] {
    std::ifstream in(*file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    if (!in) return text_answer(500, "cannot read file");
    return ok_answer(std::string(mime_type(*file)), std::move(body).str());
  });
  return from_cache(request, answer);
}

}  // namespace

http::message_generator http_text(const HttpRequest& request, http::status status,
                                  std::string text) {
  return respond(request, status, "text/plain; charset=utf-8", std::move(text) + "\n");
}

http::message_generator retry_later(const HttpRequest& request, http::status status,
                                    int retry_after_seconds, std::string text) {
  http::response<http::string_body> response{status, request.version()};
  response.set(http::field::server, "tabula");
  response.set(http::field::content_type, "text/plain; charset=utf-8");
  response.set(http::field::retry_after, std::to_string(retry_after_seconds));
  response.keep_alive(request.keep_alive());
  if (request.method() != http::verb::head) response.body() = std::move(text) + "\n";
  response.prepare_payload();
  return response;
}

std::string etag_of(std::string_view body) {
  std::uint64_t hash = 14695981039346656037ull;  // FNV-1a 64
  for (const char c : body) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  char text[48];
  std::snprintf(text, sizeof text, "\"%016llx-%zx\"", static_cast<unsigned long long>(hash),
                body.size());
  return text;
}

bool etag_matches(std::string_view if_none_match, std::string_view etag) {
  // A list of entity tags (or "*"), compared weakly (RFC 9110, 13.1.2): a
  // W/ prefix does not matter.
  while (!if_none_match.empty()) {
    const auto comma = if_none_match.find(',');
    std::string_view tag = if_none_match.substr(0, comma);
    if_none_match.remove_prefix(comma == std::string_view::npos ? if_none_match.size() : comma + 1);
    while (!tag.empty() && (tag.front() == ' ' || tag.front() == '\t')) tag.remove_prefix(1);
    while (!tag.empty() && (tag.back() == ' ' || tag.back() == '\t')) tag.remove_suffix(1);
    if (tag == "*") return true;
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    if (tag == etag) return true;
  }
  return false;
}

std::optional<http::message_generator> answer_at_once(ServerContext& context,
                                                      const HttpRequest& request) {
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
    const auto& cache = context.answers.entries();
    protocol::Health health;
    health.connections = connections;
    health.ongoing_games = context.lobby->stats().ongoing;
    if (store) health.database = store->health();
    health.http_cache_entries = static_cast<std::int64_t>(cache.size());
    health.http_cache_bytes = static_cast<std::int64_t>(cache.bytes());
    health.http_cache_hits = context.answers.hits();
    health.http_cache_misses = context.answers.misses();
    health.instance = context.instance;
    health.director = context.holds_director();
    if (context.cluster) {
      health.owned_games = context.lobby->owned_games();
      const ClusterHealth cluster = context.cluster->health();
      health.cluster =
          protocol::Health::Cluster{cluster.instances_alive, cluster.connected,
                                    cluster.events_heard, cluster.forwarded, cluster.adopted};
    } else {
      health.owned_games = health.ongoing_games;
    }
    return respond(request, http::status::ok, "application/json", protocol::health(health));
  }
  if (path == "/ws") {
    return http_text(request, http::status::upgrade_required,
                     "/ws is the WebSocket endpoint (protocol v1, docs/protocol.md)");
  }
  return std::nullopt;
}

http::message_generator answer_http(ServerContext& context, HttpRequest&& request) {
  if (auto at_once = answer_at_once(context, request)) return std::move(*at_once);
  const std::string_view target = request.target();
  const std::string_view path = target.substr(0, target.find('?'));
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
    return trace(context, request, target.substr(path.size()));
  }
  return static_file(context, request);
}

}  // namespace tabula::server
