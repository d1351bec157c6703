// Bot tournaments as a user runs them: `tabula tournament run` with every bot
// its own process on real loopback sockets. The built-in bots are `tabula bot
// run` processes; the misbehaving ones are Python scripts
// (tests/bots/misbehaving_bot.py, Debian's python3-websockets). The ground
// truth is what each bot does: minimax and a Q-table trained to perfect play
// cannot lose at tic-tac-toe, a bot that never answers can only lose on time,
// one that sends taken cells only by illegal_move, one that leaves only by
// disconnect, and one that leaves and comes back within the grace period is
// not forfeited.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using nlohmann::json;
using testing::run_process;
using testing::tabula_binary;

const std::string kMisbehaving = TABULA_SOURCE_DIR "/tests/bots/misbehaving_bot.py";

std::string read_file(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// A tic-tac-toe Q-table trained from an empty start: 50,000 self-play episodes
// reach perfect play (engine/training_test.cc asserts it).
void train_model(const std::string& db) {
  const auto trained = run_process(tabula_binary(), {"train", "--game", "tictactoe", "--model",
                                                     "qtable", "--episodes", "50000", "--db", db});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
}

// Who lost a finished game of the export, or "" for a draw.
std::string loser(const json& game) {
  if (game["status"] != "win") return "";
  return game["players"][1 - game["winner"].get<int>()];
}

TEST(TournamentRun, MisbehavingBotsLoseByTheirOwnFaultAndTheRoundRobinFinishes) {
  testing::ScratchDir dir("tabula-tournament-bots-");
  train_model(dir.file("models.db"));
  if (HasFatalFailure()) return;
  const std::string returner_log = dir.file("returner.log");
  const auto run =
      run_process(tabula_binary(), {"tournament",
                                    "run",
                                    "--game",
                                    "tictactoe",
                                    "--format",
                                    "round_robin",
                                    "--builtin",
                                    "random,minimax,model:qtable",
                                    "--models",
                                    dir.file("models.db"),
                                    "--bot",
                                    "silent=" + kMisbehaving + " silent",
                                    "--bot",
                                    "cheat=" + kMisbehaving + " illegal",
                                    "--bot",
                                    "deserter=" + kMisbehaving + " desert",
                                    "--bot",
                                    "returner=" + kMisbehaving + " return " + returner_log,
                                    "--games-per-pair",
                                    "2",
                                    "--move-time-ms",
                                    "500",
                                    "--disconnect-grace",
                                    "1",
                                    "--concurrency",
                                    "8",
                                    "--db",
                                    dir.file("t.db"),
                                    "--export",
                                    dir.file("games.json"),
                                    "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;

  // standings --json's shape, exactly (issue 12).
  const json standings = json::parse(run.out);
  std::set<std::string> keys;
  for (const auto& [key, value] : standings.items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"tournament", "game", "format", "status", "games_played",
                                         "standings", "pairs", "reasons"}));
  EXPECT_EQ(standings["status"], "finished");
  EXPECT_EQ(standings["games_played"], 42);  // 21 pairs, 2 games each
  ASSERT_EQ(standings["standings"].size(), 7u);
  for (const json& row : standings["standings"]) {
    std::set<std::string> row_keys;
    for (const auto& [key, value] : row.items()) row_keys.insert(key);
    EXPECT_EQ(row_keys, (std::set<std::string>{"rank", "name", "games", "wins", "draws", "losses",
                                               "points", "rating", "rating_error"}));
    EXPECT_EQ(row["games"], 12) << row;
  }
  EXPECT_EQ(standings["pairs"].size(), 21u);
  EXPECT_EQ(standings["pairs"][0].size(), 8u);

  const json exported = json::parse(read_file(dir.file("games.json")));
  ASSERT_EQ(exported["games"].size(), 42u);
  // What each bot's misbehaviour may cost it; the others lose only on the board.
  const std::map<std::string, std::string> fault = {
      {"silent", "timeout"}, {"cheat", "illegal_move"}, {"deserter", "disconnect"}};
  std::map<std::string, int> losses, games_of;
  std::map<std::string, json> by_id;
  for (const json& game : exported["games"]) {
    ASSERT_TRUE(game["status"] == "win" || game["status"] == "draw") << game;
    by_id[game["game_id"]] = game;
    const std::string first = game["players"][0], second = game["players"][1];
    ++games_of[first];
    ++games_of[second];
    const std::string lost = loser(game);
    if (lost.empty()) continue;
    ++losses[lost];
    const std::string reason = game["reason"].is_null() ? "" : game["reason"].get<std::string>();
    const auto expected = fault.find(lost);
    EXPECT_EQ(reason, expected == fault.end() ? "" : expected->second) << lost << " lost " << game;
    // Against a bot that plays by the rules, a misbehaving bot always loses.
    const std::string other = lost == first ? second : first;
    if (fault.count(first) != fault.count(second)) {
      EXPECT_TRUE(fault.count(lost)) << other << " lost to a misbehaving bot: " << game;
    }
  }
  // Minimax and the learned model never lose.
  EXPECT_EQ(losses["minimax"], 0);
  EXPECT_EQ(losses["qtable"], 0);
  // Each misbehaving bot loses all its games against the four that play, and
  // draws none.
  for (const auto& [name, reason] : fault) {
    EXPECT_GE(losses[name], 8) << name;
    EXPECT_EQ(standings["reasons"].value(reason, 0) >= 8, true) << reason;
  }
  for (const json& row : standings["standings"]) {
    if (fault.count(row["name"])) {
      EXPECT_EQ(row["draws"], 0) << row;
    }
  }

  // The one that came back played on in the game it left.
  std::istringstream log(read_file(returner_log));
  std::string word, game_id;
  std::size_t ply = 0;
  ASSERT_TRUE(log >> word >> game_id >> ply) << "the returner never left";
  EXPECT_EQ(word, "left");
  std::string back;
  ASSERT_TRUE(log >> back);
  EXPECT_EQ(back, "back");
  ASSERT_TRUE(by_id.count(game_id)) << game_id;
  const json& left_game = by_id[game_id];
  ASSERT_GT(left_game["moves"].size(), ply) << "no move after it came back: " << left_game;
  EXPECT_NE(left_game["reason"], "disconnect") << left_game;
  EXPECT_EQ(games_of["returner"], 12);
}

// The example bots of clients/bots/ (Python and C++) play tournament games of
// both games to the end, by the rules and in time.
TEST(TournamentRun, TheExampleBotsPlayTicTacToeAndCheckers) {
  testing::ScratchDir dir("tabula-tournament-bots-");
  for (const std::string game : {"tictactoe", "checkers"}) {
    const auto run =
        run_process(tabula_binary(),
                    {"tournament", "run", "--game", game, "--bot",
                     "python=" TABULA_SOURCE_DIR "/clients/bots/example_bot.py", "--bot",
                     "cpp=" EXAMPLE_BOT, "--builtin", "random", "--games-per-pair", "2",
                     "--move-time-ms", "1000", "--json", "--export", dir.file(game + ".json")});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const json standings = json::parse(run.out);
    EXPECT_EQ(standings["status"], "finished");
    EXPECT_EQ(standings["games_played"], 6) << game;
    for (const auto& [reason, count] : standings["reasons"].items()) {
      EXPECT_TRUE(reason == "null" || reason == "forty_move" || reason == "repetition")
          << game << ": " << count << " games ended by " << reason;
    }
    for (const json& row : standings["standings"]) EXPECT_EQ(row["games"], 4) << row;
    const json exported = json::parse(read_file(dir.file(game + ".json")));
    for (const json& game_record : exported["games"]) {
      EXPECT_GT(game_record["moves"].size(), 4u) << game_record;
    }
  }
}

// Ctrl-C on `tournament run` stops every bot process and the run's server, and
// says where the tournament is kept: no bot is left running.
TEST(TournamentRun, CtrlCStopsEveryBotProcess) {
  testing::ScratchDir dir("tabula-tournament-bots-");
  const std::string db = dir.file("t.db");
  std::vector<std::string> args = {tabula_binary(), "tournament", "run", "--game",
                                   "tictactoe",     "--db",       db,    "--move-time-ms",
                                   "30000"};
  for (const std::string name : {"a", "b"}) {
    // sh -c runs the command: $$ is the shell, which exec turns into the bot.
    args.insert(args.end(), {"--bot", name + "=echo $$ > " + dir.file(name + ".pid") + "; exec " +
                                          kMisbehaving + " silent"});
  }
  const std::string err = dir.file("err.txt");
  const pid_t run = fork();
  ASSERT_GE(run, 0);
  if (run == 0) {
    const int out = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, STDERR_FILENO);
    dup2(out, STDOUT_FILENO);
    std::vector<char*> argv;
    for (auto& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  // Both bots have started and the tournament is under way (the silent bots
  // never end a game: 30 s a move).
  std::vector<pid_t> bots;
  for (int i = 0; i < 200 && bots.size() < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    bots.clear();
    for (const std::string name : {"a", "b"}) {
      const std::string text = read_file(dir.file(name + ".pid"));
      if (!text.empty()) bots.push_back(std::stoi(text));
    }
  }
  ASSERT_EQ(bots.size(), 2u) << read_file(err);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(run, SIGINT);
  int status = 0;
  pid_t done = 0;
  for (int i = 0; i < 200 && done == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = waitpid(run, &status, WNOHANG);
  }
  if (done == 0) kill(run, SIGKILL);
  ASSERT_EQ(done, run) << "tournament run did not stop within 10 s of SIGINT";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(read_file(err).find("interrupted"), std::string::npos) << read_file(err);
  for (const pid_t bot : bots) {
    bool gone = false;
    for (int i = 0; i < 60 && !gone; ++i) {
      gone = kill(bot, 0) != 0;
      if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_TRUE(gone) << "bot process " << bot << " still runs";
    if (!gone) kill(bot, SIGKILL);
  }
}

}  // namespace
}  // namespace tabula
