// SPDX-License-Identifier: Apache-2.0
// The Q15 engine (the host model of the fixed-point target, docs/q15.md):
// the engine_buffer example in int16 Q15, with the same configuration type.
// Signals are at about −12 dBFS; weights have post_shift = 2 of headroom.
// Exits 0 when every node attenuates by more than 10 dB.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"

int main() {
  constexpr std::size_t kNodes = 3, kBlock = 256, kBlocks = 400;
  anc::EngineConfig c;
  c.mode = anc::Mode::anc_offline;
  c.nodes = kNodes;
  c.fast_taps = 16;
  c.slow_taps = 8;
  c.decimation = 2;
  c.mu_fast = c.mu_slow = 0.05;  // Q15 step sizes must lie in [0, 1)
  c.q15_post_shift = 2;
  c.combination = anc::combination_matrix(anc::make_ring(kNodes), anc::Combination::metropolis);
  c.secondary = {{0.8, 0.4, -0.2, 0.1}};
  const std::vector<double> primary = {0.0, 0.3, 0.9, 0.5, -0.3, 0.2, 0.1};
  anc::EngineQ15 engine(c);

  std::vector<std::int16_t> x(kNodes * kBlock), d(kNodes * kBlock), e(kNodes * kBlock);
  std::vector<std::vector<double>> history(kNodes, std::vector<double>(primary.size(), 0.0));
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.08);
  auto q15 = [](double v) {
    return static_cast<std::int16_t>(std::lround(std::fmax(-1.0, std::fmin(v, 0.99997)) * 32768.0));
  };
  std::vector<double> d2(kNodes, 0.0), e2(kNodes, 0.0);
  for (std::size_t b = 0; b < kBlocks; ++b) {
    for (std::size_t k = 0; k < kNodes; ++k)
      for (std::size_t t = 0; t < kBlock; ++t) {
        auto& h = history[k];
        for (std::size_t i = h.size() - 1; i > 0; --i) h[i] = h[i - 1];
        h[0] = noise(rng);
        x[k * kBlock + t] = q15(h[0]);
        double acc = 0.0;
        for (std::size_t i = 0; i < h.size(); ++i) acc += primary[i] * h[i];
        d[k * kBlock + t] = q15(acc);
      }
    anc::BlockIoQ15 io;
    io.frames = kBlock;
    io.x = {x.data(), kBlock};
    io.d = {d.data(), kBlock};
    io.e = {e.data(), kBlock};
    engine.process(io);
    if (b >= kBlocks - 62)
      for (std::size_t i = 0; i < kNodes * kBlock; ++i) {
        d2[i / kBlock] += double(d[i]) * d[i];
        e2[i / kBlock] += double(e[i]) * e[i];
      }
  }
  bool ok = true;
  for (std::size_t k = 0; k < kNodes; ++k) {
    const double att = 10.0 * std::log10(d2[k] / e2[k]);
    std::printf("node %zu: attenuation %.1f dB (Q15)\n", k, att);
    ok = ok && att > 10.0;
  }
  return ok ? 0 : 1;
}
