// The real server for end-to-end tests: on a free loopback port, with a real
// SQLite file (or none), started or the test fails saying why.
#pragma once

#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "server/server.h"

namespace tabula::server {

// Options for a test's server: any free port, two I/O threads, rate limits
// no test reaches (none for HTTP), logging only with TABULA_TEST_LOG set.
inline ServerOptions loopback_options(const std::string& db) {
  ServerOptions options;
  options.port = 0;
  options.db_path = db;
  options.threads = 2;
  options.log = std::getenv("TABULA_TEST_LOG") != nullptr;
  options.max_messages_per_second = 100000;
  options.http_rate = 0;
  options.shutdown_grace = 2;
  return options;
}

inline std::unique_ptr<Server> start(const ServerOptions& options) {
  auto server = std::make_unique<Server>(options);
  auto started = server->start();
  if (!started) throw std::runtime_error(started.error());
  return server;
}

}  // namespace tabula::server
