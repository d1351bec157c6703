#include "clients/cli/ws_url.h"

#include <stdexcept>

#include "clients/cli/common.h"

namespace tabula::cli {

WsUrl parse_ws_url(const std::string& text, const std::string& flag) {
  const std::string scheme = "ws://";
  if (text.rfind(scheme, 0) != 0) {
    throw UsageError(flag + ": '" + text + "' is not a ws:// URL (e.g. ws://127.0.0.1:8080/ws)");
  }
  WsUrl url;
  std::string rest = text.substr(scheme.size());
  if (const auto slash = rest.find('/'); slash != std::string::npos) {
    url.path = rest.substr(slash);
    rest.resize(slash);
  }
  if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
    const std::string port = rest.substr(colon + 1);
    try {
      std::size_t used = 0;
      const int number = std::stoi(port, &used);
      if (used != port.size() || number <= 0 || number > 65535) throw std::out_of_range(port);
      url.port = static_cast<unsigned short>(number);
    } catch (const std::exception&) {
      throw UsageError(flag + ": bad port '" + port + "' in " + text);
    }
    rest.resize(colon);
  }
  if (rest.empty()) throw UsageError(flag + ": no host in " + text);
  url.host = rest;
  return url;
}

nlohmann::json expect_no_error(nlohmann::json reply, const std::string& what) {
  if (reply.value("type", "") == "error") {
    throw RunError(what + ": " + reply.value("message", reply.dump()) + " (" +
                   reply.value("code", "?") + ")");
  }
  return reply;
}

}  // namespace tabula::cli
