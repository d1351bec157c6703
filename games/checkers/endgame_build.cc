#include "games/checkers/endgame_build.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "games/checkers/movegen.h"

namespace tabula::checkers {
namespace {

namespace fs = std::filesystem;

// The tables of every signature by material (counts up to 6 each), finished or
// in progress; a task writes only its own, and reads finished ones.
class Tables {
 public:
  explicit Tables(int max_pieces) : slots_(kSignatureSlots) {
    for (const Signature& s : signatures_up_to(max_pieces)) {
      auto& slot = slots_[signature_slot(s)];
      slot = std::make_unique<Table>(Table{SignatureIndex(s), {}});
    }
  }
  struct Table {
    SignatureIndex index;
    std::vector<std::uint8_t> codes;
  };
  Table& at(const Signature& s) { return *slots_[signature_slot(s)]; }
  const Table& at(const Signature& s) const { return *slots_[signature_slot(s)]; }

 private:
  std::vector<std::unique_ptr<Table>> slots_;
};

// A bucket entry: a position of side 0 or 1 of the task.
constexpr std::uint32_t entry(int side, std::uint64_t i) {
  return static_cast<std::uint32_t>(i << 1) | static_cast<std::uint32_t>(side);
}

// One task: signature S and its flip T solved together (just S when S is its
// own flip). Side 0 is S, side 1 is T; a simple move from side k leads to side
// 1 - k (the same side for a symmetric S).
class TaskSolver {
 public:
  TaskSolver(Tables& tables, Signature s) : tables_(tables), sides_(s == s.flipped() ? 1 : 2) {
    signature_[0] = s;
    signature_[1] = s.flipped();
  }

  std::optional<std::string> solve() {
    for (int k = 0; k < sides_; ++k) {
      auto& table = tables_.at(signature_[k]);
      const std::uint64_t n = table.index.size();
      assert(n < (std::uint64_t{1} << 31));  // bucket entries keep the index in 31 bits
      table.codes.assign(n, 0);
      counter_[k].assign(n, 0);
      external_max_[k].assign(n, 0);
    }
    for (int k = 0; k < sides_; ++k) {
      if (auto error = initialise(k)) return error;
    }
    for (int d = 0; d < static_cast<int>(buckets_.size()); ++d) {
      // Finalising a position only ever adds to later buckets.
      for (std::size_t b = 0; b < buckets_[d].size(); ++b) {
        if (auto error = finalise(buckets_[d][b], d)) return error;
      }
      std::vector<std::uint32_t>().swap(buckets_[d]);
    }
    return std::nullopt;
  }

 private:
  static constexpr std::uint8_t kBlocked = 0xFF;  // an outside child is a draw or a loss

  int other(int k) const { return sides_ == 1 ? 0 : 1 - k; }

  std::optional<std::string> push(int d, int side, std::uint64_t i) {
    if (d > kMaxEndgamePlies) {
      return "a distance over " + std::to_string(kMaxEndgamePlies) + " plies in " +
             to_string(signature_[side]) + ": the database format cannot hold it";
    }
    buckets_[d].push_back(entry(side, i));
    return std::nullopt;
  }

  // Step 1 for side k: count the moves inside the task, read the others.
  std::optional<std::string> initialise(int k) {
    const auto& table = tables_.at(signature_[k]);
    const Signature inside = signature_[other(k)];
    MoveBuffer moves;
    for (std::uint64_t i = 0; i < table.index.size(); ++i) {
      const Board board = table.index.board(i);
      generate_moves(board, moves);
      int counted = 0, shortest_loss = -1, longest_win = 0;
      bool blocked = false;
      for (int m = 0; m < moves.size; ++m) {
        const Board child = flip(make_move(board, moves.moves[m]));
        const Signature s = signature_of(child);
        if (s == inside) {
          ++counted;
          continue;
        }
        const auto& finished = tables_.at(s);
        assert(!finished.codes.empty());
        const std::uint8_t code = finished.codes[finished.index.index(child)];
        if (code == 0) {
          blocked = true;
        } else if ((code - 1) % 2 == 0) {  // the child's mover loses
          blocked = true;
          if (shortest_loss < 0 || code - 1 < shortest_loss) shortest_loss = code - 1;
        } else {
          longest_win = std::max(longest_win, code - 1);
        }
      }
      counter_[k][i] = static_cast<std::uint8_t>(counted);
      external_max_[k][i] = blocked ? kBlocked : static_cast<std::uint8_t>(longest_win);
      std::optional<std::string> error;
      if (shortest_loss >= 0) {
        error = push(shortest_loss + 1, k, i);
      } else if (counted == 0 && !blocked) {
        error = push(moves.size == 0 ? 0 : longest_win + 1, k, i);  // every move loses
      }
      if (error) return error;
    }
    return std::nullopt;
  }

  // Step 2: position `e` is decided in d plies (won if d is odd); its
  // predecessors inside the task learn of it.
  std::optional<std::string> finalise(std::uint32_t e, int d) {
    const int k = static_cast<int>(e & 1);
    const std::uint64_t i = e >> 1;
    auto& table = tables_.at(signature_[k]);
    if (table.codes[i] != 0) return std::nullopt;  // decided sooner
    table.codes[i] = static_cast<std::uint8_t>(d + 1);
    // The position as the predecessor's move left it: White to move, Black's
    // piece just moved.
    const Board after = flip(table.index.board(i));
    const int p = other(k);
    auto& previous = tables_.at(signature_[p]);
    const Mask empty = after.empty();
    MoveBuffer moves;
    for (Mask pieces = after.black; pieces; pieces &= pieces - 1) {
      const int to = std::countr_zero(pieces);
      const bool king = (after.kings & bit(to)) != 0;
      for (int direction = 0; direction < kNumDirections; ++direction) {
        // A man came from behind, a king from anywhere.
        if (!king && !is_forward(kBlack, opposite(direction))) continue;
        const int from = kGeometry.neighbour[to][direction];
        if (from < 0 || !(empty & bit(from))) continue;
        Board before = after;
        before.black = (before.black & ~bit(to)) | bit(from);
        if (king) before.kings = (before.kings & ~bit(to)) | bit(from);
        before.side = kBlack;
        generate_moves(before, moves);
        bool legal = false;
        for (int m = 0; m < moves.size && !legal; ++m) {
          legal =
              moves.moves[m].jumps == 0 && moves.moves[m].from == from && moves.moves[m].to == to;
        }
        if (!legal) continue;
        const std::uint64_t q = previous.index.index(before);
        if (previous.codes[q] != 0) continue;
        std::optional<std::string> error;
        if (d % 2 == 0) {
          error = push(d + 1, p, q);  // a move to a lost position wins
        } else if (--counter_[p][q] == 0 && external_max_[p][q] != kBlocked) {
          error = push(std::max(d, static_cast<int>(external_max_[p][q])) + 1, p, q);
        }
        if (error) return error;
      }
    }
    return std::nullopt;
  }

  Tables& tables_;
  const int sides_;
  std::array<Signature, 2> signature_;
  std::array<std::vector<std::uint8_t>, 2> counter_;       // moves inside the task not yet won
  std::array<std::vector<std::uint8_t>, 2> external_max_;  // longest outside win, or kBlocked
  std::vector<std::vector<std::uint32_t>> buckets_ =
      std::vector<std::vector<std::uint32_t>>(kMaxEndgamePlies + 1);
};

// --- part files: one finished signature, written when it is done ---
//   bytes 0-7 "TBEGPART", 4 bytes the signature's counts, 4 zero bytes,
//   8 bytes the number of positions (little-endian), then one code per position.
constexpr char kPartMagic[8] = {'T', 'B', 'E', 'G', 'P', 'A', 'R', 'T'};

std::string part_path(const std::string& dir, const Signature& s) {
  return (fs::path(dir) / (to_string(s) + ".part")).string();
}

void put_u64(std::string& out, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) out += static_cast<char>((v >> (8 * b)) & 0xFF);
}

std::optional<std::string> write_part(const std::string& dir, const Signature& s,
                                      const std::vector<std::uint8_t>& codes) {
  std::string header(kPartMagic, sizeof kPartMagic);
  for (int count : {s.black_men, s.black_kings, s.white_men, s.white_kings})
    header += static_cast<char>(count);
  header += std::string(4, '\0');
  put_u64(header, codes.size());
  const std::string path = part_path(dir, s), temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(codes.data()),
              static_cast<std::streamsize>(codes.size()));
    if (!out.flush()) return "cannot write " + temporary;
  }
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) return "cannot rename " + temporary + ": " + error.message();
  return std::nullopt;
}

// The codes of a finished signature from an earlier run; nullopt if there is
// no part file, an error if there is a bad one.
Result<std::optional<std::vector<std::uint8_t>>> read_part(const std::string& dir,
                                                           const SignatureIndex& index) {
  const std::string path = part_path(dir, index.signature());
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::optional<std::vector<std::uint8_t>>();
  char header[24];
  const Signature& s = index.signature();
  std::uint64_t size = 0;
  if (in.read(header, sizeof header)) {
    for (int b = 0; b < 8; ++b)
      size |= std::uint64_t{static_cast<unsigned char>(header[16 + b])} << (8 * b);
  }
  if (!in || !std::equal(kPartMagic, kPartMagic + 8, header) || header[8] != s.black_men ||
      header[9] != s.black_kings || header[10] != s.white_men || header[11] != s.white_kings ||
      size != index.size()) {
    return make_error("endgame part file " + path +
                      " is not a finished part of this build (delete it to rebuild it)");
  }
  std::vector<std::uint8_t> codes(size);
  in.read(reinterpret_cast<char*>(codes.data()), static_cast<std::streamsize>(size));
  if (!in || in.peek() != std::char_traits<char>::eof()) {
    return make_error("endgame part file " + path + " has the wrong length (delete it)");
  }
  for (std::uint8_t code : codes) {
    if (code > kMaxEndgamePlies + 1) {
      return make_error("endgame part file " + path + " holds a bad value (delete it)");
    }
  }
  return std::optional<std::vector<std::uint8_t>>(std::move(codes));
}

// The signatures a Black move from `s` can lead to other than by a simple move
// (captures of White's pieces, a crowning), as the flipped Black-to-move
// signatures they are stored under: a superset is harmless.
std::vector<Signature> successors(const Signature& s) {
  std::vector<Signature> out;
  for (int crowned = 0; crowned <= std::min(1, s.black_men); ++crowned)
    for (int wm = 0; wm <= s.white_men; ++wm)
      for (int wk = 0; wk <= s.white_kings; ++wk) {
        if (crowned == 0 && wm == s.white_men && wk == s.white_kings) continue;
        out.push_back(Signature{s.black_men - crowned, s.black_kings + crowned, wm, wk}.flipped());
      }
  return out;
}

struct Task {
  Signature first;          // side 0 (the smaller of S and its flip)
  std::uint64_t positions;  // both sides
  std::vector<int> dependents;
  int waiting = 0;  // unfinished tasks this one needs
  bool done = false, started = false;
};

}  // namespace

Result<std::vector<SolvedSignature>> build_endgame(const EndgameBuildOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  if (options.max_pieces < 1 || options.max_pieces > 6) {
    return make_error("endgame database: pieces must be 1 to 6, not " +
                      std::to_string(options.max_pieces));
  }
  Tables tables(options.max_pieces);
  const std::vector<Signature> all = signatures_up_to(options.max_pieces);

  std::vector<Task> tasks;
  std::map<Signature, int> task_of;
  for (const Signature& s : all) {
    if (task_of.count(s)) continue;
    const Signature t = s.flipped();
    std::uint64_t positions = tables.at(s).index.size();
    if (t != s) positions += tables.at(t).index.size();
    task_of[s] = task_of[t] = static_cast<int>(tasks.size());
    tasks.push_back({s, positions, {}, 0, false, false});
  }
  for (int id = 0; id < static_cast<int>(tasks.size()); ++id) {
    std::vector<int> needs;
    for (const Signature& side : {tasks[id].first, tasks[id].first.flipped()})
      for (const Signature& next : successors(side))
        if (next.pieces() > 0 && task_of.count(next) && task_of[next] != id)
          needs.push_back(task_of[next]);
    std::sort(needs.begin(), needs.end());
    needs.erase(std::unique(needs.begin(), needs.end()), needs.end());
    tasks[id].waiting = static_cast<int>(needs.size());
    for (int n : needs) tasks[n].dependents.push_back(id);
  }

  EndgameBuildProgress progress;
  progress.signatures_total = static_cast<int>(all.size());
  for (const Task& task : tasks) progress.positions_total += task.positions;

  // Tasks an earlier run finished.
  if (!options.parts_dir.empty()) {
    std::error_code error;
    fs::create_directories(options.parts_dir, error);
    if (error) {
      return make_error("cannot create " + options.parts_dir + ": " + error.message());
    }
    for (Task& task : tasks) {
      bool complete = true;
      std::vector<std::pair<Signature, std::vector<std::uint8_t>>> read;
      std::vector<Signature> sides = {task.first};
      if (task.first.flipped() != task.first) sides.push_back(task.first.flipped());
      for (const Signature& side : sides) {
        auto part = read_part(options.parts_dir, tables.at(side).index);
        if (!part) return make_error(part.error());
        if (!part->has_value())
          complete = false;
        else
          read.emplace_back(side, std::move(**part));
      }
      if (!complete) continue;
      for (auto& [side, codes] : read) tables.at(side).codes = std::move(codes);
      task.done = true;
      progress.resumed += static_cast<int>(read.size());
      progress.signatures_done += static_cast<int>(read.size());
      progress.positions_done += task.positions;
    }
    for (const Task& task : tasks)
      if (task.done)
        for (int d : task.dependents) --tasks[d].waiting;
  }

  progress.seconds = seconds();
  if (options.progress) options.progress(progress);  // where it starts

  std::mutex mutex;
  std::condition_variable changed;
  std::optional<std::string> failure;
  int running = 0;
  const auto worker = [&] {
    std::unique_lock lock(mutex);
    for (;;) {
      int pick = -1;
      bool left = false;
      for (int id = 0; id < static_cast<int>(tasks.size()); ++id) {
        if (tasks[id].done) continue;
        left = true;
        if (tasks[id].started || tasks[id].waiting > 0) continue;
        if (pick < 0 || tasks[id].positions > tasks[pick].positions) pick = id;
      }
      const bool stop = failure || (options.stop && options.stop->load());
      if (!left || (stop && running == 0)) break;
      if (pick < 0 || stop) {
        assert(running > 0);  // else a task waits for one that can never finish
        changed.wait(lock);
        continue;
      }
      tasks[pick].started = true;
      ++running;
      lock.unlock();
      TaskSolver solver(tables, tasks[pick].first);
      std::optional<std::string> error = solver.solve();
      const Signature s = tasks[pick].first, t = s.flipped();
      if (!error && !options.parts_dir.empty()) {
        error = write_part(options.parts_dir, s, tables.at(s).codes);
        if (!error && t != s) error = write_part(options.parts_dir, t, tables.at(t).codes);
      }
      lock.lock();
      --running;
      if (error) {
        if (!failure) failure = error;
      } else {
        tasks[pick].done = true;
        for (int d : tasks[pick].dependents) --tasks[d].waiting;
        progress.signatures_done += t == s ? 1 : 2;
        progress.positions_done += tasks[pick].positions;
        progress.seconds = seconds();
        progress.last = to_string(s);
        if (t != s) progress.last.append(" ").append(to_string(t));
        if (options.progress) options.progress(progress);
      }
      changed.notify_all();
    }
    changed.notify_all();
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < std::max(1, options.threads); ++w) threads.emplace_back(worker);
  worker();
  for (auto& thread : threads) thread.join();

  if (failure) return make_error("endgame database: " + *failure);
  for (const Task& task : tasks) {
    if (!task.done) return make_error("endgame database: stopped before it was finished");
  }
  std::vector<SolvedSignature> solved;
  for (const Signature& s : all) solved.push_back({s, std::move(tables.at(s).codes)});
  return solved;
}

}  // namespace tabula::checkers
