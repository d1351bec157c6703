#include "engine/opening_book.h"

#include <algorithm>
#include <bit>
#include <queue>
#include <thread>
#include <unordered_set>

namespace tabula {
namespace {

constexpr std::string_view kMagic = "TBBK1";
constexpr std::size_t kEntryBytes = 18;

void put(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
std::uint64_t get(std::string_view bytes, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= std::uint64_t{static_cast<unsigned char>(bytes[at + i])} << (8 * i);
  return v;
}

}  // namespace

void OpeningBook::add(const BookEntry& entry) {
  const auto at = std::lower_bound(entries_.begin(), entries_.end(), entry.hash,
                                   [](const BookEntry& e, std::uint64_t h) { return e.hash < h; });
  if (at != entries_.end() && at->hash == entry.hash) {
    *at = entry;
  } else {
    entries_.insert(at, entry);
  }
}

std::optional<BookEntry> OpeningBook::probe(std::uint64_t hash) const {
  const auto at = std::lower_bound(entries_.begin(), entries_.end(), hash,
                                   [](const BookEntry& e, std::uint64_t h) { return e.hash < h; });
  if (at == entries_.end() || at->hash != hash) return std::nullopt;
  return *at;
}

std::string OpeningBook::serialize() const {
  std::string out(kMagic);
  put(out, entries_.size(), 4);
  out.reserve(out.size() + kEntryBytes * entries_.size());
  for (const BookEntry& e : entries_) {
    put(out, e.hash, 8);
    put(out, static_cast<std::uint32_t>(e.move), 4);
    put(out, std::bit_cast<std::uint32_t>(e.score), 4);
    put(out, static_cast<std::uint16_t>(e.depth), 2);
  }
  return out;
}

Result<OpeningBook> OpeningBook::deserialize(std::string_view bytes) {
  if (bytes.substr(0, kMagic.size()) != kMagic) {
    return make_error("opening book: not a Tabula opening book (bad header)");
  }
  bytes.remove_prefix(kMagic.size());
  if (bytes.size() < 4) return make_error("opening book: truncated header");
  const std::uint64_t count = get(bytes, 0, 4);
  bytes.remove_prefix(4);
  if (bytes.size() != count * kEntryBytes) {
    return make_error("opening book: " + std::to_string(bytes.size()) + " bytes of entries where " +
                      std::to_string(count) + " entries need " +
                      std::to_string(count * kEntryBytes));
  }
  OpeningBook book;
  book.entries_.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t at = i * kEntryBytes;
    BookEntry e;
    e.hash = get(bytes, at, 8);
    e.move = static_cast<Move>(static_cast<std::uint32_t>(get(bytes, at + 8, 4)));
    e.score = std::bit_cast<float>(static_cast<std::uint32_t>(get(bytes, at + 12, 4)));
    e.depth = static_cast<std::int16_t>(static_cast<std::uint16_t>(get(bytes, at + 16, 2)));
    if (!book.entries_.empty() && book.entries_.back().hash >= e.hash) {
      return make_error("opening book: entry " + std::to_string(i) + " is out of order (damaged)");
    }
    book.entries_.push_back(e);
  }
  return book;
}

OpeningBook build_opening_book(const DynGame& game,
                               const std::vector<std::unique_ptr<DynState>>& roots,
                               const BookBuildOptions& options, const BookSearch& search,
                               const std::function<void(int searched)>& progress) {
  struct Item {
    int cost = 0;
    std::uint64_t order = 0;  // first come first: the build is the same on any thread count
    int ply = 0;
    std::shared_ptr<const DynState> state;
    bool operator<(const Item& other) const {  // std::priority_queue pops the largest
      return cost != other.cost ? cost > other.cost : order > other.order;
    }
  };
  std::priority_queue<Item> queue;
  std::unordered_set<std::uint64_t> seen;
  std::uint64_t order = 0;
  const auto push = [&](std::unique_ptr<DynState> s, int cost, int ply) {
    if (game.is_terminal(*s) || ply > options.max_plies) return;
    if (!seen.insert(game.hash(*s)).second) return;  // a transposition: searched once
    queue.push({cost, order++, ply, std::move(s)});
  };
  for (const auto& root : roots) push(root->clone(), 0, 0);

  OpeningBook book;
  int searched = 0;
  const int threads = std::max(1, options.threads);
  Rng unused(0);  // the book's games are deterministic
  while (searched < options.searches && !queue.empty()) {
    std::vector<Item> batch;
    while (!queue.empty() && static_cast<int>(batch.size()) < threads &&
           searched + static_cast<int>(batch.size()) < options.searches) {
      batch.push_back(queue.top());
      queue.pop();
    }
    std::vector<SearchResult> results(batch.size());
    std::vector<std::thread> pool;
    for (std::size_t i = 1; i < batch.size(); ++i) {
      pool.emplace_back([&, i] { results[i] = search(*batch[i].state, static_cast<int>(i)); });
    }
    results[0] = search(*batch[0].state, 0);
    for (auto& thread : pool) thread.join();
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const Item& item = batch[i];
      const SearchResult& r = results[i];
      if (r.best == kNoMove) continue;
      book.add({game.hash(*item.state), r.best, static_cast<float>(r.score),
                static_cast<std::int16_t>(r.depth)});
      for (Move move : game.legal_moves(*item.state)) {
        auto next = item.state->clone();
        game.apply(*next, move, unused);
        push(std::move(next), item.cost + 1 + (move == r.best ? 0 : options.deviation_cost),
             item.ply + 1);
      }
    }
    searched += static_cast<int>(batch.size());
    if (progress) progress(searched);
  }
  return book;
}

}  // namespace tabula
