// The web client (clients/web/) in Debian's headless Chromium, driven by npm's
// playwright-core (tests/browser/*.mjs), against the real `tabula serve` on a
// free loopback port: a whole checkers game against the AI by clicks (and an
// endgame from a position, answered from the endgame database), two
// players by a shared link with a spectator, a server restart under a game, the
// training page, and a bot tournament followed live on the tournaments page.
// The PDN files the page downloads are read back with the C++ PDN reader, which
// replays every move against the rules. The page's click logic is also checked
// in Node against the C++ move generator on random positions.
// Screenshots of each page go to build/browser-screenshots/.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/rng.h"
#include "games/checkers/checkers.h"
#include "games/checkers/notation.h"
#include "games/checkers/pdn.h"
#include "tests/browser_env.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using checkers::Checkers;

// Runs tests/browser/SCRIPT with name=value arguments; its output.
testing::ProcessResult run_script(const std::string& script, std::vector<std::string> args) {
  args.insert(args.begin(), testing::browser_dir() + "/" + script);
  return testing::run_process("/usr/bin/env", [&] {
    std::vector<std::string> all{"node"};
    all.insert(all.end(), args.begin(), args.end());
    return all;
  }());
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The one game of a PDN file, replayed by the C++ reader (which checks every
// move against the rules), and the state it ends in.
struct ReadGame {
  checkers::PdnGame pdn;
  Checkers::State end;
};

ReadGame read_game(const std::string& path) {
  const Checkers game;
  auto games = checkers::read_pdn(game, read_text(path));
  EXPECT_TRUE(games.ok()) << games.error() << "\n" << read_text(path);
  if (!games.ok() || games->size() != 1) return {};
  ReadGame read{(*games)[0], game.initial_state()};
  Rng rng(1);
  for (Move move : read.pdn.moves) game.apply(read.end, move, rng);
  return read;
}

class WebClient : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto ready = testing::ensure_playwright();
    ASSERT_TRUE(ready.empty()) << ready;
  }
  const std::string binary_ = "binary=" + testing::tabula_binary();
  const std::string shots_ = "shots=" TABULA_SCREENSHOT_DIR;
};

TEST_F(WebClient, AWholeCheckersGameAgainstTheAiByClicks) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const std::string pdn = scratch.file("game.pdn");
  const auto out = run_script(
      "checkers_ai.mjs", {binary_, shots_, "pdn=" + pdn, "endgame=" + scratch.file("endgame")});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("checkers vs AI: ok"), std::string::npos) << out.out << out.err;
  // The downloaded PDN is the whole game: legal from the start to an end the
  // rules call, with the result the rules give.
  const ReadGame read = read_game(pdn);
  const Checkers game;
  ASSERT_TRUE(game.is_terminal(read.end)) << read_text(pdn);
  const double black = game.result(read.end, 0);
  EXPECT_EQ(read.pdn.result, black > 0 ? "1-0" : black < 0 ? "0-1" : "1/2-1/2") << read_text(pdn);
  ASSERT_NE(read.pdn.tag("GameType"), nullptr);
  EXPECT_EQ(*read.pdn.tag("GameType"), "21");
  EXPECT_EQ(*read.pdn.tag("White"), "AI");
  EXPECT_EQ(*read.pdn.tag("Black"), "clicker");
  std::cout << out.out;
}

TEST_F(WebClient, TwoPlayersByASharedLinkAndASpectatorSeesEveryMove) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const std::string pdn = scratch.file("game.pdn");
  const auto out = run_script("checkers_friends.mjs", {binary_, shots_, "pdn=" + pdn});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("checkers by a shared link: ok"), std::string::npos) << out.out << out.err;
  // White resigned: the game is legal, unfinished by the rules, and Black's.
  const ReadGame read = read_game(pdn);
  EXPECT_FALSE(Checkers().is_terminal(read.end)) << read_text(pdn);
  EXPECT_EQ(read.pdn.result, "1-0");
  ASSERT_NE(read.pdn.tag("White"), nullptr);
  EXPECT_EQ(*read.pdn.tag("White"), "bob");
  EXPECT_EQ(*read.pdn.tag("Black"), "alice");
  EXPECT_GT(read.pdn.moves.size(), 10u);
  std::cout << out.out;
}

TEST_F(WebClient, ThePageReconnectsAfterARestartAndTheGameGoesOn) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const auto out = run_script("restart.mjs", {binary_, shots_, "db=" + scratch.file("tabula.db")});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("restart: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

TEST_F(WebClient, TheTrainingPageDrawsTheLearningCurveAndTheLobbyOffersTheModel) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const auto out = run_script("training.mjs", {binary_, shots_, "db=" + scratch.file("tabula.db")});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("training page: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

TEST_F(WebClient, TheTrainingPageFollowsARunningTrainingAsTheServerPushesIt) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const auto out =
      run_script("training_live.mjs", {binary_, shots_, "db=" + scratch.file("tabula.db")});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("training live: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

TEST_F(WebClient, ATournamentStartedByTheAdminShowsItsStandingsChangingLive) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const auto out =
      run_script("tournament.mjs", {binary_, shots_, "db=" + scratch.file("tabula.db"),
                                    "bot=" TABULA_SOURCE_DIR "/tests/bots/misbehaving_bot.py"});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("tournament page: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

// The page's words for every game-end reason docs/protocol.md lists (Node only).
TEST_F(WebClient, EveryDocumentedReasonOfAnEndIsSaidInWords) {
  const auto out = run_script("words.mjs", {TABULA_SOURCE_DIR "/docs/protocol.md"});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("end words: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

// A position as a line for checkers_rules.mjs: FEN, the moves as the server
// writes them, the same moves as full paths; "" when it has no capture.
std::string capture_line(const Checkers& game, const Checkers::State& state) {
  Checkers::Moves moves;
  game.legal_moves(state, moves);
  std::string texts, paths;
  bool captures = false;
  for (Move move : moves) {
    const auto native = game.native_move(state, move);
    captures = captures || native.jumps > 0;
    if (!texts.empty()) {
      texts += ' ';
      paths += ' ';
    }
    texts += game.move_to_text(state, move);
    paths += checkers::move_text(native, true);
  }
  return captures ? checkers::board_to_fen(state.board) + "\t" + texts + "\t" + paths + "\n" : "";
}

// The positions with captures of `games` random games.
std::string capture_positions(int games, std::uint64_t seed) {
  const Checkers game;
  Rng rng(seed);
  std::string lines;
  for (int g = 0; g < games; ++g) {
    Checkers::State state = game.initial_state();
    while (!game.is_terminal(state)) {
      lines += capture_line(game, state);
      Checkers::Moves moves;
      game.legal_moves(state, moves);
      game.apply(state,
                 moves[static_cast<int>(rng.below(static_cast<std::uint32_t>(moves.size())))], rng);
    }
  }
  return lines;
}

TEST_F(WebClient, ClicksReachEveryMoveTheGeneratorMakes) {
  const testing::ScratchDir scratch("tabula_web_client_");
  const std::string file = scratch.file("positions.tsv");
  // The kings' loops of checkers_test.cc (two paths with the same captures and
  // end, a loop back over the start square), then random games.
  const Checkers game;
  std::string lines;
  for (const char* fen : {"B:W10,18,19,26,27:BK15", "B:W10,18,19,26,27:BK6"}) {
    auto state = game.parse_state(fen);
    ASSERT_TRUE(state.ok()) << state.error();
    lines += capture_line(game, *state);
  }
  lines += capture_positions(300, 15);
  std::ofstream(file) << lines;
  const auto out = run_script("checkers_rules.mjs", {file});
  ASSERT_EQ(out.exit_code, 0) << out.out << out.err;
  EXPECT_NE(out.out.find("checkers rules: ok"), std::string::npos) << out.out << out.err;
  std::cout << out.out;
}

}  // namespace
}  // namespace tabula
