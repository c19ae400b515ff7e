// SPDX-License-Identifier: Apache-2.0
// The engine on a buffer: FxDMLMS (anc_offline: the plant is simulated) on
// three nodes of a ring, float kernel, one call per block of 256 frames.
// Each node hears white noise through a primary path P; its loudspeaker
// reaches its error microphone through S. Prints the attenuation of the last
// second; exits 0 when every node attenuates by more than 10 dB.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"

int main() {
  constexpr std::size_t kNodes = 3, kBlock = 256, kBlocks = 400;
  anc::EngineConfig c;
  c.mode = anc::Mode::anc_offline;
  c.nodes = kNodes;
  c.fast_taps = 16;
  c.slow_taps = 8;
  c.decimation = 2;
  c.mu_fast = c.mu_slow = 0.01;
  c.combination = anc::combination_matrix(anc::make_ring(kNodes), anc::Combination::metropolis);
  c.secondary = {{0.8, 0.4, -0.2, 0.1}};                                     // S, one row for all nodes
  const std::vector<double> primary = {0.0, 0.3, 0.9, 0.5, -0.3, 0.2, 0.1};  // P
  anc::Engine<float> engine(c);

  // Planar buffers: channel k at k * kBlock.
  std::vector<float> x(kNodes * kBlock), d(kNodes * kBlock), e(kNodes * kBlock);
  std::vector<std::vector<float>> history(kNodes, std::vector<float>(primary.size(), 0.f));
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.f, 0.3f);
  std::vector<double> d2(kNodes, 0.0), e2(kNodes, 0.0);
  for (std::size_t b = 0; b < kBlocks; ++b) {
    for (std::size_t k = 0; k < kNodes; ++k)
      for (std::size_t t = 0; t < kBlock; ++t) {
        auto& h = history[k];
        for (std::size_t i = h.size() - 1; i > 0; --i) h[i] = h[i - 1];
        h[0] = x[k * kBlock + t] = noise(rng);
        double acc = 0.0;
        for (std::size_t i = 0; i < h.size(); ++i) acc += primary[i] * h[i];
        d[k * kBlock + t] = static_cast<float>(acc);
      }
    anc::BlockIo<float> io;
    io.frames = kBlock;
    io.x = {x.data(), kBlock};
    io.d = {d.data(), kBlock};
    io.e = {e.data(), kBlock};
    engine.process(io);     // real-time safe: no allocation, lock or system call
    if (b >= kBlocks - 62)  // about the last second at 16 kHz
      for (std::size_t i = 0; i < kNodes * kBlock; ++i) {
        d2[i / kBlock] += double(d[i]) * d[i];
        e2[i / kBlock] += double(e[i]) * e[i];
      }
  }
  bool ok = true;
  for (std::size_t k = 0; k < kNodes; ++k) {
    const double att = 10.0 * std::log10(d2[k] / e2[k]);
    std::printf("node %zu: attenuation %.1f dB\n", k, att);
    ok = ok && att > 10.0;
  }
  std::printf("kernel %s\n", engine.kernel_name());
  return ok ? 0 : 1;
}
