// SPDX-License-Identifier: Apache-2.0
// Synthetic scenarios of the paper's experiments (§7): random acoustic paths,
// per-node noise sources, and the E3 ANC set-up. Deterministic in the seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"

namespace anc {

/// Random FIR of `taps` Gaussian taps under the envelope exp(−3 i / taps)
/// (about −26 dB at the last tap), scaled to unit energy.
std::vector<double> random_path(Rng& rng, std::size_t taps);

/// The E3 ANC scenario: network, paths and per-node source variances.
struct AncScenario {
  Graph graph;
  std::vector<double> primary;    // P, common to all nodes
  std::vector<double> secondary;  // S, common to all nodes (ŝ = s)
  std::vector<double> variance;   // σ²_k of each node's white source
  EngineConfig config;            // anc_offline, Metropolis, the E3 sizes
};

struct AncScenarioOptions {
  std::size_t nodes = 10;
  double radius = 0.45;
  std::size_t fast_taps = 16, slow_taps = 8, decimation = 2, phase = 0;
  std::size_t primary_taps = 16, secondary_taps = 8;
  double mu = 0.005;
  double var_lo = 0.5, var_hi = 1.5;
  std::uint64_t seed = 1;
};

AncScenario make_anc_scenario(const AncScenarioOptions& opt);

/// Per-node signals of one trial: x_k white with variance σ²_k, d_k = P ∗ x_k.
/// Planar: node k's samples at [k·frames, (k+1)·frames).
struct AncSignals {
  std::size_t frames = 0;
  std::vector<double> x, d;
};
AncSignals make_anc_signals(const AncScenario& sc, std::size_t frames, std::uint64_t seed, std::uint64_t trial);

}  // namespace anc
