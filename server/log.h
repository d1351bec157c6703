// One line per event on standard error, with a UTC timestamp: connections, games,
// shutdown. Tests turn it off. Never given secrets (tokens are not logged).
#pragma once

#include <string_view>

namespace tabula::server {

void set_logging(bool enabled);
void log_line(std::string_view line);

}  // namespace tabula::server
