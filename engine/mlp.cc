#include "engine/mlp.h"

#include <bit>
#include <cmath>

#include <Eigen/Dense>

#include "engine/ntuple.h"
#include "engine/rng.h"

namespace tabula {
namespace {

constexpr std::string_view kMagic = "TBMLP1";  // format version 1

using Sums = Eigen::Matrix<float, Mlp::kHidden1, 1>;
using Hidden2 = Eigen::Matrix<float, Mlp::kHidden2, 1>;
using Layer2 = Eigen::Matrix<float, Mlp::kHidden2, Mlp::kHidden1>;

// NNUE's clipped ReLU, and where its gradient is not zero.
template <class V>
auto clipped(const V& x) {
  return x.cwiseMax(0.0f).cwiseMin(1.0f);
}
template <class V>
auto active(const V& x) {
  return ((x.array() > 0.0f) && (x.array() < 1.0f)).template cast<float>().matrix();
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}

std::uint32_t get_u32(std::string_view bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{static_cast<unsigned char>(bytes[i])} << (8 * i);
  return v;
}

}  // namespace

Result<Mlp> Mlp::create(std::vector<int> cardinality, std::uint64_t seed) {
  const int cells = static_cast<int>(cardinality.size());
  if (cells < 1 || cells > kMaxCells) {
    return make_error("MLP: " + std::to_string(cells) + " cells (1.." + std::to_string(kMaxCells) +
                      " allowed)");
  }
  Mlp net;
  net.cell_first_.push_back(0);
  for (int c : cardinality) {
    if (c < 1 || c > 256) return make_error("MLP: a cell cardinality must be 1..256");
    net.cell_first_.push_back(net.cell_first_.back() + static_cast<std::uint32_t>(c));
  }
  net.cardinality_ = std::move(cardinality);
  net.weights_.assign(net.b3() + 1, 0.0f);
  // Each first-layer sum adds one column per cell: a spread of about 0.5
  // around a bias of 0.5 keeps the clipped ReLUs in their linear range (and
  // the second layer's the same), so every unit learns from the start.
  Rng rng(seed);
  const auto uniform = [&](double radius) {
    return static_cast<float>((2 * rng.uniform() - 1) * radius);
  };
  const double r1 = std::sqrt(0.75 / cells);
  for (std::size_t i = 0; i < net.b1(); ++i) net.weights_[i] = uniform(r1);
  for (std::size_t i = net.b1(); i < net.w2(); ++i) net.weights_[i] = 0.5f;
  const double r2 = std::sqrt(3.0 / kHidden1);
  for (std::size_t i = net.w2(); i < net.b2(); ++i) net.weights_[i] = uniform(r2);
  for (std::size_t i = net.b2(); i < net.w3(); ++i) net.weights_[i] = 0.5f;
  return net;  // w3 and b3 zero: the value of every position is 0
}

void Mlp::accumulate(const std::uint8_t* cells, float* out) const {
  Eigen::Map<Sums> sums(out);
  sums = Eigen::Map<const Sums>(weights_.data() + b1());
  for (int c = 0; c < num_cells(); ++c) sums += Eigen::Map<const Sums>(column(c, cells[c]));
}

double Mlp::accumulated_value(const float* sums) const {
  const Sums h1 = clipped(Eigen::Map<const Sums>(sums));
  const Hidden2 h2 = clipped(Eigen::Map<const Layer2>(weights_.data() + w2()) * h1 +
                             Eigen::Map<const Hidden2>(weights_.data() + b2()));
  const float out = Eigen::Map<const Hidden2>(weights_.data() + w3()).dot(h2) + weights_[b3()];
  return std::tanh(static_cast<double>(out));
}

double Mlp::value(const std::uint8_t* cells) const {
  alignas(32) float sums[kHidden1];
  accumulate(cells, sums);
  return accumulated_value(sums);
}

void Mlp::features(const std::uint8_t* cells, Feature* out) const {
  std::copy(cells, cells + num_cells(), out);
}

void Mlp::add_gradient(const std::uint8_t* cells, float scale) {
  // Forward, keeping what the backward pass needs.
  alignas(32) float raw[kHidden1];
  accumulate(cells, raw);
  const Eigen::Map<const Sums> a1(raw);
  const Sums h1 = clipped(a1);
  Eigen::Map<Layer2> layer2(weights_.data() + w2());
  Eigen::Map<Hidden2> bias2(weights_.data() + b2());
  Eigen::Map<Hidden2> output(weights_.data() + w3());
  const Hidden2 a2 = layer2 * h1 + bias2;
  const Hidden2 h2 = clipped(a2);
  const double v = std::tanh(static_cast<double>(output.dot(h2) + weights_[b3()]));
  // Backward: d value / d out = 1 - v^2 (tanh), then the chain rule through
  // each layer, from the weights before this step.
  const auto d_out = static_cast<float>((1 - v * v) * scale);
  const Hidden2 d_a2 = (output * d_out).cwiseProduct(active(a2));
  // Coefficient-wise (lazyProduct): Eigen's row-major GEMV trips a false
  // -Waggressive-loop-optimizations in GCC 12 at this size.
  const Sums d_a1 = layer2.transpose().lazyProduct(d_a2).cwiseProduct(active(a1));
  output += d_out * h2;
  weights_[b3()] += d_out;
  layer2 += d_a2 * h1.transpose();
  bias2 += d_a2;
  Eigen::Map<Sums>(weights_.data() + b1()) += d_a1;
  for (int c = 0; c < num_cells(); ++c) {
    Eigen::Map<Sums>(column(c, cells[c])) += d_a1;
  }
}

std::string Mlp::serialize() const {
  std::string out(kMagic);
  put_u32(out, static_cast<std::uint32_t>(kHidden1));
  put_u32(out, static_cast<std::uint32_t>(kHidden2));
  put_u32(out, static_cast<std::uint32_t>(num_cells()));
  for (int c : cardinality_) put_u32(out, static_cast<std::uint32_t>(c));
  put_u32(out, static_cast<std::uint32_t>(weights_.size()));
  out.reserve(out.size() + 4 * weights_.size());
  for (float w : weights_) put_u32(out, std::bit_cast<std::uint32_t>(w));
  return out;
}

bool Mlp::is_mlp(std::string_view bytes) {
  return bytes.starts_with(kMagic);
}

Result<Mlp> Mlp::deserialize(std::string_view bytes) {
  if (!is_mlp(bytes)) return make_error("MLP weights: not a Tabula MLP (bad header)");
  bytes.remove_prefix(kMagic.size());
  if (bytes.size() < 12) return make_error("MLP weights: truncated header");
  const std::uint32_t hidden1 = get_u32(bytes), hidden2 = get_u32(bytes.substr(4));
  if (hidden1 != kHidden1 || hidden2 != kHidden2) {
    return make_error("MLP weights: hidden layers of " + std::to_string(hidden1) + " and " +
                      std::to_string(hidden2) + " units where this Tabula has " +
                      std::to_string(kHidden1) + " and " + std::to_string(kHidden2));
  }
  const std::uint32_t cells = get_u32(bytes.substr(8));
  bytes.remove_prefix(12);
  if (cells < 1 || cells > kMaxCells) return make_error("MLP weights: damaged layout (cells)");
  if (bytes.size() < 4 * (std::size_t{cells} + 1))
    return make_error("MLP weights: truncated layout");
  std::vector<int> cardinality;
  for (std::uint32_t i = 0; i < cells; ++i) {
    cardinality.push_back(static_cast<int>(get_u32(bytes)));
    bytes.remove_prefix(4);
  }
  auto net = create(std::move(cardinality));
  if (!net) return make_error("MLP weights: " + net.error());
  const std::uint32_t count = get_u32(bytes);
  bytes.remove_prefix(4);
  if (count != net->weights_.size() || bytes.size() != 4 * std::size_t{count}) {
    return make_error("MLP weights: " + std::to_string(bytes.size()) +
                      " bytes of weights where the layout needs " +
                      std::to_string(4 * net->weights_.size()));
  }
  for (float& w : net->weights_) {
    w = std::bit_cast<float>(get_u32(bytes));
    bytes.remove_prefix(4);
  }
  return net;
}

}  // namespace tabula
