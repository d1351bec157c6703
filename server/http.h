// Answers to plain HTTP requests: the web client's static files, GET /healthz,
// /api/games, /api/models and /api/gridworld/trace. WebSocket upgrades never
// get here (session.cc).
//
// Where they run: answer_at_once() is the I/O thread's part, the answers that
// touch neither the disk, the database nor a long computation (/healthz, a
// method refused); everything else is answer_http(), which the session runs on
// the server's work pool (ServerContext::work) and writes back on its strand.
// Files and traces are answered from a cache (ServerContext::answers) with a
// strong ETag; a request whose If-None-Match names it gets 304 and no body.
#pragma once

#include <boost/beast/http.hpp>
#include <optional>

#include "server/context.h"

namespace tabula::server {

using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;

// The answer when it costs next to nothing, else nullopt (then answer_http).
std::optional<boost::beast::http::message_generator> answer_at_once(ServerContext& context,
                                                                    const HttpRequest& request);

// Any other answer; may read files and the database, and compute (off the I/O threads).
boost::beast::http::message_generator answer_http(ServerContext& context, HttpRequest&& request);

// A short plain-text answer (errors, the connection limit).
boost::beast::http::message_generator http_text(const HttpRequest& request,
                                                boost::beast::http::status status,
                                                std::string text);

// 429 Too Many Requests (or 503 with `status`), with Retry-After.
boost::beast::http::message_generator retry_later(const HttpRequest& request,
                                                  boost::beast::http::status status,
                                                  int retry_after_seconds, std::string text);

// The quoted strong ETag of `body` (a 64-bit FNV-1a hash and the length).
std::string etag_of(std::string_view body);

// Whether an If-None-Match header value names `etag` ("*" names any).
bool etag_matches(std::string_view if_none_match, std::string_view etag);

}  // namespace tabula::server
