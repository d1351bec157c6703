// The checkers endgame database against ground truth that does not come from
// it: the position counts of Schaeffer et al., "Checkers Is Solved" (Science
// 2007, Table 1), hand-worked positions, known results of king endings, and a
// forward search over the board rules (endgame_test_solver.h) on random
// positions of every signature up to 4 pieces (endgame_slow_test.cc: 10,000 of
// each). GoogleTest's discovery runs each test in a process of its own, so the
// tests use the 3-piece database (built in 0.4 s) where they can.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "engine/rng.h"
#include "games/checkers/endgame_build.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/endgame_index.h"
#include "games/checkers/endgame_test_check.h"
#include "games/checkers/notation.h"
#include "tests/scratch_dir.h"

namespace tabula::checkers {
namespace {

using testing::check_against_forward_search;
using testing::database;

TEST(CheckersEndgameIndex, PositionCountsMatchSchaefferTable1) {
  EXPECT_EQ(positions_with_pieces(1), 120u);
  EXPECT_EQ(positions_with_pieces(2), 6'972u);
  EXPECT_EQ(positions_with_pieces(3), 261'224u);
  EXPECT_EQ(positions_with_pieces(4), 7'092'774u);
  EXPECT_EQ(positions_with_pieces(5), 148'688'232u);
}

// A placement is legal for the database: the masks are disjoint, men stand
// off their crowning rows, and the material is the signature's.
void expect_valid(const Board& b, const Signature& s, std::uint64_t i) {
  ASSERT_EQ(b.black & b.white, 0u) << to_string(s) << " #" << i;
  ASSERT_EQ(b.kings & ~(b.black | b.white), 0u) << to_string(s) << " #" << i;
  ASSERT_EQ(b.black & ~b.kings & crown_row(kBlack), 0u) << to_string(s) << " #" << i;
  ASSERT_EQ(b.white & ~b.kings & crown_row(kWhite), 0u) << to_string(s) << " #" << i;
  ASSERT_EQ(signature_of(b), s) << to_string(s) << " #" << i;
  ASSERT_EQ(b.side, kBlack);
}

TEST(CheckersEndgameIndex, EveryIndexUpTo3PiecesIsALegalPlacementAndRanksBack) {
  for (const Signature& s : signatures_up_to(3)) {
    const SignatureIndex index(s);
    std::set<std::tuple<Mask, Mask, Mask>> seen;
    for (std::uint64_t i = 0; i < index.size(); ++i) {
      const Board b = index.board(i);
      expect_valid(b, s, i);
      ASSERT_EQ(index.index(b), i) << to_string(s);
      seen.insert({b.black, b.white, b.kings});
    }
    EXPECT_EQ(seen.size(), index.size()) << to_string(s);
  }
}

TEST(CheckersEndgameIndex, RandomIndicesOf4And5PiecesRankBack) {
  Rng rng(13);
  for (const Signature& s : signatures_up_to(5)) {
    if (s.pieces() < 4) continue;
    const SignatureIndex index(s);
    for (int n = 0; n < 500; ++n) {
      const std::uint64_t i = rng.next() % index.size();
      const Board b = index.board(i);
      expect_valid(b, s, i);
      ASSERT_EQ(index.index(b), i) << to_string(s);
    }
    expect_valid(index.board(index.size() - 1), s, index.size() - 1);
  }
}

TEST(CheckersEndgameNotation, ExamplesParse) {
  EXPECT_EQ(*parse_signature("2K1K"), (Signature{0, 2, 0, 1}));
  EXPECT_EQ(*parse_signature("1K1M1K"), (Signature{1, 1, 0, 1}));
  EXPECT_EQ(*parse_signature("1K1M1M"), (Signature{1, 1, 1, 0}));
  EXPECT_EQ(*parse_signature("1K1M1K1M"), (Signature{1, 1, 1, 1}));
  EXPECT_FALSE(parse_signature("1K1M1M1K").ok());  // kings first on each side
  EXPECT_EQ(*parse_signature("2M1K"), (Signature{2, 0, 0, 1}));
  EXPECT_EQ(*parse_signature("1K1M"), (Signature{0, 1, 1, 0}));
  EXPECT_EQ(*parse_signature("3K0"), (Signature{0, 3, 0, 0}));
  EXPECT_EQ(*parse_signature("2k1k"), (Signature{0, 2, 0, 1}));
}

TEST(CheckersEndgameNotation, EverySignatureUpTo6PiecesPrintsAndParsesBack) {
  for (const Signature& s : signatures_up_to(6)) {
    auto back = parse_signature(to_string(s));
    ASSERT_TRUE(back.ok()) << to_string(s) << ": " << back.error();
    EXPECT_EQ(*back, s) << to_string(s);
  }
}

TEST(CheckersEndgameNotation, BadSignaturesAreErrorsThatSayHowToWriteOne) {
  for (const char* bad :
       {"", "2K", "K1K", "1K1K1K", "1M1K1K", "0K1K", "2X1K", "1K 1K", "00", "123K1K", "13K1K"}) {
    auto s = parse_signature(bad);
    ASSERT_FALSE(s.ok()) << bad;
    const std::string quoted = std::string("'").append(bad).append("'");
    EXPECT_NE(s.error().find(quoted), std::string::npos) << s.error();
  }
  EXPECT_NE(parse_signature("1K1K1K").error().find("2K1K"), std::string::npos);
}

TEST(CheckersEndgameNotation, PiecesUpToNListsTheTwoSidedSignatures) {
  auto three = parse_signatures("pieces<=3");
  ASSERT_TRUE(three.ok());
  // 1 against 1: 2 x 2 kinds; 2 against 1 and 1 against 2: 3 x 2 each.
  EXPECT_EQ(three->size(), 16u);
  for (const Signature& s : *three) {
    EXPECT_GT(s.black_men + s.black_kings, 0);
    EXPECT_GT(s.white_men + s.white_kings, 0);
  }
  auto listed = parse_signatures("2K1K,1K1K,2K1K");
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(*listed, (std::vector<Signature>{{0, 1, 0, 1}, {0, 2, 0, 1}}));
  EXPECT_FALSE(parse_signatures("pieces<=7").ok());
  EXPECT_FALSE(parse_signatures("pieces<=").ok());
  EXPECT_FALSE(parse_signatures("2K1K,").ok());
}

std::optional<EndgameValue> probe_fen(const char* fen) {
  auto board = parse_fen(fen);
  EXPECT_TRUE(board.ok()) << fen;
  return database(3).probe(*board);
}

// White's king in the single corner, Black's king two squares up its one
// diagonal, White to move:
//   ...
//      .  B  .  .      22: Black's king
//   .  .  .  .
//   W  .  .  .         29: White's king; its only move 29-25 is taken 22x29
TEST(CheckersEndgameDb, AKingInTheSingleCornerIsLostInTwoPlies) {
  EXPECT_EQ(probe_fen("W:WK29:BK22"), (EndgameValue{EndgameOutcome::kLoss, 2}));
}

TEST(CheckersEndgameDb, APlayerWithoutAMoveHasLostAndOneWithoutPiecesToo) {
  // Black's man on 25 is blocked by its own king on 29 and White's king on 30
  // (a jump over 30 would leave the board), and the king on 29 has only 25.
  EXPECT_EQ(probe_fen("B:WK30:B25,K29"), (EndgameValue{EndgameOutcome::kLoss, 0}));
  EXPECT_EQ(probe_fen("W:W:BK5"), (EndgameValue{EndgameOutcome::kLoss, 0}));
  // Black to move against no piece: any move leaves White without one.
  EXPECT_EQ(probe_fen("B:W:BK5"), (EndgameValue{EndgameOutcome::kWin, 1}));
}

TEST(CheckersEndgameDb, OutsideTheDatabaseIsNoValue) {
  EXPECT_FALSE(probe_fen("B:W21,22:B1,2").has_value());  // 4 pieces, the database has 3
  EXPECT_FALSE(database(3).probe(Board{0, 0, 0, kBlack}).has_value());
}

// Known results: with kings only, two against one never lose with the two to
// move, and one king against one is not always a draw.
TEST(CheckersEndgameDb, TwoKingsAgainstOneToMoveNeverLose) {
  const SignatureIndex index({0, 2, 0, 1});
  int wins = 0;
  for (std::uint64_t i = 0; i < index.size(); ++i) {
    const auto v = database(3).probe(index.board(i));
    ASSERT_TRUE(v.has_value());
    ASSERT_NE(v->outcome, EndgameOutcome::kLoss) << board_to_fen(index.board(i));
    wins += v->outcome == EndgameOutcome::kWin;
  }
  EXPECT_GT(wins, static_cast<int>(index.size()) * 9 / 10);
}

TEST(CheckersEndgameDb, OneKingAgainstOneIsNotAlwaysADraw) {
  const SignatureIndex index({0, 1, 0, 1});
  std::map<EndgameOutcome, int> seen;
  for (std::uint64_t i = 0; i < index.size(); ++i)
    seen[database(3).probe(index.board(i))->outcome]++;
  EXPECT_GT(seen[EndgameOutcome::kDraw], 0);
  EXPECT_GT(seen[EndgameOutcome::kWin], 0);
  EXPECT_GT(seen[EndgameOutcome::kLoss], 0);
}

TEST(CheckersEndgameDb, ValuesAreConsistentWithEveryMove) {
  // The negamax equations themselves, on every position of up to 3 pieces.
  for (const Signature& s : signatures_up_to(3)) {
    const SignatureIndex index(s);
    for (std::uint64_t i = 0; i < index.size(); ++i) {
      for (const Board& b : {index.board(i), flip(index.board(i))}) {
        const EndgameValue v = *database(3).probe(b);
        MoveBuffer moves;
        generate_moves(b, moves);
        EndgameValue best{EndgameOutcome::kLoss, 0};
        for (int m = 0; m < moves.size; ++m) {
          const EndgameValue after = database(3).after_move(b, moves.moves[m]);
          const auto rank = [](const EndgameValue& x) {
            return x.outcome == EndgameOutcome::kWin    ? 1000 - x.plies
                   : x.outcome == EndgameOutcome::kLoss ? -1000 + x.plies
                                                        : 0;
          };
          if (m == 0 || rank(after) > rank(best)) best = after;
        }
        ASSERT_EQ(v, best) << board_to_fen(b);
      }
    }
  }
}

TEST(CheckersEndgameDb, BestMovesKeepTheValueAndDistance) {
  auto board = parse_fen("B:WK29:BK22");
  ASSERT_TRUE(board.ok());
  const EndgameValue v = *database(3).probe(*board);
  const auto best = database(3).best_moves(*board);
  ASSERT_FALSE(best.empty());
  for (const NativeMove& m : best) EXPECT_EQ(database(3).after_move(*board, m), v);
  // 22-25 loses the king at once.
  for (const NativeMove& m : best) EXPECT_NE(move_text(m, false), "22-25");
}

TEST(CheckersEndgameDb, ForwardSearchProvesRandomPositionsUpTo3Pieces) {
  // Both sides to move, draws checked to 11 plies; endgame_slow_test.cc runs
  // 10,000 of each signature up to 4 pieces.
  check_against_forward_search(database(3), 1, 3, 400, 11);
}

TEST(CheckersEndgameDb, ForwardSearchProvesRandomPositionsOf4Pieces) {
  check_against_forward_search(database(4), 4, 4, 16, 9);
}

// --- building ---

std::vector<SolvedSignature> solve(int pieces, int threads = 1) {
  EndgameBuildOptions options;
  options.max_pieces = pieces;
  options.threads = threads;
  auto solved = build_endgame(options);
  EXPECT_TRUE(solved.ok()) << solved.error();
  return solved.ok() ? std::move(solved).value() : std::vector<SolvedSignature>{};
}

TEST(CheckersEndgameBuild, TwoThreadsBuildWhatOneBuilds) {
  const auto a = solve(3), b = solve(3, 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t n = 0; n < a.size(); ++n) EXPECT_EQ(a[n].codes, b[n].codes);
}

TEST(CheckersEndgameBuild, AStoppedBuildResumesFromItsFinishedSignatures) {
  tabula::testing::ScratchDir dir("endgame_resume");
  std::atomic<bool> stop{false};
  EndgameBuildOptions options;
  options.max_pieces = 3;
  options.parts_dir = dir.file("parts");
  options.stop = &stop;
  int tasks = 0;
  options.progress = [&](const EndgameBuildProgress&) {
    if (++tasks == 5) stop = true;
  };
  auto stopped = build_endgame(options);
  ASSERT_FALSE(stopped.ok());
  EXPECT_NE(stopped.error().find("stopped"), std::string::npos) << stopped.error();

  stop = false;
  int resumed = -1;
  options.progress = [&](const EndgameBuildProgress& p) {
    if (resumed < 0) resumed = p.resumed;
  };
  auto finished = build_endgame(options);
  ASSERT_TRUE(finished.ok()) << finished.error();
  EXPECT_GE(resumed, 5);
  const auto expected = solve(3);
  for (std::size_t n = 0; n < expected.size(); ++n)
    EXPECT_EQ((*finished)[n].codes, expected[n].codes);
}

TEST(CheckersEndgameBuild, ABadPartFileIsAnErrorNamingIt) {
  tabula::testing::ScratchDir dir("endgame_bad_part");
  std::filesystem::create_directories(dir.file("parts"));
  std::ofstream(dir.file("parts/1K1K.part")) << "not a part";
  EndgameBuildOptions options;
  options.max_pieces = 2;
  options.parts_dir = dir.file("parts");
  auto built = build_endgame(options);
  ASSERT_FALSE(built.ok());
  EXPECT_NE(built.error().find("1K1K.part"), std::string::npos) << built.error();
}

// --- the file ---

// Every position of up to 3 pieces (a stride through them: 3,800 positions)
// probes in `db` as in the database built in memory.
void expect_probes_like_the_build(const EndgameDb& db) {
  for (const Signature& s : signatures_up_to(3)) {
    const SignatureIndex index(s);
    for (std::uint64_t i = 0; i < index.size(); i += 7)
      ASSERT_EQ(db.probe(index.board(i)), database(3).probe(index.board(i))) << to_string(s) << i;
  }
}

TEST(CheckersEndgameFile, AWrittenFileProbesLikeTheBuild) {
  tabula::testing::ScratchDir dir("endgame_file");
  const std::string path = dir.file(endgame_file_name(3));
  auto bytes = write_endgame_file(path, solve(3), 3);
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  EXPECT_EQ(*bytes, std::filesystem::file_size(path));
  auto db = EndgameDb::open(path);
  ASSERT_TRUE(db.ok()) << db.error();
  EXPECT_EQ((*db)->max_pieces(), 3);
  EXPECT_EQ((*db)->format(), EndgameFormat::kCompressed);
  auto in_dir = EndgameDb::open_in(dir.file(""));
  ASSERT_TRUE(in_dir.ok() && *in_dir);
  expect_probes_like_the_build(**db);
  auto verified = (*db)->verify();
  ASSERT_TRUE(verified.ok()) << verified.error();
  EXPECT_EQ(*verified, 268'316u);  // every position up to 3 pieces (Schaeffer et al.)
}

// The searches of one process share a file's mapping and cache while it is
// open; a file rebuilt in place is read afresh.
TEST(CheckersEndgameFile, OpeningADirectoryTwiceSharesTheDatabaseUntilTheFileChanges) {
  tabula::testing::ScratchDir dir("endgame_shared");
  const std::string path = dir.file(endgame_file_name(3));
  const auto solved = solve(3);
  ASSERT_TRUE(write_endgame_file(path, solved, 3).ok());
  auto first = EndgameDb::open_in(dir.file(""));
  auto second = EndgameDb::open_in(dir.file(""));
  ASSERT_TRUE(first.ok() && *first && second.ok() && *second);
  EXPECT_EQ(first->get(), second->get());
  ASSERT_TRUE(write_endgame_file(path, solved, 3, {.block_positions = 1000}).ok());
  auto rebuilt = EndgameDb::open_in(dir.file(""));
  ASSERT_TRUE(rebuilt.ok() && *rebuilt);
  EXPECT_NE(rebuilt->get(), first->get());
  expect_probes_like_the_build(**rebuilt);
  expect_probes_like_the_build(**first);  // the old one still reads its own mapping
}

TEST(CheckersEndgameFile, TheCompressedFileIsSmallerThanAQuarterOfThePackedOne) {
  const auto solved = solve(3);
  const auto packed = endgame_image(solved, 3, {.format = EndgameFormat::kPacked});
  const auto compressed = endgame_image(solved, 3);
  EXPECT_LT(compressed.size() * 4, packed.size()) << compressed.size() << " " << packed.size();
}

// Blocks of 7 positions straddle nothing (each signature starts a block) but
// leave most signatures a short last block; a cache of one block a shard (64
// of about 38,000 blocks) evicts at nearly every probe. Neither changes a value.
TEST(CheckersEndgameFile, ShortBlocksAndATinyCacheProbeTheSame) {
  tabula::testing::ScratchDir dir("endgame_blocks");
  const std::string path = dir.file(endgame_file_name(3));
  auto bytes = write_endgame_file(path, solve(3), 3, {.level = 1, .block_positions = 7});
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  auto db = EndgameDb::open(path, 7);
  ASSERT_TRUE(db.ok()) << db.error();
  expect_probes_like_the_build(**db);
}

TEST(CheckersEndgameFile, AnOldPackedFileStillOpensAndProbes) {
  tabula::testing::ScratchDir dir("endgame_packed");
  const std::string path = dir.file(endgame_file_name(3));
  auto bytes = write_endgame_file(path, solve(3), 3, {.format = EndgameFormat::kPacked});
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  auto db = EndgameDb::open(path);
  ASSERT_TRUE(db.ok()) << db.error();
  EXPECT_EQ((*db)->format(), EndgameFormat::kPacked);
  expect_probes_like_the_build(**db);
}

std::string write_bytes(const tabula::testing::ScratchDir& dir, const std::string& name,
                        const std::vector<std::uint8_t>& bytes) {
  const std::string path = dir.file(name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<long>(bytes.size()));
  return path;
}

void expect_open_error(const std::string& path, const std::string& what) {
  auto db = EndgameDb::open(path);
  ASSERT_FALSE(db.ok()) << path;
  EXPECT_NE(db.error().find(path), std::string::npos) << db.error();
  EXPECT_NE(db.error().find(what), std::string::npos) << db.error();
}

TEST(CheckersEndgameFile, BadFilesAreErrorsNamingTheFileAndTheProblem) {
  tabula::testing::ScratchDir dir("endgame_bad_file");
  const auto write = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
    return write_bytes(dir, name, bytes);
  };
  expect_open_error(dir.file("missing.edb"), "cannot open");
  expect_open_error(write("empty.edb", {}), "too short");
  std::vector<std::uint8_t> text(100, 'x');
  expect_open_error(write("text.edb", text), "not a Tabula endgame database");
  for (const EndgameFormat format : {EndgameFormat::kPacked, EndgameFormat::kCompressed}) {
    const std::vector<std::uint8_t> image = endgame_image(solve(2), 2, {.format = format});
    std::vector<std::uint8_t> truncated(image.begin(), image.begin() + image.size() / 2);
    expect_open_error(write("truncated.edb", truncated), "truncated");
    std::vector<std::uint8_t> future = image;
    future[8] = 3;
    expect_open_error(write("future.edb", future), "format version 3");
  }
  // The first distance of the last signature of a packed file, one ply off: a
  // draw with plies, or a win or loss of the wrong parity.
  const std::vector<std::uint8_t> image =
      endgame_image(solve(2), 2, {.format = EndgameFormat::kPacked});
  const std::size_t last_entry = 24 + 32 * (signatures_up_to(2).size() - 1);
  std::size_t distances = 0;
  for (int b = 0; b < 8; ++b) distances |= std::size_t{image[last_entry + 24 + b]} << (8 * b);
  std::vector<std::uint8_t> bad_value = image;
  bad_value[distances] ^= 1;
  expect_open_error(write("bad_value.edb", bad_value), "impossible value");
}

// A compressed file is checked block by block as it is read: a damaged block
// leaves its positions without a value (the search goes on without them) and
// every other block's values as they were; verify() names it.
TEST(CheckersEndgameFile, ADamagedBlockIsNamedAndLosesOnlyItsPositions) {
  tabula::testing::ScratchDir dir("endgame_damaged");
  constexpr std::uint32_t kBlock = 1000;  // the last signature (3M0, 3,276 positions): 4 blocks
  std::vector<std::uint8_t> image = endgame_image(solve(3), 3, {.block_positions = kBlock});
  // The last block (the last signature's, 3 pieces) ends the file: damage its middle.
  const Signature last = signatures_up_to(3).back();
  const std::size_t blocks = 24 + 32 * signatures_up_to(3).size();
  std::uint64_t block_count = 0;
  for (const Signature& s : signatures_up_to(3))
    block_count += (SignatureIndex(s).size() + kBlock - 1) / kBlock;
  std::size_t last_start = 0;
  for (int b = 0; b < 8; ++b)
    last_start |= std::size_t{image[blocks + 8 * (block_count - 1) + b]} << (8 * b);
  image[(last_start + image.size()) / 2] ^= 0x5A;
  const std::string path = write_bytes(dir, "damaged.edb", image);

  auto db = EndgameDb::open(path);
  ASSERT_TRUE(db.ok()) << db.error();  // the header and the block table are sound
  auto verified = (*db)->verify();
  ASSERT_FALSE(verified.ok());
  EXPECT_NE(verified.error().find(path), std::string::npos) << verified.error();
  const std::uint64_t last_blocks = (SignatureIndex(last).size() + kBlock - 1) / kBlock;
  EXPECT_NE(verified.error().find("signature " + to_string(last) + " block " +
                                  std::to_string(last_blocks - 1) + " is damaged"),
            std::string::npos)
      << verified.error();

  const SignatureIndex index(last);
  const Board damaged = index.board(index.size() - 1);
  EXPECT_FALSE((*db)->probe(damaged).has_value());
  const Board sound = index.board(0);  // the signature's first block
  ASSERT_GT(index.size(), kBlock);
  EXPECT_EQ((*db)->probe(sound), database(3).probe(sound));
  for (const Signature& s : signatures_up_to(2)) {
    const SignatureIndex two(s);
    for (std::uint64_t i = 0; i < two.size(); i += 5)
      ASSERT_EQ((*db)->probe(two.board(i)), database(3).probe(two.board(i)));
  }
}

}  // namespace
}  // namespace tabula::checkers
