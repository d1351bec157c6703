// `tabula endgame`: the checkers endgame database (games/checkers/endgame_db.h).
//   build --pieces N [--out FILE] [--threads T]   retrograde analysis of every
//       position of up to N pieces; resumable (finished signatures are kept in
//       FILE.parts/ until the file is written).
//   probe [--fen FEN] [--db FILE|DIR]              values for the side to move.
//   verify [--db FILE|DIR]                         reads every block of the file.
//   compress --db FILE [--out FILE]                rewrites a packed (version 1)
//       file compressed (version 2), as build writes them now.
// Probe lines: `FEN win|draw|loss PLIES` (PLIES 0 for a draw). Read from stdin
// (no --fen), a line that is not a position inside the database prints
// `FEN error: WHY` in its place on stdout, so output lines stay paired with
// input lines, and the command exits 1 at the end; empty lines are skipped.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <thread>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "clients/cli/progress.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/notation.h"

namespace tabula::cli {
namespace {

using checkers::EndgameDb;

double bytes_per_position(std::uint64_t bytes, std::uint64_t positions) {
  return positions ? static_cast<double>(bytes) / static_cast<double>(positions) : 0;
}

void add_level_option(CLI::App& command, int& level) {
  command.add_option("--level", level, "zstd level of the compressed file (1 fast .. 22 small)")
      ->check(CLI::Range(1, 22))
      ->capture_default_str();
}

// The database at `path` (a file, or the largest in a directory), or a usage
// error saying how to make one.
std::shared_ptr<const EndgameDb> open_database(const std::string& path) {
  std::error_code ignored;
  auto db = std::filesystem::is_directory(path, ignored) ? EndgameDb::open_in(path)
                                                         : EndgameDb::open(path);
  if (!db) throw RunError(db.error());
  if (!*db) {
    throw RunError("no endgame database in " + (path.empty() ? endgame_search_dirs_text() : path) +
                   " (build one: tabula endgame build --pieces 4)");
  }
  return *db;
}

std::atomic<bool> g_stop{false};
extern "C" void stop_build(int) {
  g_stop.store(true);
}

void add_build(CLI::App& endgame) {
  struct Options {
    int pieces = 4;
    std::string out;
    int threads = 0;
    int level = checkers::EndgameWriteOptions{}.level;
  };
  auto options = std::make_shared<Options>();
  auto* command = endgame.add_subcommand(
      "build", "Solve every checkers position of up to N pieces (retrograde analysis)");
  add_level_option(*command, options->level);
  command->add_option("--pieces", options->pieces, "Largest number of pieces on the board")
      ->check(CLI::Range(1, 6))
      ->capture_default_str();
  command->add_option("--out", options->out,
                      "Database file (default: " + default_endgame_dir() + "/checkers-N.edb)");
  command->add_option("--threads", options->threads, "Worker threads (0: one per core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  command->callback([options] {
    const std::string path = options->out.empty() ? default_endgame_dir() + "/" +
                                                        checkers::endgame_file_name(options->pieces)
                                                  : options->out;
    checkers::EndgameBuildOptions build;
    build.max_pieces = options->pieces;
    build.threads = options->threads > 0
                        ? options->threads
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::int64_t total = 0;
    for (int pieces = 1; pieces <= options->pieces; ++pieces)
      total += static_cast<std::int64_t>(checkers::positions_with_pieces(pieces));
    Progress progress({.unit = "positions", .total = total, .label = "endgame"});
    if (options->out.empty()) progress.note("endgame: building " + path);
    bool first = true;
    build.progress = [&](const checkers::EndgameBuildProgress& p) {
      if (first && p.resumed > 0) {
        progress.note("continuing: " + std::to_string(p.resumed) + " signatures done in " + path +
                      ".parts/");
      }
      first = false;
      progress.set_detail(std::to_string(p.signatures_done) + "/" +
                          std::to_string(p.signatures_total) + " signatures " + p.last);
      progress.update(static_cast<std::int64_t>(p.positions_done));
    };
    g_stop.store(false);
    build.stop = &g_stop;
    std::signal(SIGINT, stop_build);
    std::signal(SIGTERM, stop_build);
    auto report = checkers::build_endgame_file(path, build, {.level = options->level});
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (report) progress.finish();
    if (!report) {
      if (g_stop.load()) {
        throw RunError("endgame build stopped; the finished signatures are kept in " + path +
                       ".parts/ and the same command continues");
      }
      throw RunError(report.error());
    }
    std::cout << "wrote " << report->path << ": " << options->pieces << " pieces, "
              << report->signatures << " signatures, " << report->positions << " positions, "
              << report->bytes << " bytes (" << std::fixed << std::setprecision(3)
              << bytes_per_position(report->bytes, report->positions) << " a position), "
              << std::setprecision(1) << report->seconds << " s (" << report->compress_seconds
              << " s compressing)"
              << (report->resumed
                      ? " (" + std::to_string(report->resumed) + " signatures from an earlier run)"
                      : "")
              << "\n";
  });
}

// `FEN win|draw|loss PLIES`, or an error naming the FEN.
Result<std::string> probe_line(const EndgameDb& db, const std::string& fen,
                               checkers::Board& board) {
  auto parsed = checkers::parse_fen(fen);
  if (!parsed) return make_error(parsed.error());
  board = *parsed;
  const auto value = db.probe(board);
  if (!value && checkers::signature_of(board).pieces() <= db.max_pieces()) {
    return make_error("position '" + fen + "' lies in a damaged block of " + db.path() +
                      " (tabula endgame verify names it)");
  }
  if (!value) {
    return make_error(
        "position '" + fen + "' has " + std::to_string(checkers::signature_of(board).pieces()) +
        " pieces; the database " + db.path() + " holds 1 to " + std::to_string(db.max_pieces()));
  }
  return fen + " " + checkers::outcome_name(value->outcome) + " " + std::to_string(value->plies);
}

void add_probe(CLI::App& endgame) {
  struct Options {
    std::string fen;
    std::string db = find_endgame_dir();
  };
  auto options = std::make_shared<Options>();
  auto* command = endgame.add_subcommand(
      "probe", "Value of checkers positions for the side to move (FENs from stdin without --fen)");
  command->add_option("--fen", options->fen, "Position in PDN FEN, e.g. W:WK29:BK22");
  command->add_option("--db", options->db, "Database file, or a directory with checkers-N.edb")
      ->capture_default_str();
  command->callback([options] {
    const auto db = open_database(options->db);
    checkers::Board board;
    if (!options->fen.empty()) {
      auto line = probe_line(*db, options->fen, board);
      if (!line) throw RunError(line.error());
      std::cout << *line << "\n";
      std::string moves;
      for (const auto& move : db->best_moves(board))
        moves += " " + checkers::move_text_in(board, move);
      std::cout << "best moves:" << (moves.empty() ? " none (no legal move)" : moves) << "\n";
      return;
    }
    bool failed = false;
    for (std::string text; std::getline(std::cin, text);) {
      const std::string fen = trim(text);
      if (fen.empty()) continue;
      auto line = probe_line(*db, fen, board);
      if (line) {
        std::cout << *line << "\n";
      } else {
        std::cout << fen << " error: " << line.error() << "\n";
        failed = true;
      }
    }
    std::cout << std::flush;
    if (failed) throw RunError("some lines were not positions inside the database");
  });
}

const char* format_name(checkers::EndgameFormat format) {
  return format == checkers::EndgameFormat::kPacked ? "packed (version 1)"
                                                    : "compressed (version 2)";
}

void add_verify(CLI::App& endgame) {
  auto db_path = std::make_shared<std::string>(find_endgame_dir());
  auto* command = endgame.add_subcommand(
      "verify", "Read every block of an endgame database and say what it holds or what is damaged");
  command->add_option("--db", *db_path, "Database file, or a directory with checkers-N.edb")
      ->capture_default_str();
  command->callback([db_path] {
    const auto db = open_database(*db_path);
    auto positions = db->verify();
    if (!positions) throw RunError(positions.error());
    std::cout << db->path() << ": " << db->max_pieces() << " pieces, " << *positions
              << " positions, " << format_name(db->format()) << ", " << db->bytes() << " bytes ("
              << std::fixed << std::setprecision(3) << bytes_per_position(db->bytes(), *positions)
              << " a position), every value sound\n";
  });
}

void add_compress(CLI::App& endgame) {
  struct Options {
    std::string db, out;
    int level = checkers::EndgameWriteOptions{}.level;
    int threads = 0;
  };
  auto options = std::make_shared<Options>();
  auto* command = endgame.add_subcommand(
      "compress", "Rewrite a packed endgame database (version 1) as a compressed one (version 2)");
  command->add_option("--db", options->db, "The packed database file")->required();
  command->add_option("--out", options->out, "The compressed file (default: in place)");
  add_level_option(*command, options->level);
  command->add_option("--threads", options->threads, "Compressing threads (0: one per core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  command->callback([options] {
    auto db = EndgameDb::open(options->db);
    if (!db) throw RunError(db.error());
    if (auto sound = (*db)->verify(); !sound) throw RunError(sound.error());
    const std::string out = options->out.empty() ? options->db : options->out;
    const int threads = options->threads > 0
                            ? options->threads
                            : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    auto bytes =
        checkers::write_endgame_file(out, checkers::solved_signatures(**db), (*db)->max_pieces(),
                                     {.level = options->level, .threads = threads});
    if (!bytes) throw RunError(bytes.error());
    std::cout << "wrote " << out << ": " << (*db)->bytes() << " bytes "
              << format_name((*db)->format()) << ", " << *bytes << " bytes compressed\n";
  });
}

void add_endgame_command(CLI::App& app) {
  auto* endgame =
      app.add_subcommand("endgame", "Checkers endgame databases: build, probe, verify, compress");
  endgame->require_subcommand(1);
  add_build(*endgame);
  add_probe(*endgame);
  add_verify(*endgame);
  add_compress(*endgame);
}

}  // namespace

TABULA_COMMAND(45, add_endgame_command);

}  // namespace tabula::cli
