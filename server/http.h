// Answers to plain HTTP requests: the web client's static files, GET /healthz
// and GET /api/games. WebSocket upgrades never get here (session.cc).
#pragma once

#include <boost/beast/http.hpp>

#include "server/context.h"

namespace tabula::server {

using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;

boost::beast::http::message_generator answer_http(ServerContext& context, HttpRequest&& request);

// A short plain-text answer (errors, the connection limit).
boost::beast::http::message_generator http_text(const HttpRequest& request,
                                                boost::beast::http::status status,
                                                std::string text);

}  // namespace tabula::server
