// A real PostgreSQL server for the tests, from Debian's binaries: `initdb`
// into a temporary folder and `pg_ctl start` on a free loopback port, as an
// unprivileged user when the tests run as root (initdb refuses root), stopped
// at the end. No mock database.
//
// One server is shared by a whole ctest run (the fixture tests
// PostgresServer.Start and .Stop, tests/postgres_fixture.cc, start and stop
// it); each test makes a database of its own on it. A test binary run by hand
// starts a server of its own instead. A test that restarts PostgreSQL under a
// running `tabula serve` starts a private server (start_new).
#pragma once

#include <memory>
#include <string>

#include "engine/result.h"

namespace tabula::testing {

class PostgresServer {
 public:
  // Whether the PostgreSQL binaries are installed (scripts/setup installs them).
  static bool available();
  // A new cluster in a new temporary folder, started on a free loopback port;
  // stopped and removed by the destructor.
  static Result<std::unique_ptr<PostgresServer>> start_new();
  // The server this process shares: the ctest run's, else one of its own.
  static Result<PostgresServer*> shared();

  ~PostgresServer();
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  int port() const { return port_; }
  const std::string& folder() const { return folder_; }
  // postgresql://tabula@127.0.0.1:PORT/DATABASE (trust authentication).
  std::string url(const std::string& database) const;
  // A new, empty database; its URL.
  Result<std::string> create_database();

  // pg_ctl stop (-m immediate: as a crash of the server would) and start
  // again on the same port.
  Result<Unit> stop(bool immediate = false);
  Result<Unit> start();

  // Writes where a started server is (for the ctest fixture), and attaches to
  // one written there (nullptr if none answers).
  Result<Unit> save(const std::string& info_file) const;
  static std::unique_ptr<PostgresServer> attach(const std::string& info_file);
  // Does not stop the server when destroyed (the fixture's start step).
  void keep_running() { owned_ = false; }

 private:
  PostgresServer(std::string folder, int port, bool owned)
      : folder_(std::move(folder)), port_(port), owned_(owned) {}
  Result<Unit> pg_ctl(const std::string& action, const std::string& extra = "") const;

  std::string folder_;  // holds data/ and log
  int port_ = 0;
  bool owned_ = true;
  int databases_ = 0;
};

// The folder of the PostgreSQL binaries ("" when not installed).
std::string postgres_bindir();

}  // namespace tabula::testing
