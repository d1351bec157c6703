// `tabula endgame`: the checkers endgame database (games/checkers/endgame_db.h).
//   build --pieces N [--out FILE] [--threads T]   retrograde analysis of every
//       position of up to N pieces; resumable (finished signatures are kept in
//       FILE.parts/ until the file is written).
//   probe [--fen FEN] [--db FILE|DIR]              values for the side to move.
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

std::atomic<bool> g_stop{false};
extern "C" void stop_build(int) {
  g_stop.store(true);
}

void add_build(CLI::App& endgame) {
  struct Options {
    int pieces = 4;
    std::string out;
    int threads = 0;
  };
  auto options = std::make_shared<Options>();
  auto* command = endgame.add_subcommand(
      "build", "Solve every checkers position of up to N pieces (retrograde analysis)");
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
    auto report = checkers::build_endgame_file(path, build);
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
              << report->bytes << " bytes, " << std::fixed << std::setprecision(1)
              << report->seconds << " s"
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
    std::error_code ignored;
    auto db = std::filesystem::is_directory(options->db, ignored) ? EndgameDb::open_in(options->db)
                                                                  : EndgameDb::open(options->db);
    if (!db) throw RunError(db.error());
    if (!*db) {
      throw RunError("no endgame database in " +
                     (options->db.empty() ? endgame_search_dirs_text() : options->db) +
                     " (build one: tabula endgame build --pieces 4)");
    }
    checkers::Board board;
    if (!options->fen.empty()) {
      auto line = probe_line(**db, options->fen, board);
      if (!line) throw RunError(line.error());
      std::cout << *line << "\n";
      std::string moves;
      for (const auto& move : (*db)->best_moves(board))
        moves += " " + checkers::move_text_in(board, move);
      std::cout << "best moves:" << (moves.empty() ? " none (no legal move)" : moves) << "\n";
      return;
    }
    bool failed = false;
    for (std::string text; std::getline(std::cin, text);) {
      const std::string fen = trim(text);
      if (fen.empty()) continue;
      auto line = probe_line(**db, fen, board);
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

void add_endgame_command(CLI::App& app) {
  auto* endgame = app.add_subcommand("endgame", "Checkers endgame databases: build, probe");
  endgame->require_subcommand(1);
  add_build(*endgame);
  add_probe(*endgame);
}

}  // namespace

TABULA_COMMAND(45, add_endgame_command);

}  // namespace tabula::cli
