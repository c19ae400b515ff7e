// SPDX-License-Identifier: Apache-2.0
// E4 (beyond the paper): acoustic coupling. One noise source and N ANC nodes
// in a shoebox room (the image-source model, anc/sim/image_source.hpp); the
// reference x is the source signal, wired to every node; every loudspeaker
// reaches every error microphone through s_lk, the cross paths scaled by
// the coupling. For each coupling value the four controllers of SPEC §12
// (fxdmlms, adfxlms, multichannel, none) run on the same trials, beside the
// multichannel Wiener floor; at coupling 1 their learning curves are kept.
//
// Determinism: the room layout is a function of the seed (the geometric
// graph's positions); trial t draws x from Rng(seed, t). Analysis code:
// allocates and may throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/sim/image_source.hpp"

namespace anc::experiment {

struct E4Options {
  std::size_t nodes = 8;
  double radius = 0.5;  // geometric graph in the unit square
  std::uint64_t seed = 7;
  ShoeboxRoom room{{6.0, 4.0, 3.0}, 0.5, 2, 2000.0, 343.0, 8};
  Point3 source{1.0, 1.2, 1.5};
  std::size_t primary_taps = 128, secondary_taps = 64, primary_delay = 0;
  std::size_t fast_taps = 16, slow_taps = 8, decimation = 2;
  double mu = 0.02;  // μ1 = μ2; multichannel uses μ/N (SPEC §12)
  std::vector<double> couplings{0.0, 0.25, 0.5, 0.75, 1.0};
  std::size_t iterations = 40000;
  std::size_t floor_record = 20000;  // samples of the Wiener floor's record
  double tail_fraction = 0.1;        // the steady state: the last 10 %
};

struct E4Scenario {
  E4Options options;
  Graph graph;
  RoomLayout layout;
  std::vector<std::vector<double>> primary;  // p_l (with the bulk delay)
  /// The plant's matrix at each coupling value (N² rows l·N + k).
  std::vector<std::vector<std::vector<double>>> secondary;
  std::vector<double> d_power;      // Σ_l E[d_l²] per unit source power
  std::vector<double> floor_power;  // the multichannel Wiener floor, per coupling (same units)
  std::vector<double> floor_db() const;
  /// The engine configuration of `algorithm` at coupling index c.
  EngineConfig config(Algorithm algorithm, std::size_t c) const;
};

E4Scenario make_e4_scenario(const E4Options& options);

/// The controllers E4 runs, in order.
inline const std::vector<Algorithm>& e4_algorithms() {
  static const std::vector<Algorithm> a{Algorithm::fxdmlms, Algorithm::adfxlms, Algorithm::multichannel,
                                        Algorithm::none};
  return a;
}

struct E4Point {
  double attenuation_db = 0.0;      // 10 log10(Σ_l e_l² / Σ_l d_l²) over the steady state, all trials
  std::uint64_t resets = 0;         // watchdog resets over trials and nodes
  std::size_t diverged_trials = 0;  // trials with a reset, or a steady state not below d
};

struct E4Result {
  std::vector<std::vector<E4Point>> points;  // [algorithm][coupling]
  Curves learning;                           // at the last coupling value: ρ(n) per algorithm
  std::vector<double> primary;               // (1/N) Σ_l d_l(n)² at that coupling
  std::size_t trials = 0;
};

E4Result run_e4(const E4Scenario& sc, const RunOptions& run);

}  // namespace anc::experiment
