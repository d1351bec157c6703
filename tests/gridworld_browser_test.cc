// The robot-football page in Debian's headless Chromium (tests/browser/
// gridworld.mjs, npm's playwright-core) against the real server on loopback: the
// page fetches a run the C++ learner records and replays it; the script checks
// the textbook numbers the page shows.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "server/server.h"
#include "tests/process.h"

namespace tabula {
namespace {

TEST(GridWorldPage, HeadlessChromiumWatchesTheRobotLearn) {
  const std::string dir = TABULA_SOURCE_DIR "/tests/browser";
  if (!std::filesystem::exists(dir + "/node_modules/playwright-core")) {
    // scripts/test installs it; a plain ctest run installs it here (npm registry).
    const auto install = testing::run_process(
        "/usr/bin/env", {"npm", "ci", "--prefix", dir, "--no-audit", "--no-fund"});
    ASSERT_EQ(install.exit_code, 0) << "cannot install playwright-core:\n" << install.err;
  }
  server::ServerOptions options;
  options.port = 0;
  options.db_path = "";
  options.threads = 2;
  options.log = false;
  server::Server server(options);
  auto started = server.start();
  ASSERT_TRUE(started.ok()) << started.error();
  const auto out = testing::run_process(
      "/usr/bin/env",
      {"node", dir + "/gridworld.mjs", "http://127.0.0.1:" + std::to_string(server.port())});
  EXPECT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("gridworld page: ok"), std::string::npos) << out.out << out.err;
}

}  // namespace
}  // namespace tabula
