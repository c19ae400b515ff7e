// SPDX-License-Identifier: Apache-2.0
// E1, distributed estimation (SPEC §7): the scenario, the learning curves
// and the step-size grid.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/sim/wiener.hpp"
#include "experiment_common.hpp"

namespace anc::experiment {

using detail::kE1ScenarioStream;
using detail::run_record;

E1Scenario make_e1_scenario(const E1Options& o) {
  if (o.nodes < 1 || o.fast_taps < 1 || o.decimation < 1 || o.phase >= o.decimation || o.iterations < 1)
    throw std::invalid_argument("e1: invalid sizes (nodes, taps, decimation, phase, iterations)");
  E1Scenario sc;
  sc.options = o;
  sc.graph = make_geometric(o.nodes, o.radius, o.seed);
  Rng rng(o.seed, kE1ScenarioStream);
  sc.variance.resize(o.nodes);
  sc.snr_db.resize(o.nodes);
  for (double& v : sc.variance) v = rng.uniform(o.var_lo, o.var_hi);
  for (double& v : sc.snr_db) v = rng.uniform(o.snr_lo_db, o.snr_hi_db);
  std::vector<double> theta(o.fast_taps + o.slow_taps);
  double norm2 = 0.0;
  for (double& v : theta) {
    v = rng.gaussian();
    norm2 += v * v;
  }
  for (double& v : theta) v /= std::sqrt(norm2);
  sc.w_opt.assign(theta.begin(), theta.begin() + static_cast<std::ptrdiff_t>(o.fast_taps));
  sc.h_opt.assign(theta.begin() + static_cast<std::ptrdiff_t>(o.fast_taps), theta.end());

  EngineConfig& c = sc.config;
  c.mode = Mode::estimation;
  c.nodes = o.nodes;
  c.fast_taps = o.fast_taps;
  c.slow_taps = o.slow_taps;
  c.decimation = o.decimation;
  c.phase = o.phase;
  c.mu_fast = o.mu_fast;
  c.mu_slow = o.mu_slow;
  c.combination = combination_matrix(sc.graph, Combination::metropolis);

  // z(n) = Σ_j w_j x(n−j) + Σ_i h_i Σ_l b_l x(n − p − Δi − l), p = n − (Δm(n) + δ):
  // the output's impulse response on the white input, for each phase p.
  const std::vector<double> b = decimator_taps_for(c);
  double gain = 0.0;
  for (std::size_t p = 0; p < o.decimation; ++p) {
    std::vector<double> imp(std::max(o.fast_taps, p + o.decimation * o.slow_taps + b.size()), 0.0);
    for (std::size_t j = 0; j < o.fast_taps; ++j) imp[j] += sc.w_opt[j];
    for (std::size_t i = 0; i < o.slow_taps; ++i)
      for (std::size_t l = 0; l < b.size(); ++l) imp[p + o.decimation * i + l] += sc.h_opt[i] * b[l];
    for (double v : imp) gain += v * v;
  }
  sc.output_gain = gain / static_cast<double>(o.decimation);
  sc.noise_variance.resize(o.nodes);
  for (std::size_t k = 0; k < o.nodes; ++k)
    sc.noise_variance[k] = sc.variance[k] * sc.output_gain / std::pow(10.0, sc.snr_db[k] / 10.0);
  return sc;
}

std::vector<Variant> e1_learning_variants(const E1Scenario& sc) {
  std::vector<Variant> v;
  v.push_back({"dmlms", "DMLMS (diffusion, Metropolis)", sc.config, Kernel::f64});
  Variant cen{"centralized", "Centralized multi-rate LMS", sc.config, Kernel::f64};
  cen.config.strategy = Strategy::centralized;
  v.push_back(cen);
  Variant non{"noncooperative", "Non-cooperative multi-rate LMS", sc.config, Kernel::f64};
  non.config.combination = combination_matrix(sc.graph, Combination::none);
  v.push_back(non);
  Variant single{"single_rate_dlms", "Single-rate DLMS (M2 = 0)", sc.config, Kernel::f64};
  single.config.slow_taps = 0;
  v.push_back(single);
  Variant slow{"dmlms_slow_rate", "DMLMS, update = slow_rate", sc.config, Kernel::f64};
  slow.config.update = Update::slow_rate;
  v.push_back(slow);
  return v;
}

std::vector<double> e1_stepsize_grid() { return {0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6}; }

E1Signals make_e1_signals(const E1Scenario& sc, std::uint64_t trial) {
  const E1Options& o = sc.options;
  const std::size_t n = o.nodes, frames = o.iterations;
  E1Signals s;
  s.frames = frames;
  s.x.resize(n * frames);
  s.z.resize(n * frames);
  s.d.resize(n * frames);
  Rng rng(o.seed, trial);
  for (std::size_t k = 0; k < n; ++k) {
    const double sd = std::sqrt(sc.variance[k]);
    for (std::size_t t = 0; t < frames; ++t) s.x[k * frames + t] = sd * rng.gaussian();
  }
  const std::vector<double> b = decimator_taps_for(sc.config);
  const dsp::TwoRateShape shape{o.fast_taps, o.slow_taps, o.decimation, o.phase, b.size(), 0};
  std::vector<double> storage(dsp::TwoRateRegressor<double>::storage_size(shape));
  for (std::size_t k = 0; k < n; ++k) {
    dsp::TwoRateRegressor<double> reg(shape, b, {}, storage);
    const double sv = std::sqrt(sc.noise_variance[k]);
    for (std::size_t t = 0; t < frames; ++t) {
      const double xv = s.x[k * frames + t];
      reg.step(xv, xv);
      const double z =
          dsp::dot(sc.w_opt.data(), reg.fast(), o.fast_taps) + dsp::dot(sc.h_opt.data(), reg.slow(), o.slow_taps);
      s.z[k * frames + t] = z;
      s.d[k * frames + t] = z + sv * rng.gaussian();
    }
  }
  return s;
}

namespace {

/// Squared distance of node k's weights to [w°; h°] (missing taps count as zero).
double node_msd(const E1Scenario& sc, std::span<const double> w, std::span<const double> h) {
  double acc = 0.0;
  for (std::size_t j = 0; j < sc.w_opt.size(); ++j) {
    const double diff = sc.w_opt[j] - (j < w.size() ? w[j] : 0.0);
    acc += diff * diff;
  }
  for (std::size_t i = 0; i < sc.h_opt.size(); ++i) {
    const double diff = sc.h_opt[i] - (i < h.size() ? h[i] : 0.0);
    acc += diff * diff;
  }
  return acc;
}

void check_e1_variant(const E1Scenario& sc, const Variant& v) {
  if (v.config.mode != Mode::estimation || v.config.nodes != sc.options.nodes ||
      v.config.decimation != sc.options.decimation || v.config.phase != sc.options.phase)
    throw std::invalid_argument("e1: variant '" + v.name + "' does not match the scenario");
  if (v.kernel != Kernel::f64) throw std::invalid_argument("e1: variant '" + v.name + "' must use the f64 kernel");
}

}  // namespace

E1Result run_e1(const E1Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run) {
  for (const auto& v : variants) check_e1_variant(sc, v);
  const std::size_t n = sc.options.nodes, frames = sc.options.iterations, nv = variants.size();
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E1Signals s = make_e1_signals(sc, t);
    std::vector<double> y(n);
    for (std::size_t v = 0; v < nv; ++v) {
      Engine<double> engine(variants[v].config);
      double* emse = out.data() + (2 * v) * frames;
      double* msd = out.data() + (2 * v + 1) * frames;
      // One frame per block: the weights after each update give the MSD curve.
      for (std::size_t i = 0; i < frames; ++i) {
        BlockIo<double> io;
        io.frames = 1;
        io.x = {s.x.data() + i, frames};
        io.d = {s.d.data() + i, frames};
        io.y = {y.data(), 1};
        engine.process(io);
        double ze = 0.0, md = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          const double err = s.z[k * frames + i] - y[k];
          ze += err * err;
          md += node_msd(sc, engine.fast_weights(k), engine.slow_weights(k));
        }
        emse[i] = ze * inv_n;
        msd[i] = md * inv_n;
      }
    }
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, 2 * nv * frames, trial, run.progress);
  E1Result r;
  for (std::size_t v = 0; v < nv; ++v) {
    const auto* base = mean.data();
    r.emse.names.push_back(variants[v].name);
    r.emse.values.emplace_back(base + (2 * v) * frames, base + (2 * v + 1) * frames);
    r.msd.names.push_back(variants[v].name);
    r.msd.values.emplace_back(base + (2 * v + 1) * frames, base + (2 * v + 2) * frames);
  }
  return r;
}

StepsizeGrid run_e1_stepsize(const E1Scenario& sc, const std::vector<double>& mu, const RunOptions& run,
                             double tail_fraction) {
  if (mu.empty()) throw std::invalid_argument("e1-stepsize: empty step-size grid");
  const std::size_t n = sc.options.nodes, frames = sc.options.iterations, g = mu.size();
  const auto tail = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(tail_fraction * static_cast<double>(frames))), 1, frames);
  // Per trial and cell: the tail-mean EMSE, then the watchdog reset count.
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E1Signals s = make_e1_signals(sc, t);
    std::vector<double> y(n * frames);
    for (std::size_t i1 = 0; i1 < g; ++i1) {
      for (std::size_t i2 = 0; i2 < g; ++i2) {
        EngineConfig c = sc.config;
        c.mu_fast = mu[i1];
        c.mu_slow = mu[i2];
        Engine<double> engine(c);
        run_record(engine, s.x.data(), s.d.data(), static_cast<double*>(nullptr), y.data(), frames);
        double acc = 0.0, all = 0.0;
        for (std::size_t k = 0; k < n; ++k)
          for (std::size_t i = 0; i < frames; ++i) {
            const double err = s.z[k * frames + i] - y[k * frames + i];
            all += err * err;
            if (i >= frames - tail) acc += err * err;
          }
        std::uint32_t resets = 0;
        for (std::size_t k = 0; k < n; ++k) resets += engine.watchdog_resets(k);
        out[i1 * g + i2] = acc / static_cast<double>(n * tail);
        out[g * g + i1 * g + i2] = static_cast<double>(resets);
        out[2 * g * g + i1 * g + i2] = all / static_cast<double>(n * frames);
      }
    }
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, 3 * g * g, trial, run.progress);
  StepsizeGrid r;
  r.mu = mu;
  r.tail_fraction = tail_fraction;
  r.emse.assign(mean.begin(), mean.begin() + static_cast<std::ptrdiff_t>(g * g));
  r.emse_all.assign(mean.begin() + static_cast<std::ptrdiff_t>(2 * g * g), mean.end());
  r.resets.resize(g * g);
  for (std::size_t i = 0; i < g * g; ++i)
    r.resets[i] = static_cast<std::uint32_t>(std::lround(mean[g * g + i] * static_cast<double>(run.trials)));
  const auto best = static_cast<std::size_t>(std::min_element(r.emse.begin(), r.emse.end()) - r.emse.begin());
  r.best_fast = best / g;
  r.best_slow = best % g;
  const auto best_all =
      static_cast<std::size_t>(std::min_element(r.emse_all.begin(), r.emse_all.end()) - r.emse_all.begin());
  r.best_fast_all = best_all / g;
  r.best_slow_all = best_all % g;
  return r;
}

}  // namespace anc::experiment
