// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/scenario.hpp"

#include <cmath>

namespace anc {

std::vector<double> random_path(Rng& rng, std::size_t taps) {
  std::vector<double> h(taps);
  double energy = 0.0;
  for (std::size_t i = 0; i < taps; ++i) {
    h[i] = rng.gaussian() * std::exp(-3.0 * static_cast<double>(i) / static_cast<double>(taps));
    energy += h[i] * h[i];
  }
  const double g = 1.0 / std::sqrt(energy);
  for (double& v : h) v *= g;
  return h;
}

AncScenario make_anc_scenario(const AncScenarioOptions& o) {
  AncScenario sc;
  sc.graph = make_geometric(o.nodes, o.radius, o.seed);
  Rng rng(o.seed, 0x70617468);  // stream tag: "path"
  sc.primary = random_path(rng, o.primary_taps);
  sc.secondary = random_path(rng, o.secondary_taps);
  sc.variance.resize(o.nodes);
  for (double& v : sc.variance) v = rng.uniform(o.var_lo, o.var_hi);

  EngineConfig& c = sc.config;
  c.mode = Mode::anc_offline;
  c.nodes = o.nodes;
  c.fast_taps = o.fast_taps;
  c.slow_taps = o.slow_taps;
  c.decimation = o.decimation;
  c.phase = o.phase;
  c.mu_fast = c.mu_slow = o.mu;
  c.combination = combination_matrix(sc.graph, Combination::metropolis);
  c.secondary = {sc.secondary};
  return sc;
}

AncSignals make_anc_signals(const AncScenario& sc, std::size_t frames, std::uint64_t seed, std::uint64_t trial) {
  const std::size_t n = sc.config.nodes;
  AncSignals s;
  s.frames = frames;
  s.x.assign(n * frames, 0.0);
  s.d.assign(n * frames, 0.0);
  Rng rng(seed, trial);
  for (std::size_t k = 0; k < n; ++k) {
    const double sd = std::sqrt(sc.variance[k]);
    double* x = s.x.data() + k * frames;
    double* d = s.d.data() + k * frames;
    for (std::size_t t = 0; t < frames; ++t) x[t] = sd * rng.gaussian();
    for (std::size_t t = 0; t < frames; ++t) {
      double acc = 0.0;
      for (std::size_t j = 0; j < sc.primary.size() && j <= t; ++j) acc += sc.primary[j] * x[t - j];
      d[t] = acc;
    }
  }
  return s;
}

}  // namespace anc
