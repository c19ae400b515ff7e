// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/experiment_e4.hpp"

#include <cmath>
#include <stdexcept>

#include "anc/dsp/random.hpp"
#include "anc/sim/wiener.hpp"
#include "experiment_common.hpp"

namespace anc::experiment {
namespace {

constexpr std::uint64_t kE4FloorStream = 0x6534666c72ull;  // "e4flr"

/// d_l = p_l ∗ x, planar N × frames.
std::vector<double> primary_noise(const std::vector<std::vector<double>>& p, const std::vector<double>& x) {
  const std::size_t n = p.size(), frames = x.size();
  std::vector<double> d(n * frames, 0.0);
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t t = 0; t < frames; ++t) {
      double acc = 0.0;
      for (std::size_t j = 0; j < p[l].size() && j <= t; ++j) acc += p[l][j] * x[t - j];
      d[l * frames + t] = acc;
    }
  return d;
}

std::vector<double> white(std::uint64_t seed, std::uint64_t stream, std::size_t frames) {
  Rng rng(seed, stream);
  std::vector<double> x(frames);
  for (double& v : x) v = rng.gaussian();
  return x;
}

}  // namespace

std::vector<double> E4Scenario::floor_db() const {
  std::vector<double> out;
  for (std::size_t c = 0; c < floor_power.size(); ++c) out.push_back(10.0 * std::log10(floor_power[c] / d_power[c]));
  return out;
}

EngineConfig E4Scenario::config(Algorithm algorithm, std::size_t c) const {
  const E4Options& o = options;
  EngineConfig cfg;
  cfg.mode = Mode::anc_offline;
  cfg.nodes = o.nodes;
  cfg.fast_taps = o.fast_taps;
  cfg.slow_taps = o.slow_taps;
  cfg.decimation = o.decimation;
  cfg.mu_fast = cfg.mu_slow = o.mu;
  cfg.algorithm = algorithm;
  cfg.combination = combination_matrix(graph, Combination::metropolis);
  cfg.secondary_matrix = secondary.at(c);
  cfg.reference = true;
  return cfg;
}

E4Scenario make_e4_scenario(const E4Options& o) {
  if (o.couplings.empty()) throw std::invalid_argument("e4: no coupling values");
  if (o.iterations < 10) throw std::invalid_argument("e4: --iterations must be >= 10");
  E4Scenario sc;
  sc.options = o;
  sc.graph = make_geometric(o.nodes, o.radius, o.seed);
  sc.layout = default_room_layout(o.room, sc.graph, o.source);
  for (double coupling : o.couplings) {
    RoomPaths paths = room_paths(o.room, sc.layout, o.primary_taps, o.secondary_taps, o.primary_delay, coupling);
    if (sc.primary.empty()) sc.primary = paths.primary;
    sc.secondary.push_back(std::move(paths.secondary));
  }
  // The floor from its own record (not a trial's).
  const std::vector<double> x = white(o.seed, kE4FloorStream, o.floor_record);
  const std::vector<double> dp = primary_noise(sc.primary, x);
  std::vector<std::vector<double>> d(o.nodes);
  for (std::size_t l = 0; l < o.nodes; ++l)
    d[l].assign(dp.begin() + static_cast<std::ptrdiff_t>(l * o.floor_record),
                dp.begin() + static_cast<std::ptrdiff_t>((l + 1) * o.floor_record));
  const std::size_t skip = o.primary_taps + o.primary_delay + o.secondary_taps;
  for (std::size_t c = 0; c < o.couplings.size(); ++c) {
    const WienerResult w = coupled_wiener_floor(x, d, sc.secondary[c], sc.config(Algorithm::multichannel, c), skip);
    sc.d_power.push_back(w.d_power);
    sc.floor_power.push_back(w.floor_power);
  }
  return sc;
}

E4Result run_e4(const E4Scenario& sc, const RunOptions& run) {
  const E4Options& o = sc.options;
  const std::size_t n = o.nodes, frames = o.iterations, na = e4_algorithms().size(), nc = o.couplings.size();
  const std::size_t tail =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(o.tail_fraction * static_cast<double>(frames))));
  // Per trial: [a][c] (e² tail, d² tail, resets, diverged), then the learning
  // curves [a][frames] at the last coupling, then the primary curve.
  const std::size_t stats = na * nc * 4;
  const std::size_t size = stats + (na + 1) * frames;
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const std::vector<double> x = white(o.seed, t, frames);
    const std::vector<double> d = primary_noise(sc.primary, x);
    std::vector<double> e(n * frames);
    for (std::size_t a = 0; a < na; ++a)
      for (std::size_t c = 0; c < nc; ++c) {
        Engine<double> eng(sc.config(e4_algorithms()[a], c));
        detail::run_record(eng, x.data(), d.data(), e.data(), static_cast<double*>(nullptr), frames);
        double e2 = 0.0, d2 = 0.0;
        std::uint64_t resets = 0;
        for (std::size_t l = 0; l < n; ++l) {
          for (std::size_t i = frames - tail; i < frames; ++i) {
            e2 += e[l * frames + i] * e[l * frames + i];
            d2 += d[l * frames + i] * d[l * frames + i];
          }
          resets += eng.watchdog_resets(l);
        }
        double* s = out.data() + (a * nc + c) * 4;
        s[0] = e2;
        s[1] = d2;
        s[2] = static_cast<double>(resets);
        s[3] = (resets > 0 || !std::isfinite(e2) || !(e2 < d2)) ? 1.0 : 0.0;
        if (c + 1 == nc) {
          double* curve = out.data() + stats + a * frames;
          for (std::size_t l = 0; l < n; ++l)
            for (std::size_t i = 0; i < frames; ++i) curve[i] += e[l * frames + i] * e[l * frames + i] * inv_n;
        }
      }
    double* prim = out.data() + stats + na * frames;
    for (std::size_t l = 0; l < n; ++l)
      for (std::size_t i = 0; i < frames; ++i) prim[i] += d[l * frames + i] * d[l * frames + i] * inv_n;
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, size, trial, run.progress);
  E4Result r;
  r.trials = run.trials;
  const auto trials = static_cast<double>(run.trials);
  r.points.assign(na, std::vector<E4Point>(nc));
  for (std::size_t a = 0; a < na; ++a) {
    for (std::size_t c = 0; c < nc; ++c) {
      const double* s = mean.data() + (a * nc + c) * 4;
      E4Point& p = r.points[a][c];
      p.attenuation_db = 10.0 * std::log10(s[0] / s[1]);
      p.resets = static_cast<std::uint64_t>(std::llround(s[2] * trials));
      p.diverged_trials = static_cast<std::size_t>(std::llround(s[3] * trials));
    }
    r.learning.names.emplace_back(to_string(e4_algorithms()[a]));
    r.learning.values.emplace_back(mean.begin() + static_cast<std::ptrdiff_t>(stats + a * frames),
                                   mean.begin() + static_cast<std::ptrdiff_t>(stats + (a + 1) * frames));
  }
  r.primary.assign(mean.begin() + static_cast<std::ptrdiff_t>(stats + na * frames), mean.end());
  return r;
}

}  // namespace anc::experiment
