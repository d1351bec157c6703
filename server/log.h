// One line per event on standard error, with a UTC timestamp: connections, games,
// shutdown. Tests turn it off. Never given secrets (tokens are not logged).
//
// log_line never waits for stderr: a thread of the log's own writes the lines,
// a few milliseconds later under load. flush_log waits until all are written
// (the server calls it when it stops; what is left is also written at exit).
#pragma once

#include <string_view>

namespace tabula::server {

void set_logging(bool enabled);
void log_line(std::string_view line);
void flush_log();

}  // namespace tabula::server
