#include "games/checkers/endgame_db.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

namespace tabula::checkers {
namespace {

constexpr char kMagic[8] = {'T', 'A', 'B', 'U', 'L', 'A', 'E', 'G'};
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

Result<std::shared_ptr<const EndgameDb>> EndgameDb::open(const std::string& path,
                                                         std::size_t cache_bytes) {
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
  return read(std::move(db), "endgame database " + path, cache_bytes);
}

namespace {

// Every search of a process that opens the same file shares one mapping and
// one cache of blocks (a server's games, a match's games): a new game's search
// finds the blocks the last one read, and the memory is spent once. A file
// rebuilt in place (another size or modification time) is opened afresh.
Result<std::shared_ptr<const EndgameDb>> open_shared(const std::string& path) {
  struct Opened {
    std::uintmax_t size = 0;
    std::filesystem::file_time_type modified;
    std::weak_ptr<const EndgameDb> db;
  };
  static std::mutex mutex;
  static std::map<std::string, Opened> opened;
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  const auto modified = std::filesystem::last_write_time(path, error);
  std::lock_guard lock(mutex);  // held while opening: a second caller waits for the first's
  Opened& known = opened[path];
  if (auto db = known.db.lock(); db && !error && known.size == size && known.modified == modified) {
    return db;
  }
  auto db = EndgameDb::open(path);
  if (!db) return make_error(db.error());
  known = {size, modified, *db};
  return *db;
}

}  // namespace

Result<std::shared_ptr<const EndgameDb>> EndgameDb::open_in(const std::string& dir) {
  for (int pieces = 6; pieces >= 1; --pieces) {
    const std::filesystem::path path = std::filesystem::path(dir) / endgame_file_name(pieces);
    std::error_code error;
    if (std::filesystem::exists(path, error)) return open_shared(path.string());
  }
  return std::shared_ptr<const EndgameDb>();
}

std::shared_ptr<const EndgameDb> EndgameDb::from_solved(const std::vector<SolvedSignature>& solved,
                                                        int max_pieces) {
  auto db = std::shared_ptr<EndgameDb>(new EndgameDb());
  db->owned_ = endgame_image(solved, max_pieces, {.format = EndgameFormat::kPacked});
  db->data_ = db->owned_.data();
  db->size_ = db->owned_.size();
  auto read_back = read(std::move(db), "built endgame database", 0);
  assert(read_back.ok());
  return *read_back;
}

// Checks the header and the entries against the format (a packed file's every
// value too), and sets up the entries.
Result<std::shared_ptr<const EndgameDb>> EndgameDb::read(std::shared_ptr<EndgameDb> db,
                                                         const std::string& name,
                                                         std::size_t cache_bytes) {
  const std::uint8_t* p = db->data_;
  const auto fail = [&](const std::string& why) { return make_error(name + ": " + why); };
  if (std::memcmp(p, kMagic, sizeof kMagic) != 0) {
    return fail("not a Tabula endgame database (no TABULAEG header)");
  }
  const std::uint64_t version = get_le(p + 8, 4);
  if (version != static_cast<std::uint32_t>(EndgameFormat::kPacked) &&
      version != static_cast<std::uint32_t>(EndgameFormat::kCompressed)) {
    return fail("format version " + std::to_string(version) + ", this build reads 1 and 2");
  }
  db->format_ = static_cast<EndgameFormat>(version);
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
    db->entries_.push_back({SignatureIndex(s)});
  }
  auto entries = db->format_ == EndgameFormat::kPacked ? db->read_packed(name)
                                                       : db->read_compressed(name, cache_bytes);
  if (!entries) return make_error(entries.error());
  db->slots_.assign(kSignatureSlots, nullptr);
  for (const Entry& entry : db->entries_)
    db->slots_[signature_slot(entry.index.signature())] = &entry;
  return std::shared_ptr<const EndgameDb>(std::move(db));
}

Result<bool> EndgameDb::read_packed(const std::string& name) {
  for (std::size_t n = 0; n < entries_.size(); ++n) {
    Entry& entry = entries_[n];
    const std::uint8_t* e = data_ + kHeaderBytes + kEntryBytes * n;
    const std::string signature = to_string(entry.index.signature());
    const std::uint64_t positions = get_le(e + 8, 8), values = get_le(e + 16, 8),
                        distances = get_le(e + 24, 8);
    if (positions != entry.index.size() || values > size_ || (positions + 3) / 4 > size_ - values ||
        distances > size_ || positions > size_ - distances) {
      return make_error(name + ": signature " + signature +
                        " has a bad size or lies past the end (" + std::to_string(size_) +
                        " bytes): truncated?");
    }
    entry.values = data_ + values;
    entry.distances = data_ + distances;
    for (std::uint64_t i = 0; i < positions; ++i) {
      const int v = (entry.values[i / 4] >> (2 * (i % 4))) & 3;
      const int plies = entry.distances[i];
      if (v == 3 || (v == 0 && plies != 0) || (v == 1 && plies % 2 != 1) ||
          (v == 2 && plies % 2 != 0) || plies > kMaxEndgamePlies) {
        return make_error(name + ": signature " + signature + " position " + std::to_string(i) +
                          " has an impossible value (value " + std::to_string(v) + ", " +
                          std::to_string(plies) + " plies)");
      }
    }
  }
  return true;
}

Result<bool> EndgameDb::read_compressed(const std::string& name, std::size_t cache_bytes) {
  block_positions_ = static_cast<std::uint32_t>(get_le(data_ + 20, 4));
  if (block_positions_ == 0 || block_positions_ > (1u << 24)) {
    return make_error(name + ": blocks of " + std::to_string(block_positions_) +
                      " positions, not 1 to 2^24");
  }
  for (std::size_t n = 0; n < entries_.size(); ++n) {
    Entry& entry = entries_[n];
    const std::uint8_t* e = data_ + kHeaderBytes + kEntryBytes * n;
    if (get_le(e + 8, 8) != entry.index.size() || get_le(e + 16, 8) != blocks_) {
      return make_error(name + ": signature " + to_string(entry.index.signature()) +
                        " has a bad size or first block");
    }
    entry.first_block = blocks_;
    blocks_ += (entry.index.size() + block_positions_ - 1) / block_positions_;
  }
  const std::uint64_t table = kHeaderBytes + kEntryBytes * entries_.size();
  if ((size_ - table) / 8 < blocks_ + 1) {
    return make_error(name + ": the block table lies past the end (" + std::to_string(size_) +
                      " bytes): truncated?");
  }
  block_offsets_ = data_ + table;
  std::uint64_t previous = table + 8 * (blocks_ + 1);
  for (std::uint64_t b = 0; b <= blocks_; ++b) {
    const std::uint64_t offset = get_le(block_offsets_ + 8 * b, 8);
    if (offset < previous || offset > size_) {
      return make_error(name + ": block " + std::to_string(b) + " starts at " +
                        std::to_string(offset) + ", outside the file's " + std::to_string(size_) +
                        " bytes or before the block before it: truncated?");
    }
    previous = offset;
  }
  if (previous != size_) {
    return make_error(name + ": the blocks end at " + std::to_string(previous) + ", the file at " +
                      std::to_string(size_));
  }
  cache_ = std::make_unique<BlockCache>(cache_bytes, block_positions_);
  return true;
}

Result<std::vector<std::uint8_t>> EndgameDb::read_block(const Entry& entry,
                                                        std::uint64_t block) const {
  const std::uint64_t in_signature = block - entry.first_block;
  const std::uint64_t positions = std::min<std::uint64_t>(
      block_positions_, entry.index.size() - in_signature * block_positions_);
  const std::uint64_t begin = get_le(block_offsets_ + 8 * block, 8),
                      end = get_le(block_offsets_ + 8 * (block + 1), 8);
  std::vector<std::uint8_t> codes(positions);
  auto decoded = decompress_block({data_ + begin, end - begin}, codes);
  const auto damaged = [&](const std::string& why) {
    return make_error(
        (path_.empty() ? std::string("endgame database") : "endgame database " + path_) +
        ": signature " + to_string(entry.index.signature()) + " block " +
        std::to_string(in_signature) + " is damaged: " + why);
  };
  // Every byte is a possible code (kMaxEndgamePlies + 1 = 255): damage is
  // found by the frame's checksum.
  if (!decoded) return damaged(decoded.error());
  return codes;
}

std::optional<std::uint8_t> EndgameDb::code(const Entry& entry, std::uint64_t i) const {
  if (format_ == EndgameFormat::kPacked) {
    const int v = (entry.values[i / 4] >> (2 * (i % 4))) & 3;
    return static_cast<std::uint8_t>(v == 0 ? 0 : 1 + entry.distances[i]);
  }
  const std::uint64_t block = entry.first_block + i / block_positions_;
  const std::size_t offset = i % block_positions_;
  std::uint8_t c = 0;
  if (cache_->lookup(block, offset, c)) return c;
  auto codes = read_block(entry, block);
  if (!codes) {
    std::call_once(damage_reported_, [&] {
      std::cerr << codes.error() << "; its positions are left to the search\n";
    });
    return std::nullopt;
  }
  c = (*codes)[offset];
  cache_->insert(block, std::move(*codes));
  return c;
}

std::optional<std::uint8_t> EndgameDb::code_of(const Signature& s, std::uint64_t i) const {
  if (s.pieces() == 0 || s.pieces() > max_pieces_) return std::nullopt;
  const Entry& entry = *slots_[signature_slot(s)];
  if (i >= entry.index.size()) return std::nullopt;
  return code(entry, i);
}

std::vector<SolvedSignature> solved_signatures(const EndgameDb& db) {
  std::vector<SolvedSignature> solved;
  for (const Signature& s : signatures_up_to(db.max_pieces())) {
    SolvedSignature& out = solved.emplace_back(SolvedSignature{s, {}});
    out.codes.resize(SignatureIndex(s).size());
    for (std::uint64_t i = 0; i < out.codes.size(); ++i)
      out.codes[i] = db.code_of(s, i).value_or(0);
  }
  return solved;
}

Result<std::uint64_t> EndgameDb::verify() const {
  std::uint64_t checked = 0;
  for (const Entry& entry : entries_) {
    if (format_ == EndgameFormat::kCompressed) {
      const std::uint64_t blocks = (entry.index.size() + block_positions_ - 1) / block_positions_;
      for (std::uint64_t b = 0; b < blocks; ++b) {
        auto codes = read_block(entry, entry.first_block + b);
        if (!codes) return make_error(codes.error());
      }
    }
    checked += entry.index.size();
  }
  return checked;
}

std::optional<EndgameValue> EndgameDb::probe(const Board& board) const {
  const Board b = board.side == kWhite ? flip(board) : board;
  const Signature s = signature_of(b);
  if (s.pieces() == 0 || s.pieces() > max_pieces_) return std::nullopt;
  const Entry& entry = *slots_[signature_slot(s)];
  const auto c = code(entry, entry.index.index(b));
  if (!c) return std::nullopt;
  if (*c == 0) return EndgameValue{};
  const int plies = *c - 1;
  return EndgameValue{plies % 2 == 1 ? EndgameOutcome::kWin : EndgameOutcome::kLoss, plies};
}

EndgameValue EndgameDb::after_move(const Board& board, const NativeMove& move) const {
  const auto child = probe(make_move(board, move));
  assert(child.has_value());  // a move never adds pieces (and the block is sound)
  return turned(*child);
}

std::vector<NativeMove> EndgameDb::best_moves(const Board& board) const {
  std::vector<NativeMove> best;
  if (!probe(board)) return best;
  MoveBuffer moves;
  generate_moves(board, moves);
  int best_preference = 0;
  for (int m = 0; m < moves.size; ++m) {
    const auto child = probe(make_move(board, moves.moves[m]));
    if (!child) return {};  // a damaged block: the caller searches instead
    const int preferred = preference(turned(*child));
    if (best.empty() || preferred > best_preference) {
      best.clear();
      best_preference = preferred;
    }
    if (preferred == best_preference) best.push_back(moves.moves[m]);
  }
  return best;
}

namespace {

void put_header(std::vector<std::uint8_t>& image, EndgameFormat format, int max_pieces,
                std::size_t signatures, std::uint32_t block_positions) {
  std::memcpy(image.data(), kMagic, sizeof kMagic);
  put_le(image, 8, static_cast<std::uint32_t>(format), 4);
  put_le(image, 12, static_cast<std::uint64_t>(max_pieces), 4);
  put_le(image, 16, signatures, 4);
  put_le(image, 20, block_positions, 4);
}

void put_entry(std::vector<std::uint8_t>& image, std::size_t n, const SolvedSignature& s,
               std::uint64_t a, std::uint64_t b) {
  const std::size_t e = kHeaderBytes + kEntryBytes * n;
  image[e] = static_cast<std::uint8_t>(s.signature.black_men);
  image[e + 1] = static_cast<std::uint8_t>(s.signature.black_kings);
  image[e + 2] = static_cast<std::uint8_t>(s.signature.white_men);
  image[e + 3] = static_cast<std::uint8_t>(s.signature.white_kings);
  put_le(image, e + 8, s.codes.size(), 8);
  put_le(image, e + 16, a, 8);
  put_le(image, e + 24, b, 8);
}

std::vector<std::uint8_t> packed_image(const std::vector<SolvedSignature>& solved, int max_pieces) {
  std::uint64_t at = align8(kHeaderBytes + kEntryBytes * solved.size());
  std::vector<std::uint64_t> offsets;
  for (const SolvedSignature& s : solved) {
    offsets.push_back(at);
    at = align8(at + (s.codes.size() + 3) / 4);
    offsets.push_back(at);
    at = align8(at + s.codes.size());
  }
  std::vector<std::uint8_t> image(at, 0);
  put_header(image, EndgameFormat::kPacked, max_pieces, solved.size(), 0);
  for (std::size_t n = 0; n < solved.size(); ++n) {
    const SolvedSignature& s = solved[n];
    put_entry(image, n, s, offsets[2 * n], offsets[2 * n + 1]);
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

// Blocks are compressed on `threads` threads, each taking the next block
// number from a shared counter, and laid out in order afterwards.
std::vector<std::uint8_t> compressed_image(const std::vector<SolvedSignature>& solved,
                                           int max_pieces, const EndgameWriteOptions& options) {
  const std::uint32_t per_block = options.block_positions;
  struct Block {
    const SolvedSignature* signature;
    std::uint64_t first;
    std::vector<std::uint8_t> frame;
  };
  std::vector<Block> blocks;
  std::vector<std::uint64_t> first_blocks;
  for (const SolvedSignature& s : solved) {
    first_blocks.push_back(blocks.size());
    for (std::uint64_t i = 0; i < s.codes.size(); i += per_block) blocks.push_back({&s, i, {}});
  }
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t b; (b = next.fetch_add(1)) < blocks.size();) {
      const auto& codes = blocks[b].signature->codes;
      const std::size_t size = std::min<std::size_t>(per_block, codes.size() - blocks[b].first);
      blocks[b].frame = compress_block({codes.data() + blocks[b].first, size}, options.level);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < options.threads; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();

  const std::uint64_t table = kHeaderBytes + kEntryBytes * solved.size();
  std::uint64_t at = table + 8 * (blocks.size() + 1);
  std::vector<std::uint64_t> offsets;
  for (const Block& b : blocks) {
    offsets.push_back(at);
    at += b.frame.size();
  }
  offsets.push_back(at);
  std::vector<std::uint8_t> image(at, 0);
  put_header(image, EndgameFormat::kCompressed, max_pieces, solved.size(), per_block);
  for (std::size_t n = 0; n < solved.size(); ++n)
    put_entry(image, n, solved[n], first_blocks[n], 0);
  for (std::size_t b = 0; b < offsets.size(); ++b) put_le(image, table + 8 * b, offsets[b], 8);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    std::memcpy(image.data() + offsets[b], blocks[b].frame.data(), blocks[b].frame.size());
  }
  return image;
}

}  // namespace

std::vector<std::uint8_t> endgame_image(const std::vector<SolvedSignature>& solved, int max_pieces,
                                        const EndgameWriteOptions& options) {
  const std::vector<Signature> signatures = signatures_up_to(max_pieces);
  assert(solved.size() == signatures.size());
  for (std::size_t n = 0; n < solved.size(); ++n) assert(solved[n].signature == signatures[n]);
  return options.format == EndgameFormat::kPacked ? packed_image(solved, max_pieces)
                                                  : compressed_image(solved, max_pieces, options);
}

Result<EndgameFileReport> build_endgame_file(const std::string& path, EndgameBuildOptions options,
                                             EndgameWriteOptions write) {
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
  const auto compress_start = std::chrono::steady_clock::now();
  write.threads = std::max(write.threads, options.threads);
  auto bytes = write_endgame_file(path, *solved, options.max_pieces, write);
  if (!bytes) return make_error(bytes.error());
  report.compress_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - compress_start).count();
  std::filesystem::remove_all(options.parts_dir, error);  // the file holds it all now
  report.bytes = *bytes;
  report.signatures = static_cast<int>(solved->size());
  for (const SolvedSignature& s : *solved) report.positions += s.codes.size();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

Result<std::uint64_t> write_endgame_file(const std::string& path,
                                         const std::vector<SolvedSignature>& solved, int max_pieces,
                                         const EndgameWriteOptions& options) {
  const std::vector<std::uint8_t> image = endgame_image(solved, max_pieces, options);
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
