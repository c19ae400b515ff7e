// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the engine driven by a random valid configuration (from
// the first bytes: nodes, filter lengths, Δ, δ, μ up to unstable, NLMS,
// leakage, update mode, kernel, reference or optimized path, block size,
// secondary path) and random signals (the rest, with NaN, Inf and huge values
// among them). Properties: no crash or sanitizer report, and every output of
// the float engines finite (the watchdog's promise) whatever the input.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <type_traits>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "anc/engine/validate.hpp"

namespace {

struct Bytes {
  const std::uint8_t* p;
  std::size_t n, at = 0;
  std::uint8_t next() { return at < n ? p[at++] : 0; }
  bool empty() const { return at >= n; }
};

/// A sample from two bytes: mostly moderate values, some special ones.
double sample(Bytes& b) {
  const std::uint8_t tag = b.next();
  const auto v = static_cast<std::int8_t>(b.next());
  switch (tag) {
    case 0xFF:
      return std::numeric_limits<double>::quiet_NaN();
    case 0xFE:
      return std::numeric_limits<double>::infinity();
    case 0xFD:
      return -std::numeric_limits<double>::infinity();
    case 0xFC:
      return 1e30 * v;
    default:
      return (tag & 1 ? 4.0 : 0.5) * v / 128.0;
  }
}

template <class T, class Eng>
void run(Eng& engine, Bytes& b, std::size_t nodes, std::size_t block) {
  const std::size_t frames = std::min<std::size_t>(2048, 4 * block + (b.n - b.at) / (4 * nodes) + 1);
  std::vector<T> x(nodes * frames), d(nodes * frames), e(nodes * frames), y(nodes * frames);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if constexpr (std::is_floating_point_v<T>) {
      x[i] = static_cast<T>(sample(b));
      d[i] = static_cast<T>(sample(b));
    } else {
      x[i] = static_cast<T>(static_cast<std::int16_t>(b.next() | (b.next() << 8)));
      d[i] = static_cast<T>(static_cast<std::int16_t>(b.next() | (b.next() << 8)));
    }
  }
  for (std::size_t t = 0; t < frames; t += block) {
    anc::BlockIo<T> io;
    io.frames = std::min(block, frames - t);
    io.x = {x.data() + t, frames};
    io.d = {d.data() + t, frames};
    io.e = {e.data() + t, frames};
    io.y = {y.data() + t, frames};
    engine.process(io);
  }
  if constexpr (std::is_floating_point_v<T>) {
    for (std::size_t i = 0; i < e.size(); ++i)
      if (!std::isfinite(e[i]) || !std::isfinite(y[i])) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b{data, size};
  anc::EngineConfig c;
  c.mode = anc::Mode::anc_offline;
  c.nodes = 1 + b.next() % 4;
  c.fast_taps = 1 + b.next() % 16;
  c.slow_taps = b.next() % 9;
  c.decimation = 1 + b.next() % 4;
  c.phase = b.next() % c.decimation;
  const std::uint8_t flags = b.next();
  c.normalized = flags & 1;
  c.update = flags & 2 ? anc::Update::slow_rate : anc::Update::every_sample;
  c.reference = flags & 4;
  const int kernel = (flags >> 3) % 3;  // f32, f64, q15
  c.leakage = flags & 32 ? 0.01 * (b.next() % 10) : 0.0;
  // μ from 1e-4 to 100: stable, marginal and divergent.
  c.mu_fast = 1e-4 * std::pow(10.0, b.next() % 7);
  c.mu_slow = 1e-4 * std::pow(10.0, b.next() % 7);
  if (kernel == 2) c.mu_fast = std::min(c.mu_fast, 0.5), c.mu_slow = std::min(c.mu_slow, 0.5);
  c.combination = anc::combination_matrix(anc::make_ring(c.nodes), anc::Combination::metropolis);
  std::vector<double> s(1 + b.next() % 6);
  for (double& v : s) v = (static_cast<std::int8_t>(b.next())) / 128.0;
  c.secondary = {s};
  const std::size_t block = 1 + b.next() % 64;
  const auto format = kernel == 2 ? anc::SampleFormat::q15 : anc::SampleFormat::floating;
  if (anc::find_config_issue(c, format)) return 0;  // only valid configurations
  if (kernel == 0) {
    anc::Engine<float> engine(c);
    run<float>(engine, b, c.nodes, block);
  } else if (kernel == 1) {
    anc::Engine<double> engine(c);
    run<double>(engine, b, c.nodes, block);
  } else {
    anc::EngineQ15 engine(c);
    run<std::int16_t>(engine, b, c.nodes, block);
  }
  return 0;
}
