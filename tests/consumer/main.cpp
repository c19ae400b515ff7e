// SPDX-License-Identifier: Apache-2.0
// The consumer of an installed anc (tests/consumer/CMakeLists.txt, or
// pkg-config anc-engine): runs anc::Engine<double> on one block of a system
// identification (two nodes, no cooperation, single rate, plain LMS) and
// compares every residual sample with an independent LMS written here from
// the textbook recursion. Exit 0 when they agree within 1e-12 and the
// weights approach the unknown system; 1 otherwise (the first mismatch on
// stderr).
#include <cmath>
#include <cstdio>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/version.hpp"

namespace {

constexpr std::size_t kNodes = 2, kTaps = 4, kFrames = 4000;
constexpr double kMu = 0.05;
constexpr double kSystem[kNodes][kTaps] = {{0.5, -0.25, 0.125, 0.0625}, {-0.3, 0.2, 0.1, -0.05}};

// A fixed-seed uniform noise in [-0.5, 0.5) (LCG; the same on every platform).
double noise(unsigned& state) {
  state = state * 1664525u + 1013904223u;
  return static_cast<double>(state >> 8) / 16777216.0 - 0.5;
}

}  // namespace

int main() {
  // x_k: white noise; d_k = system_k * x_k (no measurement noise).
  std::vector<double> x(kNodes * kFrames), d(kNodes * kFrames, 0.0), e(kNodes * kFrames);
  unsigned seed = 12345u;
  for (auto& v : x) v = noise(seed);
  for (std::size_t k = 0; k < kNodes; ++k)
    for (std::size_t t = 0; t < kFrames; ++t)
      for (std::size_t i = 0; i < kTaps && i <= t; ++i) d[k * kFrames + t] += kSystem[k][i] * x[k * kFrames + t - i];

  anc::EngineConfig c;
  c.mode = anc::Mode::estimation;
  c.nodes = kNodes;
  c.fast_taps = kTaps;
  c.slow_taps = 0;
  c.decimation = 1;
  c.mu_fast = kMu;
  anc::Engine<double> engine(c);
  anc::BlockIo<double> io;
  io.frames = kFrames;
  io.x = {x.data(), kFrames};
  io.d = {d.data(), kFrames};
  io.e = {e.data(), kFrames};
  engine.process(io);

  // The reference: e(t) = d(t) - w·x(t), then w += mu e(t) x(t).
  int bad = 0;
  for (std::size_t k = 0; k < kNodes; ++k) {
    std::vector<double> w(kTaps, 0.0);
    for (std::size_t t = 0; t < kFrames; ++t) {
      double y = 0.0;
      for (std::size_t i = 0; i < kTaps && i <= t; ++i) y += w[i] * x[k * kFrames + t - i];
      const double ref = d[k * kFrames + t] - y;
      for (std::size_t i = 0; i < kTaps && i <= t; ++i) w[i] += kMu * ref * x[k * kFrames + t - i];
      if (std::fabs(e[k * kFrames + t] - ref) > 1e-12 && bad++ == 0)
        std::fprintf(stderr, "consumer: node %zu sample %zu: engine e = %.17g, reference %.17g\n", k, t,
                     e[k * kFrames + t], ref);
    }
    const auto wk = engine.fast_weights(k);
    for (std::size_t i = 0; i < kTaps; ++i)
      if (std::fabs(wk[i] - kSystem[k][i]) > 1e-3 && bad++ == 0)
        std::fprintf(stderr, "consumer: node %zu weight %zu = %.6g, system %.6g\n", k, i, wk[i], kSystem[k][i]);
  }
  std::printf("consumer: anc %s, %zu nodes x %zu frames, kernel %s: %s\n", anc::kVersion, kNodes, kFrames,
              engine.kernel_name(), bad ? "MISMATCH" : "matches the reference LMS");
  return bad ? 1 : 0;
}
