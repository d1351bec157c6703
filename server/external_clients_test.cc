// Clients that no one on this project wrote drive the real server: the Python
// `websockets` library (clients/bots/tictactoe_bot.py, Debian python3-websockets)
// and Debian's headless Chromium running the web page (tests/browser/, driven by
// npm's playwright-core). Each plays full tic-tac-toe games against the AI; the
// AI plays perfectly, so the bot and the page never win.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <cstdio>
#include <filesystem>
#include <string>

#include "server/server.h"
#include "server/ws_client.h"
#include "tests/scratch_dir.h"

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
    const Output out =
        run("node " + dir + "/play_tictactoe.mjs " + url + " " + side + " " TABULA_SCREENSHOT_DIR);
    ASSERT_EQ(out.exit_code, 0) << out.text;
    EXPECT_NE(out.text.find("result: "), std::string::npos) << out.text;
    EXPECT_EQ(out.text.find("result: win"), std::string::npos) << "the page beat the AI:\n"
                                                               << out.text;
    const bool shown = out.text.find("You lose.") != std::string::npos ||
                       out.text.find("Draw.") != std::string::npos;
    EXPECT_TRUE(shown) << out.text;
  }
}

// Moves for the terminal client: every cell in order; those taken are refused
// by the server and the client asks again.
const char* kEveryCell = "printf '0\\n1\\n2\\n3\\n4\\n5\\n6\\n7\\n8\\n' | ";

TEST(TerminalClient, PlaysTheServersAiToTheEnd) {
  // The server's AI (no model: minimax) plays perfectly, so it never loses.
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  for (const char* side : {"first", "second"}) {
    const Output out = run(std::string(kEveryCell) + TABULA_BINARY " play --server " + url +
                           " --game tictactoe --side " + side);
    ASSERT_EQ(out.exit_code, 0) << out.text;
    EXPECT_NE(out.text.find(std::string("you play ") + side), std::string::npos) << out.text;
    EXPECT_NE(out.text.find("waiting for AI"), std::string::npos) << out.text;
    const bool ended = out.text.find("You lose.") != std::string::npos ||
                       out.text.find("Draw.") != std::string::npos;
    EXPECT_TRUE(ended) << out.text;
    EXPECT_EQ(out.text.find("You win"), std::string::npos) << "it beat the AI:\n" << out.text;
  }
}

TEST(TerminalClient, JoinsAHumanGameAndSeesTheSameResult) {
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  WsClient host(server->port());
  host.request({{"type", "hello"}, {"protocol", 1}, {"name", "host"}});
  const auto started = host.request(
      {{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}, {"side", "first"}});
  const std::string game_id = started["game_id"];
  Output out;
  std::thread terminal([&] {
    out = run(std::string(kEveryCell) + TABULA_BINARY " play --server " + url +
              " --game tictactoe --name guest --join " + game_id);
  });
  // The host plays the last free cell each turn, the guest (the terminal) the first.
  nlohmann::json state;
  do {
    state = host.receive_type("state");
    if (state["status"] == "ongoing" && state["to_move"] == 0 && !state["players"][1].is_null()) {
      host.send({{"type", "move"}, {"game_id", game_id}, {"move", state["legal_moves"].back()}});
    }
  } while (state["status"] == "ongoing");
  terminal.join();
  ASSERT_EQ(out.exit_code, 0) << out.text;
  EXPECT_NE(out.text.find("you play second"), std::string::npos) << out.text;
  const std::string expected = state["winner"].is_null() ? "Draw."
                               : state["winner"] == 1    ? "You win."
                                                         : "You lose.";
  EXPECT_NE(out.text.find(expected), std::string::npos) << expected << "\n" << out.text;
}

// `tabula serve` as a user runs it: started, played, stopped with SIGTERM.
struct ServeProcess {
  pid_t pid = -1;
  unsigned short port = 0;
  std::string first_line;
};

ServeProcess spawn_serve(const std::string& db) {
  int out[2];
  if (pipe(out) != 0) return {};
  ServeProcess process;
  process.pid = fork();
  if (process.pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDERR_FILENO);
    close(out[0]);
    execl(TABULA_BINARY, TABULA_BINARY, "serve", "--port", "0", "--db", db.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  std::string text;
  char c;
  while (read(out[0], &c, 1) == 1) {
    text += c;
    const auto at = text.find("open http://127.0.0.1:");
    if (c == '\n' && at != std::string::npos) {
      process.port = static_cast<unsigned short>(std::stoi(text.substr(at + 22)));
      process.first_line = text;
      break;
    }
  }
  close(out[0]);
  return process;
}

// Waits up to `seconds` for `pid`; its exit code, or -1 (then it is killed).
int wait_exit(pid_t pid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

TEST(ServeCommand, SigtermClosesClientsAndExitsZeroAndTheGameResumes) {
  const tabula::testing::ScratchDir scratch("tabula_external_clients_");
  const std::string db = scratch.file("tabula.db");
  ServeProcess first = spawn_serve(db);
  ASSERT_GT(first.port, 0) << "tabula serve printed no URL";
  EXPECT_NE(first.first_line.find("training"), std::string::npos) << first.first_line;
  std::string token, game_id;
  {
    WsClient client(first.port);
    token = client.request({{"type", "hello"}, {"protocol", 1}, {"name", "ops"}})["token"];
    const auto started = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
    game_id = started["game_id"];
    client.request({{"type", "move"}, {"game_id", game_id}, {"move", "4"}});
    client.receive_type("state");
    const auto sent = std::chrono::steady_clock::now();
    kill(first.pid, SIGTERM);
    const auto close = client.wait_close();
    EXPECT_EQ(close.code, 1012);
    EXPECT_EQ(close.reason, "service restart");
    EXPECT_EQ(wait_exit(first.pid, 5), 0);
    EXPECT_LT(std::chrono::steady_clock::now() - sent, std::chrono::seconds(5));
  }
  ServeProcess second = spawn_serve(db);  // the model exists now: no training
  ASSERT_GT(second.port, 0);
  EXPECT_EQ(second.first_line.find("training"), std::string::npos) << second.first_line;
  {
    WsClient client(second.port);
    client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
    const auto resumed = client.receive_type("game_started");
    EXPECT_EQ(resumed["game_id"], game_id);
    EXPECT_EQ(resumed["state"]["moves"].size(), 2u);
    client.close();
  }
  kill(second.pid, SIGINT);
  EXPECT_EQ(wait_exit(second.pid, 5), 0);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

}  // namespace
}  // namespace tabula::server
