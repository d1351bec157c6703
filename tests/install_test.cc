// Tabula as an installed program (issue 23): `cmake --install` into a prefix,
// the prefix moved elsewhere, and the installed `tabula serve` started from an
// unrelated folder. Everything it ships must come from the moved prefix, found
// relative to the program itself: the web page (marked in the prefix, so a
// page from the source tree would show), the default checkers model and an
// endgame database put in its data folder.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "server/ws_client.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_process;

std::string read_file(const fs::path& path) {
  std::ifstream file(path);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

// A legal move of a state frame (the moves the server lists), at random.
std::string any_legal_move(const json& state, std::mt19937& rng) {
  const json& legal = state["legal_moves"];
  return legal[std::uniform_int_distribution<std::size_t>(0, legal.size() - 1)(rng)];
}

TEST(Install, AMovedPrefixServesItsPageModelAndEndgamesFromAnyFolder) {
  testing::ScratchDir dir("tabula-install-");
  const fs::path first = dir.file("first"), moved = dir.file("moved");
  const auto installed =
      run_process(CMAKE_COMMAND, {"--install", TABULA_BUILD_DIR, "--prefix", first.string()});
  ASSERT_EQ(installed.exit_code, 0) << installed.out << installed.err;
  fs::rename(first, moved);
  const fs::path share = moved / "share" / "tabula";
  for (const fs::path& file :
       {moved / "bin/tabula", share / "web/index.html", share / "checkers-ntuple.weights",
        share / "checkers-ntuple.json", share / "three-move-openings.txt",
        moved / "share/doc/tabula/README.md", moved / "share/doc/tabula/docs/protocol.md",
        moved / "lib/systemd/system/tabula.service"}) {
    EXPECT_TRUE(fs::exists(file)) << file;
  }
  const std::string tabula = (moved / "bin/tabula").string();
  const std::string marker = "<!-- the installed page -->";
  std::ofstream(share / "web/index.html", std::ios::app) << marker << "\n";
  // A 3-piece endgame database in the shipped data folder.
  const auto built = run_process(tabula, {"endgame", "build", "--pieces", "3", "--out",
                                          (share / "endgame/checkers-3.edb").string()});
  ASSERT_EQ(built.exit_code, 0) << built.err;

  fs::create_directories(dir.file("elsewhere"));
  unsetenv("TABULA_DATA_DIR");  // found from the program's own path, not told
  testing::ServeProcess serve = testing::spawn_server(
      tabula, {"serve", "--port", "0", "--db", dir.file("t.db"), "--ai-movetime", "0.05"},
      dir.file("elsewhere"), {"XDG_DATA_HOME=" + dir.file("xdg")}, dir.file("serve.log"));
  ASSERT_GT(serve.port, 0) << serve.output << read_file(dir.file("serve.log"));
  EXPECT_NE(serve.output.find("Checkers endgames: " + (share / "endgame/checkers-3.edb").string()),
            std::string::npos)
      << serve.output;
  EXPECT_NE(serve.output.find("Installed the default checkers model"), std::string::npos)
      << serve.output;

  const auto page = server::http_get(serve.port, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find(marker), std::string::npos) << "not the installed page";
  const json health = json::parse(server::http_get(serve.port, "/healthz").body);
  const auto version = run_process(tabula, {"--version"});
  EXPECT_EQ(version.out, health["version"].get<std::string>() + "\n") << health;

  server::WsClient client(serve.port);
  client.request({{"type", "hello"}, {"protocol", 1}, {"name", "newcomer"}});
  const json analysis = client.request(
      {{"type", "analyze"}, {"game", "checkers"}, {"position", "B:W21,22,23:B9,10,11"}});
  ASSERT_EQ(analysis["type"], "analysis") << analysis;
  EXPECT_EQ(analysis["source"], "learned") << analysis;
  EXPECT_EQ(analysis["model"], "checkers") << analysis;

  // Black's kings on 1 and 5 (the AI) against White's king on 14, Black to
  // move: a position of the database, so every AI move comes from it.
  const json started = client.request({{"type", "new_game"},
                                       {"game", "checkers"},
                                       {"side", "second"},
                                       {"position", "B:WK14:BK1,K5"}});
  ASSERT_EQ(started["type"], "game_started") << started;
  json state = started["state"];
  std::mt19937 rng(3);
  for (int plies = 0; state["status"] == "ongoing" && plies < 40; ++plies) {
    if (state["to_move"] == 0) {
      state = client.receive_type("state");
      ASSERT_TRUE(state.contains("ai")) << state;
      EXPECT_EQ(state["ai"]["source"], "endgame_db") << state;
    } else {
      state = client.request(
          {{"type", "move"}, {"game_id", state["game_id"]}, {"move", any_legal_move(state, rng)}});
      ASSERT_EQ(state["type"], "state") << state;
    }
  }
  client.close();
  kill(serve.pid, SIGTERM);
  EXPECT_EQ(testing::wait_exit(serve.pid, 10), 0) << read_file(dir.file("serve.log"));
}

}  // namespace
}  // namespace tabula
