// The ctest fixture that shares one PostgreSQL server among every test of a
// run (tests/postgres_server.h): `postgres_fixture start INFO` starts it and
// writes where it is to INFO; `postgres_fixture stop INFO` stops and removes
// it. Without the PostgreSQL binaries both say so and succeed: the tests that
// need PostgreSQL then fail with that message.
#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/postgres_server.h"

using tabula::testing::PostgresServer;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: postgres_fixture start|stop INFO\n");
    return 2;
  }
  const std::string action = argv[1], info = argv[2];
  if (!PostgresServer::available()) {
    std::fprintf(stderr, "postgres_fixture: PostgreSQL is not installed (scripts/setup)\n");
    return 0;
  }
  if (action == "start") {
    // A server left by an interrupted run is stopped first.
    if (auto old = PostgresServer::attach(info)) {
      auto stopped = old->stop(false);
      (void)stopped;
      std::filesystem::remove_all(old->folder());
    }
    auto server = PostgresServer::start_new();
    if (!server) {
      std::fprintf(stderr, "postgres_fixture: %s\n", server.error().c_str());
      return 1;
    }
    if (auto saved = (*server)->save(info); !saved) {
      std::fprintf(stderr, "postgres_fixture: %s\n", saved.error().c_str());
      return 1;
    }
    (*server)->keep_running();
    std::printf("PostgreSQL for the tests on 127.0.0.1:%d in %s\n", (*server)->port(),
                (*server)->folder().c_str());
    return 0;
  }
  if (action == "stop") {
    auto server = PostgresServer::attach(info);
    std::filesystem::remove(info);
    if (!server) return 0;
    const std::string folder = server->folder();
    auto stopped = server->stop(false);
    std::filesystem::remove_all(folder);
    if (!stopped) {
      std::fprintf(stderr, "postgres_fixture: %s\n", stopped.error().c_str());
      return 1;
    }
    return 0;
  }
  std::fprintf(stderr, "usage: postgres_fixture start|stop INFO\n");
  return 2;
}
