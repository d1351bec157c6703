// ws://HOST:PORT/PATH URLs of a Tabula server, for the commands that speak
// protocol v1 to one (`play --server`, `tournament ...`, `bot run`).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace tabula::cli {

struct WsUrl {
  std::string host;
  unsigned short port = 80;
  std::string path = "/ws";
};

// ws://host[:port][/path]; the server's WebSocket endpoint is /ws. A malformed
// URL is a UsageError naming `flag` (e.g. "--url").
WsUrl parse_ws_url(const std::string& text, const std::string& flag = "--url");

// The server's error reply as a RunError ("WHAT: message (code)"), or the reply.
nlohmann::json expect_no_error(nlohmann::json reply, const std::string& what);

}  // namespace tabula::cli
