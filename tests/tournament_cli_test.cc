// `tabula tournament create|start|status|standings|export|list` against a
// running server: the real binary speaking protocol v1 to a server on a
// loopback port, with the accounts made by `tabula bot add` and `tabula admin
// token`. The bots are WebSocket clients on threads of the test
// (server/test_bot.h), playing the first legal move. The exported PDN is read
// back by the checkers PDN reader, which replays every move under the rules.
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "games/checkers/checkers.h"
#include "games/checkers/pdn.h"
#include "server/server.h"
#include "server/test_bot.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using nlohmann::json;
using testing::ProcessResult;

ProcessResult tabula(const std::vector<std::string>& args) {
  return testing::run_process(testing::tabula_binary(), args);
}

std::string last_line(std::string text) {
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text.substr(text.rfind('\n') + 1);
}

TEST(TournamentCommands, CreateStartFollowAndExportATournamentOnARunningServer) {
  testing::ScratchDir dir("tabula-tournament-cli-");
  const std::string db = dir.file("server.db");
  std::map<std::string, std::string> tokens;
  for (const char* name : {"ann", "bob"}) {
    const auto added = tabula({"bot", "add", name, "--json", "--db", db});
    ASSERT_EQ(added.exit_code, 0) << added.err;
    tokens[name] = json::parse(added.out)["token"];
  }
  const auto admin = tabula({"admin", "token", "--db", db});
  ASSERT_EQ(admin.exit_code, 0) << admin.err;
  const std::string admin_token = last_line(admin.out);

  server::ServerOptions options;
  options.port = 0;
  options.db_path = db;
  options.threads = 2;
  options.log = false;
  server::Server server(options);
  ASSERT_TRUE(server.start().ok());
  const std::string url = "ws://127.0.0.1:" + std::to_string(server.port()) + "/ws";
  server::TestBot ann(server.port(), tokens["ann"]);
  server::TestBot bob(server.port(), tokens["bob"]);

  const std::vector<std::string> create = {
      "tournament",     "create",   "--url",      url,       "--name",           "ck",
      "--game",         "checkers", "--entrants", "ann,bob", "--games-per-pair", "2",
      "--move-time-ms", "1000",     "--json"};
  // Without an admin token: a usage error; with a wrong one the server refuses.
  EXPECT_EQ(tabula(create).exit_code, 2);
  auto refused = create;
  refused.insert(refused.end(), {"--admin-token", std::string(64, '0')});
  const auto denied = tabula(refused);
  EXPECT_EQ(denied.exit_code, 1);
  EXPECT_NE(denied.err.find("unauthorized"), std::string::npos) << denied.err;

  auto allowed = create;
  allowed.insert(allowed.end(), {"--admin-token", admin_token});
  const auto created = tabula(allowed);
  ASSERT_EQ(created.exit_code, 0) << created.err;
  EXPECT_EQ(json::parse(created.out)["status"], "created");
  EXPECT_EQ(json::parse(created.out)["games_total"], 2);
  const auto started =
      tabula({"tournament", "start", "--url", url, "--admin-token", admin_token, "ck", "--json"});
  ASSERT_EQ(started.exit_code, 0) << started.err;
  EXPECT_EQ(json::parse(started.out)["status"], "running");

  json status;
  for (int i = 0; i < 600; ++i) {
    const auto polled = tabula({"tournament", "status", "--url", url, "ck", "--json"});
    ASSERT_EQ(polled.exit_code, 0) << polled.err;
    status = json::parse(polled.out);
    if (status["status"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(status["status"], "finished") << status.dump(1);

  const auto standings = tabula({"tournament", "standings", "--url", url, "ck", "--json"});
  ASSERT_EQ(standings.exit_code, 0) << standings.err;
  const json table = json::parse(standings.out);
  EXPECT_EQ(table["tournament"], "ck");
  EXPECT_EQ(table["games_played"], 2);
  EXPECT_EQ(table["standings"], status["standings"]);
  EXPECT_EQ(table["pairs"].size(), 1u);
  // An anchor fixes one rating and moves the other by the same difference.
  const auto anchored =
      tabula({"tournament", "standings", "--url", url, "ck", "--json", "--anchor", "ann=1500"});
  ASSERT_EQ(anchored.exit_code, 0) << anchored.err;
  const json fixed = json::parse(anchored.out);
  std::map<std::string, double> centred, moved;
  for (const json& row : table["standings"]) centred[row["name"]] = row["rating"];
  for (const json& row : fixed["standings"]) {
    moved[row["name"]] = row["rating"];
    if (row["name"] == "ann") {
      EXPECT_EQ(row["rating_error"], 0.0);
    }
  }
  EXPECT_NEAR(moved["ann"], 1500, 1e-6);
  EXPECT_NEAR(moved["bob"] - moved["ann"], centred["bob"] - centred["ann"], 1e-6);
  EXPECT_EQ(tabula({"tournament", "standings", "--url", url, "ck", "--anchor", "zed=1"}).exit_code,
            2);

  // PDN: the reader replays every move from the FEN tag under the rules.
  const auto pdn = tabula({"tournament", "export", "--url", url, "ck", "--format", "pdn"});
  ASSERT_EQ(pdn.exit_code, 0) << pdn.err;
  const auto json_export = tabula({"tournament", "export", "--url", url, "ck", "--format", "json"});
  ASSERT_EQ(json_export.exit_code, 0) << json_export.err;
  const json exported = json::parse(json_export.out);
  const checkers::Checkers rules;
  auto games = checkers::read_pdn(rules, pdn.out);
  ASSERT_TRUE(games.ok()) << games.error() << "\n" << pdn.out;
  ASSERT_EQ(games->size(), 2u);
  for (std::size_t i = 0; i < games->size(); ++i) {
    const auto& game = (*games)[i];
    const json& record = exported["games"][i];
    EXPECT_EQ(game.start_fen, record["start"]);
    EXPECT_EQ(game.moves.size(), record["moves"].size());
    EXPECT_EQ(game.result, record["result"]);
    ASSERT_NE(game.tag("Termination"), nullptr);
    EXPECT_EQ(*game.tag("Termination"),
              record["reason"].is_null() ? "normal" : record["reason"].get<std::string>());
    EXPECT_EQ(*game.tag("Black"), record["players"][0]);
    EXPECT_EQ(*game.tag("Event"), "ck");
    // Dated by the tournament's start: YYYY.MM.DD.
    ASSERT_NE(game.tag("Date"), nullptr);
    EXPECT_EQ(game.tag("Date")->size(), 10u);
    EXPECT_EQ(game.tag("Date")->find('?'), std::string::npos) << *game.tag("Date");
    ASSERT_NE(game.tag("Opening"), nullptr);
    EXPECT_EQ(*game.tag("Opening"), record["opening"]);
  }
  const auto csv = tabula({"tournament", "export", "--url", url, "ck", "--format", "csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 3) << csv.out;
  EXPECT_EQ(csv.out.rfind("tournament,round,", 0), 0u) << csv.out;

  const auto list = tabula({"tournament", "list", "--url", url, "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(json::parse(list.out)[0]["name"], "ck");
}

}  // namespace
}  // namespace tabula
