#include "games/checkers/endgame_db.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace tabula::checkers {
namespace {

constexpr char kMagic[8] = {'T', 'A', 'B', 'U', 'L', 'A', 'E', 'G'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 24, kEntryBytes = 32;

std::uint64_t get_le(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int b = 0; b < bytes; ++b) v |= std::uint64_t{p[b]} << (8 * b);
  return v;
}
void put_le(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v, int bytes) {
  for (int b = 0; b < bytes; ++b) out[at + b] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFF);
}
std::uint64_t align8(std::uint64_t n) {
  return (n + 7) & ~std::uint64_t{7};
}

// The value of a child position turned around to the mover's view.
EndgameValue turned(const EndgameValue& child) {
  switch (child.outcome) {
    case EndgameOutcome::kWin:
      return {EndgameOutcome::kLoss, child.plies + 1};
    case EndgameOutcome::kLoss:
      return {EndgameOutcome::kWin, child.plies + 1};
    case EndgameOutcome::kDraw:
      break;
  }
  return {};
}

// Higher is better for the side to move: wins by fewer plies, then draws, then
// losses by more plies.
int preference(const EndgameValue& v) {
  switch (v.outcome) {
    case EndgameOutcome::kWin:
      return 1000 - v.plies;
    case EndgameOutcome::kLoss:
      return -1000 + v.plies;
    case EndgameOutcome::kDraw:
      break;
  }
  return 0;
}

}  // namespace

const char* outcome_name(EndgameOutcome outcome) {
  switch (outcome) {
    case EndgameOutcome::kWin:
      return "win";
    case EndgameOutcome::kLoss:
      return "loss";
    case EndgameOutcome::kDraw:
      break;
  }
  return "draw";
}

std::string endgame_file_name(int max_pieces) {
  return "checkers-" + std::to_string(max_pieces) + ".edb";
}

EndgameDb::~EndgameDb() {
  if (mapping_) munmap(mapping_, size_);
}

Result<std::shared_ptr<const EndgameDb>> EndgameDb::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return make_error("endgame database " + path + ": cannot open: " + std::strerror(errno));
  }
  struct stat info {};
  if (fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    return make_error("endgame database " + path + ": not a regular file");
  }
  auto db = std::shared_ptr<EndgameDb>(new EndgameDb());
  db->path_ = path;
  db->size_ = static_cast<std::size_t>(info.st_size);
  if (db->size_ < kHeaderBytes) {
    ::close(fd);
    return make_error("endgame database " + path + ": too short to be a database");
  }
  void* mapping = mmap(nullptr, db->size_, PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);
  if (mapping == MAP_FAILED) {
    return make_error("endgame database " + path + ": cannot map: " + std::strerror(errno));
  }
  db->mapping_ = mapping;
  db->data_ = static_cast<const std::uint8_t*>(mapping);
  return read(std::move(db), "endgame database " + path);
}

Result<std::shared_ptr<const EndgameDb>> EndgameDb::open_in(const std::string& dir) {
  for (int pieces = 6; pieces >= 1; --pieces) {
    const std::filesystem::path path = std::filesystem::path(dir) / endgame_file_name(pieces);
    std::error_code error;
    if (std::filesystem::exists(path, error)) return open(path.string());
  }
  return std::shared_ptr<const EndgameDb>();
}

std::shared_ptr<const EndgameDb> EndgameDb::from_solved(const std::vector<SolvedSignature>& solved,
                                                        int max_pieces) {
  auto db = std::shared_ptr<EndgameDb>(new EndgameDb());
  db->owned_ = endgame_image(solved, max_pieces);
  db->data_ = db->owned_.data();
  db->size_ = db->owned_.size();
  auto read_back = read(std::move(db), "built endgame database");
  assert(read_back.ok());
  return *read_back;
}

// Checks the header, the entries and every value against the format, and sets
// up the entries.
Result<std::shared_ptr<const EndgameDb>> EndgameDb::read(std::shared_ptr<EndgameDb> db,
                                                         const std::string& name) {
  const std::uint8_t* p = db->data_;
  const auto fail = [&](const std::string& why) { return make_error(name + ": " + why); };
  if (std::memcmp(p, kMagic, sizeof kMagic) != 0) {
    return fail("not a Tabula endgame database (no TABULAEG header)");
  }
  if (get_le(p + 8, 4) != kVersion) {
    return fail("format version " + std::to_string(get_le(p + 8, 4)) + ", this build reads " +
                std::to_string(kVersion));
  }
  const auto max_pieces = static_cast<int>(get_le(p + 12, 4));
  if (max_pieces < 1 || max_pieces > 6) {
    return fail("the largest number of pieces is " + std::to_string(max_pieces) + ", not 1 to 6");
  }
  const std::vector<Signature> signatures = signatures_up_to(max_pieces);
  if (get_le(p + 16, 4) != signatures.size() ||
      db->size_ < kHeaderBytes + kEntryBytes * signatures.size()) {
    return fail("the signature table does not fit " + std::to_string(max_pieces) + " pieces");
  }
  db->max_pieces_ = max_pieces;
  db->entries_.reserve(signatures.size());
  for (std::size_t n = 0; n < signatures.size(); ++n) {
    const std::uint8_t* e = p + kHeaderBytes + kEntryBytes * n;
    const Signature& s = signatures[n];
    if (e[0] != s.black_men || e[1] != s.black_kings || e[2] != s.white_men ||
        e[3] != s.white_kings) {
      return fail("entry " + std::to_string(n) + " is not signature " + to_string(s));
    }
    SignatureIndex index(s);
    const std::uint64_t positions = get_le(e + 8, 8), values = get_le(e + 16, 8),
                        distances = get_le(e + 24, 8);
    if (positions != index.size() || values > db->size_ ||
        (positions + 3) / 4 > db->size_ - values || distances > db->size_ ||
        positions > db->size_ - distances) {
      return fail("signature " + to_string(s) + " has a bad size or lies past the end (" +
                  std::to_string(db->size_) + " bytes): truncated?");
    }
    const std::uint8_t* value_bytes = p + values;
    const std::uint8_t* distance_bytes = p + distances;
    for (std::uint64_t i = 0; i < positions; ++i) {
      const int v = (value_bytes[i / 4] >> (2 * (i % 4))) & 3;
      const int plies = distance_bytes[i];
      if (v == 3 || (v == 0 && plies != 0) || (v == 1 && plies % 2 != 1) ||
          (v == 2 && plies % 2 != 0) || plies > kMaxEndgamePlies) {
        return fail("signature " + to_string(s) + " position " + std::to_string(i) +
                    " has an impossible value (value " + std::to_string(v) + ", " +
                    std::to_string(plies) + " plies)");
      }
    }
    db->entries_.push_back({std::move(index), value_bytes, distance_bytes});
  }
  db->slots_.assign(kSignatureSlots, nullptr);
  for (const Entry& entry : db->entries_)
    db->slots_[signature_slot(entry.index.signature())] = &entry;
  return std::shared_ptr<const EndgameDb>(std::move(db));
}

std::optional<EndgameValue> EndgameDb::probe(const Board& board) const {
  const Board b = board.side == kWhite ? flip(board) : board;
  const Signature s = signature_of(b);
  if (s.pieces() == 0 || s.pieces() > max_pieces_) return std::nullopt;
  const Entry& entry = *slots_[signature_slot(s)];
  const std::uint64_t i = entry.index.index(b);
  const auto v = static_cast<EndgameOutcome>((entry.values[i / 4] >> (2 * (i % 4))) & 3);
  return EndgameValue{v, entry.distances[i]};
}

EndgameValue EndgameDb::after_move(const Board& board, const NativeMove& move) const {
  const auto child = probe(make_move(board, move));
  assert(child.has_value());  // a move never adds pieces
  return turned(*child);
}

std::vector<NativeMove> EndgameDb::best_moves(const Board& board) const {
  std::vector<NativeMove> best;
  if (!probe(board)) return best;
  MoveBuffer moves;
  generate_moves(board, moves);
  int best_preference = 0;
  for (int m = 0; m < moves.size; ++m) {
    const int preferred = preference(after_move(board, moves.moves[m]));
    if (best.empty() || preferred > best_preference) {
      best.clear();
      best_preference = preferred;
    }
    if (preferred == best_preference) best.push_back(moves.moves[m]);
  }
  return best;
}

std::vector<std::uint8_t> endgame_image(const std::vector<SolvedSignature>& solved,
                                        int max_pieces) {
  const std::vector<Signature> signatures = signatures_up_to(max_pieces);
  assert(solved.size() == signatures.size());
  std::uint64_t at = align8(kHeaderBytes + kEntryBytes * signatures.size());
  std::vector<std::uint64_t> offsets;
  for (const SolvedSignature& s : solved) {
    offsets.push_back(at);
    at = align8(at + (s.codes.size() + 3) / 4);
    offsets.push_back(at);
    at = align8(at + s.codes.size());
  }
  std::vector<std::uint8_t> image(at, 0);
  std::memcpy(image.data(), kMagic, sizeof kMagic);
  put_le(image, 8, kVersion, 4);
  put_le(image, 12, static_cast<std::uint64_t>(max_pieces), 4);
  put_le(image, 16, signatures.size(), 4);
  for (std::size_t n = 0; n < solved.size(); ++n) {
    const SolvedSignature& s = solved[n];
    assert(s.signature == signatures[n]);
    const std::size_t e = kHeaderBytes + kEntryBytes * n;
    image[e] = static_cast<std::uint8_t>(s.signature.black_men);
    image[e + 1] = static_cast<std::uint8_t>(s.signature.black_kings);
    image[e + 2] = static_cast<std::uint8_t>(s.signature.white_men);
    image[e + 3] = static_cast<std::uint8_t>(s.signature.white_kings);
    put_le(image, e + 8, s.codes.size(), 8);
    put_le(image, e + 16, offsets[2 * n], 8);
    put_le(image, e + 24, offsets[2 * n + 1], 8);
    std::uint8_t* values = image.data() + offsets[2 * n];
    std::uint8_t* distances = image.data() + offsets[2 * n + 1];
    for (std::size_t i = 0; i < s.codes.size(); ++i) {
      const int code = s.codes[i];
      // code: 0 draw, else 1 + plies (odd plies a win).
      const int plies = code == 0 ? 0 : code - 1;
      const int value = code == 0 ? 0 : plies % 2 == 1 ? 1 : 2;
      values[i / 4] |= static_cast<std::uint8_t>(value << (2 * (i % 4)));
      distances[i] = static_cast<std::uint8_t>(plies);
    }
  }
  return image;
}

Result<EndgameFileReport> build_endgame_file(const std::string& path, EndgameBuildOptions options) {
  const auto start = std::chrono::steady_clock::now();
  const std::filesystem::path file(path);
  std::error_code error;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), error);
  if (error) return make_error("cannot create the directory of " + path + ": " + error.message());
  options.parts_dir = path + ".parts";
  EndgameFileReport report;
  report.path = path;
  auto progress = options.progress;
  options.progress = [&](const EndgameBuildProgress& p) {
    report.resumed = p.resumed;
    if (progress) progress(p);
  };
  auto solved = build_endgame(options);
  if (!solved) return make_error(solved.error());
  auto bytes = write_endgame_file(path, *solved, options.max_pieces);
  if (!bytes) return make_error(bytes.error());
  std::filesystem::remove_all(options.parts_dir, error);  // the file holds it all now
  report.bytes = *bytes;
  report.signatures = static_cast<int>(solved->size());
  for (const SolvedSignature& s : *solved) report.positions += s.codes.size();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

Result<std::uint64_t> write_endgame_file(const std::string& path,
                                         const std::vector<SolvedSignature>& solved,
                                         int max_pieces) {
  const std::vector<std::uint8_t> image = endgame_image(solved, max_pieces);
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(image.data()),
              static_cast<std::streamsize>(image.size()));
    if (!out.flush()) return make_error("cannot write the endgame database " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) return make_error("cannot rename " + temporary + ": " + error.message());
  return static_cast<std::uint64_t>(image.size());
}

}  // namespace tabula::checkers
