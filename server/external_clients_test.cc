// Clients that no one on this project wrote drive the real server: the Python
// `websockets` library (clients/bots/tictactoe_bot.py, Debian python3-websockets)
// and Debian's headless Chromium running the web page (tests/browser/, driven by
// npm's playwright-core). Each plays full tic-tac-toe games against the AI; the
// AI plays perfectly, so the bot and the page never win.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "server/server.h"

namespace tabula::server {
namespace {

struct Output {
  int exit_code = -1;
  std::string text;  // stdout and stderr
};

Output run(const std::string& command) {
  Output output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return output;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) output.text.append(buffer, n);
  const int status = pclose(pipe);
  output.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return output;
}

std::unique_ptr<Server> start_server() {
  ServerOptions options;
  options.port = 0;
  options.db_path = "";
  options.threads = 2;
  options.log = false;
  auto server = std::make_unique<Server>(options);
  auto started = server->start();
  if (!started) throw std::runtime_error(started.error());
  return server;
}

int count(const std::string& text, const std::string& word) {
  int n = 0;
  for (auto at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) ++n;
  return n;
}

TEST(ExternalClients, PythonWebsocketsBotPlaysFullGames) {
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  const Output out =
      run("/usr/bin/python3 " TABULA_SOURCE_DIR "/clients/bots/tictactoe_bot.py --url " + url +
          " --games 4 --seed 11");
  ASSERT_EQ(out.exit_code, 0) << out.text;
  EXPECT_EQ(count(out.text, "game g"), 4) << out.text;
  EXPECT_NE(out.text.find(" 0 won,"), std::string::npos) << "the bot beat the AI:\n" << out.text;
}

TEST(ExternalClients, HeadlessChromiumPlaysOnTheWebPage) {
  const std::string dir = TABULA_SOURCE_DIR "/tests/browser";
  if (!std::filesystem::exists(dir + "/node_modules/playwright-core")) {
    // scripts/test installs it; a plain ctest run installs it here (npm registry).
    const Output install = run("npm ci --prefix " + dir + " --no-audit --no-fund");
    ASSERT_EQ(install.exit_code, 0) << "cannot install playwright-core:\n" << install.text;
  }
  auto server = start_server();
  const std::string url = "http://127.0.0.1:" + std::to_string(server->port()) + "/";
  for (const char* side : {"first", "second"}) {
    const Output out = run("node " + dir + "/play_tictactoe.mjs " + url + " " + side);
    ASSERT_EQ(out.exit_code, 0) << out.text;
    EXPECT_NE(out.text.find("result: "), std::string::npos) << out.text;
    EXPECT_EQ(out.text.find("result: win"), std::string::npos) << "the page beat the AI:\n"
                                                               << out.text;
    const bool shown = out.text.find("You lose.") != std::string::npos ||
                       out.text.find("Draw.") != std::string::npos;
    EXPECT_TRUE(shown) << out.text;
  }
}

}  // namespace
}  // namespace tabula::server
