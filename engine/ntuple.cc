#include "engine/ntuple.h"

#include <bit>
#include <cmath>
#include <cstring>

namespace tabula {
namespace {

constexpr std::string_view kMagic = "TBNT1";  // format version 1
constexpr std::uint64_t kMaxTableWeights = std::uint64_t{1} << 24;

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}

// Reads little-endian words from a byte string; a short read sets `failed`.
struct Reader {
  std::string_view bytes;
  bool failed = false;
  std::uint32_t u32() {
    if (bytes.size() < 4) {
      failed = true;
      return 0;
    }
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{static_cast<unsigned char>(bytes[i])} << (8 * i);
    bytes.remove_prefix(4);
    return v;
  }
};

}  // namespace

Result<NTupleNetwork> NTupleNetwork::create(NTupleLayout layout) {
  const int cells = static_cast<int>(layout.cardinality.size());
  if (cells < 1 || cells > kMaxCells) {
    return make_error("n-tuple layout: " + std::to_string(cells) + " cells (1.." +
                      std::to_string(kMaxCells) + " allowed)");
  }
  for (int c : layout.cardinality) {
    if (c < 1 || c > 256) return make_error("n-tuple layout: a cell cardinality must be 1..256");
  }
  if (layout.tuples.empty()) return make_error("n-tuple layout: no tuples");
  NTupleNetwork net;
  std::uint64_t total = 0;
  for (std::size_t t = 0; t < layout.tuples.size(); ++t) {
    const auto& tuple = layout.tuples[t];
    if (tuple.empty())
      return make_error("n-tuple layout: tuple " + std::to_string(t) + " is empty");
    net.offsets_.push_back(static_cast<std::uint32_t>(total));
    std::uint64_t size = 1;
    for (int cell : tuple) {
      if (cell < 0 || cell >= cells) {
        return make_error("n-tuple layout: tuple " + std::to_string(t) + " names cell " +
                          std::to_string(cell) + " of " + std::to_string(cells));
      }
      net.strides_.push_back(static_cast<std::uint32_t>(size));
      size *= static_cast<std::uint64_t>(layout.cardinality[cell]);
      if (size > kMaxTableWeights) {
        return make_error("n-tuple layout: tuple " + std::to_string(t) + " has over 2^24 weights");
      }
    }
    total += size;
  }
  if (total >= (std::uint64_t{1} << 31)) return make_error("n-tuple layout: too many weights");
  net.weights_.assign(total, 0.0f);
  net.cell_first_.assign(cells + 1, 0);
  for (const auto& tuple : layout.tuples)
    for (int cell : tuple) ++net.cell_first_[cell + 1];
  for (int c = 0; c < cells; ++c) net.cell_first_[c + 1] += net.cell_first_[c];
  net.cell_tuple_.resize(net.strides_.size());
  net.cell_stride_.resize(net.strides_.size());
  std::vector<std::uint32_t> next(net.cell_first_.begin(), net.cell_first_.end() - 1);
  std::size_t k = 0;
  for (std::size_t t = 0; t < layout.tuples.size(); ++t) {
    for (int cell : layout.tuples[t]) {
      net.cell_tuple_[next[cell]] = static_cast<std::uint32_t>(t);
      net.cell_stride_[next[cell]++] = net.strides_[k++];
    }
  }
  net.layout_ = std::move(layout);
  return net;
}

void NTupleNetwork::indices(const std::uint8_t* cells, std::uint32_t* out) const {
  std::size_t k = 0;
  for (int t = 0; t < num_tuples(); ++t) {
    std::uint32_t index = offsets_[t];
    for (int cell : layout_.tuples[t]) index += cells[cell] * strides_[k++];
    out[t] = index;
  }
}

double NTupleNetwork::value(const std::uint8_t* cells) const {
  std::uint32_t idx[kMaxCells * 4];
  // Tuples beyond the stack buffer are rare (a layout from a test); use the heap.
  if (num_tuples() > static_cast<int>(std::size(idx))) {
    std::vector<std::uint32_t> heap(num_tuples());
    indices(cells, heap.data());
    return value_at(heap.data());
  }
  indices(cells, idx);
  return value_at(idx);
}

double NTupleNetwork::value_at(const std::uint32_t* indices) const {
  return std::tanh(static_cast<double>(sum(indices)));
}

std::string NTupleNetwork::serialize() const {
  std::string out(kMagic);
  put_u32(out, static_cast<std::uint32_t>(num_cells()));
  for (int c : layout_.cardinality) put_u32(out, static_cast<std::uint32_t>(c));
  put_u32(out, static_cast<std::uint32_t>(num_tuples()));
  for (const auto& tuple : layout_.tuples) {
    put_u32(out, static_cast<std::uint32_t>(tuple.size()));
    for (int cell : tuple) put_u32(out, static_cast<std::uint32_t>(cell));
  }
  put_u32(out, static_cast<std::uint32_t>(weights_.size()));
  out.reserve(out.size() + 4 * weights_.size());
  for (float w : weights_) put_u32(out, std::bit_cast<std::uint32_t>(w));
  return out;
}

Result<NTupleNetwork> NTupleNetwork::deserialize(std::string_view bytes) {
  if (bytes.substr(0, kMagic.size()) != kMagic) {
    return make_error("n-tuple weights: not a Tabula n-tuple network (bad header)");
  }
  Reader in{bytes.substr(kMagic.size())};
  NTupleLayout layout;
  const std::uint32_t cells = in.u32();
  if (cells > kMaxCells) return make_error("n-tuple weights: damaged layout (cells)");
  for (std::uint32_t i = 0; i < cells && !in.failed; ++i) {
    layout.cardinality.push_back(static_cast<int>(in.u32()));
  }
  const std::uint32_t tuples = in.u32();
  if (tuples > 4096) return make_error("n-tuple weights: damaged layout (tuples)");
  for (std::uint32_t t = 0; t < tuples && !in.failed; ++t) {
    const std::uint32_t size = in.u32();
    if (size > kMaxCells) return make_error("n-tuple weights: damaged layout (tuple size)");
    std::vector<int> tuple;
    for (std::uint32_t i = 0; i < size && !in.failed; ++i)
      tuple.push_back(static_cast<int>(in.u32()));
    layout.tuples.push_back(std::move(tuple));
  }
  if (in.failed) return make_error("n-tuple weights: truncated layout");
  auto net = create(std::move(layout));
  if (!net) return make_error("n-tuple weights: " + net.error());
  const std::uint32_t count = in.u32();
  if (in.failed || count != net->weights_.size() || in.bytes.size() != 4 * std::size_t{count}) {
    return make_error("n-tuple weights: " + std::to_string(in.bytes.size()) +
                      " bytes of weights where the layout needs " +
                      std::to_string(4 * net->weights_.size()));
  }
  for (float& w : net->weights_) w = std::bit_cast<float>(in.u32());
  return net;
}

}  // namespace tabula
