// The robot-football page in Debian's headless Chromium (tests/browser/
// gridworld.mjs, npm's playwright-core) against the real server on loopback: the
// page fetches a run the C++ learner records and replays it; the script checks
// the textbook numbers the page shows.
#include <gtest/gtest.h>

#include <string>

#include "server/server.h"
#include "tests/browser_env.h"
#include "tests/process.h"

namespace tabula {
namespace {

TEST(GridWorldPage, HeadlessChromiumWatchesTheRobotLearn) {
  const std::string dir = testing::browser_dir();
  const std::string ready = testing::ensure_playwright();
  ASSERT_TRUE(ready.empty()) << ready;
  server::ServerOptions options;
  options.port = 0;
  options.db_path = "";
  options.threads = 2;
  options.log = false;
  server::Server server(options);
  auto started = server.start();
  ASSERT_TRUE(started.ok()) << started.error();
  const auto out = testing::run_process(
      "/usr/bin/env", {"node", dir + "/gridworld.mjs",
                       "http://127.0.0.1:" + std::to_string(server.port()), TABULA_SCREENSHOT_DIR});
  EXPECT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("gridworld page: ok"), std::string::npos) << out.out << out.err;
}

}  // namespace
}  // namespace tabula
