// SPDX-License-Identifier: Apache-2.0
// E3, active noise control (SPEC §7): the scenario with its Wiener floors,
// the residual learning curves of every variant and kernel, and the sweep
// over the step size with the search for FxDMLMS's stability limit.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/sim/wiener.hpp"
#include "experiment_common.hpp"

namespace anc::experiment {

using detail::kE3ErrorNoiseStream;
using detail::kE3ErrorSnrStream;
using detail::kE3FloorStream;
using detail::run_record;

double E3Scenario::mean_floor() const {
  double a = 0.0;
  for (double v : floor_power) a += v;
  return a / static_cast<double>(floor_power.size());
}
double E3Scenario::mean_floor_single() const {
  double a = 0.0;
  for (double v : floor_power_single) a += v;
  return a / static_cast<double>(floor_power_single.size());
}
double E3Scenario::mean_d_power() const {
  double a = 0.0;
  for (double v : d_power) a += v;
  return a / static_cast<double>(d_power.size());
}

std::vector<std::complex<double>> fir_zeros(std::span<const double> taps) {
  std::size_t len = taps.size();
  while (len > 0 && taps[len - 1] == 0.0) --len;  // trailing zeros are poles at 0 of z^{-j}, not zeros
  std::size_t first = 0;
  while (first < len && taps[first] == 0.0) ++first;  // leading zeros are pure delays
  if (len - first < 2) return {};
  const auto deg = static_cast<Eigen::Index>(len - first - 1);
  // Monic polynomial z^deg + a_1 z^{deg−1} + … + a_deg, a_i = b_{first+i} / b_first.
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(deg, deg);
  for (Eigen::Index i = 0; i < deg; ++i) companion(0, i) = -taps[first + 1 + static_cast<std::size_t>(i)] / taps[first];
  for (Eigen::Index i = 1; i < deg; ++i) companion(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, false);
  std::vector<std::complex<double>> z(solver.eigenvalues().data(), solver.eigenvalues().data() + deg);
  std::sort(z.begin(), z.end(), [](auto a, auto b) {
    if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
    if (a.real() != b.real()) return a.real() < b.real();
    return a.imag() < b.imag();
  });
  return z;
}

E3Scenario make_e3_scenario(const E3Options& o) {
  if (o.iterations < 1) throw std::invalid_argument("e3: iterations must be >= 1");
  E3Scenario sc;
  sc.options = o;
  sc.anc = make_anc_scenario(o.scenario);
  const std::size_t n = sc.anc.config.nodes;
  EngineConfig single = sc.anc.config;
  single.slow_taps = 0;
  // The floor record: independent of every trial (its own stream), long
  // enough that the estimated R, p are close to their expectations.
  AncScenario floor_sc = sc.anc;
  const AncSignals rec = make_anc_signals(floor_sc, o.floor_record, o.scenario.seed, kE3FloorStream);
  const std::size_t skip = 256;
  for (std::size_t k = 0; k < n; ++k) {
    std::span<const double> x(rec.x.data() + k * rec.frames, rec.frames);
    std::span<const double> d(rec.d.data() + k * rec.frames, rec.frames);
    const WienerResult two = anc_wiener_floor(x, d, sc.anc.secondary, sc.anc.config, skip);
    const WienerResult one = anc_wiener_floor(x, d, sc.anc.secondary, single, skip);
    sc.d_power.push_back(two.d_power);
    sc.floor_power.push_back(two.floor_power);
    sc.floor_power_single.push_back(one.floor_power);
  }
  if (o.error_noise) {
    if (!std::isfinite(o.error_snr_lo_db) || !std::isfinite(o.error_snr_hi_db) || o.error_snr_lo_db > o.error_snr_hi_db)
      throw std::invalid_argument("e3: --error-snr needs finite dB values with lo <= hi");
    double p_energy = 0.0;
    for (double v : sc.anc.primary) p_energy += v * v;
    Rng rng(o.scenario.seed, kE3ErrorSnrStream);
    for (std::size_t k = 0; k < n; ++k) {
      const double snr = rng.uniform(o.error_snr_lo_db, o.error_snr_hi_db);
      sc.error_snr_db.push_back(snr);
      sc.error_noise_variance.push_back(sc.anc.variance[k] * p_energy / std::pow(10.0, snr / 10.0));
    }
  }
  sc.secondary_zeros = fir_zeros(sc.anc.secondary);
  sc.secondary_minimum_phase = std::all_of(sc.secondary_zeros.begin(), sc.secondary_zeros.end(),
                                           [](std::complex<double> z) { return std::abs(z) < 1.0; });
  return sc;
}

E3Trial make_e3_trial(const E3Scenario& sc, std::uint64_t trial) {
  const std::size_t frames = sc.options.iterations;
  E3Trial t;
  t.signals = make_anc_signals(sc.anc, frames, sc.options.scenario.seed, trial);
  if (sc.error_noise_variance.empty()) return t;
  t.error_noise.resize(t.signals.d.size());
  Rng rng(sc.options.scenario.seed, kE3ErrorNoiseStream + trial);
  for (std::size_t k = 0; k < sc.error_noise_variance.size(); ++k) {
    const double sd = std::sqrt(sc.error_noise_variance[k]);
    for (std::size_t i = 0; i < frames; ++i) t.error_noise[k * frames + i] = sd * rng.gaussian();
  }
  return t;
}

std::vector<Variant> e3_learning_variants(const E3Scenario& sc) {
  std::vector<Variant> v;
  v.push_back({"fxdmlms", "FxDMLMS (diffusion, two-rate)", sc.anc.config, Kernel::f64});
  Variant single{"fxdlms_single_rate", "FxDLMS single-rate (M2 = 0)", sc.anc.config, Kernel::f64};
  single.config.slow_taps = 0;
  v.push_back(single);
  Variant non{"fxlms_noncooperative", "Non-cooperative two-rate FxLMS", sc.anc.config, Kernel::f64};
  non.config.combination = combination_matrix(sc.anc.graph, Combination::none);
  v.push_back(non);
  return v;
}

std::vector<Variant> e3_kernel_variants(const E3Scenario& sc) {
  return {{"fxdmlms_f64", "FxDMLMS, f64 kernels", sc.anc.config, Kernel::f64},
          {"fxdmlms_f32", "FxDMLMS, f32 kernels", sc.anc.config, Kernel::f32},
          {"fxdmlms_q15", "FxDMLMS, Q15 kernels", sc.anc.config, Kernel::q15}};
}

std::vector<Variant> e3_learning_experiment_variants(const E3Scenario& sc) {
  std::vector<Variant> v = e3_learning_variants(sc);
  for (auto& k : e3_kernel_variants(sc))
    if (k.kernel != Kernel::f64) v.push_back(k);
  return v;
}

const std::vector<std::string>& experiment_names() {
  static const std::vector<std::string> names = {"e1-topology", "e1-stepsize", "e1-learning", "e3-topology",
                                                 "e3-learning", "e3-stepsize", "e4-coupling", "path-change"};
  return names;
}

std::vector<Variant> e3_stepsize_variants(const E3Scenario& sc) {
  std::vector<Variant> v = e3_learning_variants(sc);  // fxdmlms, fxdlms_single_rate, fxlms_noncooperative
  Variant cen{"centralized", "Centralized FxLMS (fusion centre)", sc.anc.config, Kernel::f64};
  cen.config.strategy = Strategy::centralized;
  return {v[0], cen, v[2], v[1]};
}

namespace {

/// The error microphone's signal d_k + v_k (v_k = 0 without error noise).
double measured(const E3Trial& t, std::size_t i) {
  return t.error_noise.empty() ? t.signals.d[i] : t.signals.d[i] + t.error_noise[i];
}
/// The acoustic residual e_k − v_k from the measured one.
double acoustic(const E3Trial& t, std::size_t i, double e) { return t.error_noise.empty() ? e : e - t.error_noise[i]; }

/// Acoustic residual power (1/N) Σ_k e_k(n)² of one run into `rho`; returns
/// the watchdog resets summed over the nodes.
template <class T>
std::uint32_t anc_residual(const EngineConfig& c, const E3Trial& t, double* rho) {
  const AncSignals& s = t.signals;
  const std::size_t n = c.nodes, frames = s.frames;
  std::vector<T> x(s.x.begin(), s.x.end()), d(n * frames), e(n * frames);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<T>(measured(t, i));
  Engine<T> engine(c);
  run_record(engine, x.data(), d.data(), e.data(), static_cast<T*>(nullptr), frames);
  const double inv_n = 1.0 / static_cast<double>(n);
  std::uint32_t resets = 0;
  for (std::size_t k = 0; k < n; ++k) resets += engine.watchdog_resets(k);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double v = acoustic(t, k * frames + i, static_cast<double>(e[k * frames + i]));
      acc += v * v;
    }
    rho[i] = acc * inv_n;
  }
  return resets;
}

/// The Q15 engine on the same record. The sources' variances (0.5–1.5) exceed
/// full scale, so the signals enter at kQ15Gain (−20 dBFS) and μ is scaled by
/// 1/kQ15Gain² so that μσ² — speed and misadjustment — equals the float runs';
/// the residual is scaled back by 1/kQ15Gain² so every curve is in d's units.
constexpr double kQ15Gain = 0.1;

std::uint32_t anc_residual_q15(EngineConfig c, const E3Trial& t, double* rho) {
  const AncSignals& s = t.signals;
  const std::size_t n = c.nodes, frames = s.frames;
  c.mu_fast /= kQ15Gain * kQ15Gain;
  c.mu_slow /= kQ15Gain * kQ15Gain;
  std::vector<std::int16_t> x(n * frames), d(n * frames), e(n * frames);
  bool in_range = true;  // at −20 dBFS a clipped sample is an 8σ event; saturating is fine
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = dsp::to_q15(kQ15Gain * s.x[i], in_range);
    d[i] = dsp::to_q15(kQ15Gain * measured(t, i), in_range);
  }
  EngineQ15 engine(c);
  BlockIoQ15 io;
  io.frames = frames;
  io.x = {x.data(), frames};
  io.d = {d.data(), frames};
  io.e = {e.data(), frames};
  engine.process(io);
  const double inv = 1.0 / (static_cast<double>(n) * kQ15Gain * kQ15Gain);
  std::uint32_t resets = 0;
  for (std::size_t k = 0; k < n; ++k) resets += engine.watchdog_resets(k);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      // In d's units times kQ15Gain, like the Q15 signals.
      const double v = acoustic(t, k * frames + i, dsp::from_q15(e[k * frames + i]) / kQ15Gain) * kQ15Gain;
      acc += v * v;
    }
    rho[i] = acc * inv;
  }
  return resets;
}

std::uint32_t run_anc_trial(const Variant& v, const E3Trial& t, double* rho) {
  switch (v.kernel) {
    case Kernel::f64:
      return anc_residual<double>(v.config, t, rho);
    case Kernel::f32:
      return anc_residual<float>(v.config, t, rho);
    case Kernel::q15:
      return anc_residual_q15(v.config, t, rho);
  }
  throw std::invalid_argument("e3: kernel " + std::string(to_string(v.kernel)) + " is not available");
}

void check_e3_variant(const E3Scenario& sc, const Variant& v) {
  if (v.config.mode != Mode::anc_offline || v.config.nodes != sc.anc.config.nodes)
    throw std::invalid_argument("e3: variant '" + v.name + "' does not match the scenario");
}

}  // namespace

E3Result run_e3(const E3Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run) {
  E3Result r;
  std::vector<const Variant*> active;
  for (const auto& v : variants) {
    check_e3_variant(sc, v);
    if (kernel_available(v.kernel)) {
      active.push_back(&v);
    } else {
      r.skipped.push_back(v.name);
    }
  }
  const std::size_t n = sc.anc.config.nodes, frames = sc.options.iterations, nv = active.size();
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E3Trial tr = make_e3_trial(sc, t);
    const AncSignals& s = tr.signals;
    for (std::size_t v = 0; v < nv; ++v) (void)run_anc_trial(*active[v], tr, out.data() + v * frames);
    double* prim = out.data() + nv * frames;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < frames; ++i) prim[i] += s.d[k * frames + i] * s.d[k * frames + i] * inv_n;
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, (nv + 1) * frames, trial, run.progress);
  for (std::size_t v = 0; v < nv; ++v) {
    r.residual.names.push_back(active[v]->name);
    r.residual.values.emplace_back(mean.begin() + static_cast<std::ptrdiff_t>(v * frames),
                                   mean.begin() + static_cast<std::ptrdiff_t>((v + 1) * frames));
  }
  r.primary.assign(mean.begin() + static_cast<std::ptrdiff_t>(nv * frames), mean.end());
  return r;
}

// ------------------------------------------------------ E3 step sizes ------

std::vector<double> log_grid(double lo, double hi, std::size_t per_octave) {
  if (!(lo > 0.0) || !(hi >= lo) || !std::isfinite(hi) || per_octave < 1)
    throw std::invalid_argument("log_grid: needs 0 < lo <= hi and per_octave >= 1");
  std::vector<double> g;
  for (std::size_t i = 0;; ++i) {
    const double v = lo * std::exp2(static_cast<double>(i) / static_cast<double>(per_octave));
    if (v >= hi * (1.0 - 1e-9)) break;
    g.push_back(v);
  }
  g.push_back(hi);
  return g;
}

const std::vector<E3SweepPoint>& E3Sweep::at(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return points[i];
  throw std::invalid_argument("e3-stepsize: no curve named '" + name + "'");
}

namespace {

double window_mean(const double* v, std::size_t from, std::size_t to) {
  return std::accumulate(v + from, v + to, 0.0) / static_cast<double>(to - from);
}

/// The divergence test of E3SweepPoint on one trial's ρ(n).
bool trial_diverged(const std::vector<double>& rho, std::size_t tail, double primary_tail, std::uint32_t resets) {
  if (resets > 0) return true;
  const std::size_t frames = rho.size();
  const double last = window_mean(rho.data(), frames - tail, frames);
  return !std::isfinite(last) || !(last < primary_tail);
}

/// First index at which the centred moving average (`window` samples,
/// shorter at the ends) of `curve` is at most `target`; NaN if never.
double first_within(std::span<const double> curve, double target, std::size_t window) {
  std::vector<double> acc(curve.size() + 1, 0.0);
  for (std::size_t i = 0; i < curve.size(); ++i) acc[i + 1] = acc[i] + curve[i];
  const std::size_t h = window / 2;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const std::size_t a = i > h ? i - h : 0, b = std::min(curve.size(), i + h + 1);
    if ((acc[b] - acc[a]) / static_cast<double>(b - a) <= target) return static_cast<double>(i);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

E3Sweep run_e3_stepsize(const E3Scenario& sc, const std::vector<Variant>& variants, const std::vector<double>& mu,
                        const RunOptions& run) {
  if (mu.empty()) throw std::invalid_argument("e3-stepsize: empty step-size grid");
  for (double m : mu)
    if (!(m > 0.0) || !std::isfinite(m)) throw std::invalid_argument("e3-stepsize: step sizes must be finite and > 0");
  for (const auto& v : variants) {
    check_e3_variant(sc, v);
    if (!kernel_available(v.kernel))
      throw std::invalid_argument("e3-stepsize: kernel " + std::string(to_string(v.kernel)) + " is not available");
  }
  const std::size_t n = sc.anc.config.nodes, frames = sc.options.iterations, g = mu.size();
  const std::size_t np = variants.size() * g;  // point p = v·g + i
  const auto tail =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(0.1 * static_cast<double>(frames))), 1, frames);
  // Per trial: the ρ(n) of every converged point (zeros if diverged), then a
  // converged flag and the watchdog resets per point, then the primary tail.
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E3Trial tr = make_e3_trial(sc, t);
    double prim = 0.0;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = frames - tail; i < frames; ++i)
        prim += tr.signals.d[k * frames + i] * tr.signals.d[k * frames + i];
    prim /= static_cast<double>(n * tail);
    std::vector<double> rho(frames);
    for (std::size_t v = 0; v < variants.size(); ++v)
      for (std::size_t i = 0; i < g; ++i) {
        Variant var = variants[v];
        var.config.mu_fast = var.config.mu_slow = mu[i];
        const std::uint32_t resets = run_anc_trial(var, tr, rho.data());
        const std::size_t p = v * g + i;
        const bool diverged = trial_diverged(rho, tail, prim, resets);
        if (!diverged) std::copy(rho.begin(), rho.end(), out.begin() + static_cast<std::ptrdiff_t>(p * frames));
        out[np * frames + p] = diverged ? 0.0 : 1.0;
        out[np * frames + np + p] = static_cast<double>(resets);
      }
    out[np * (frames + 2)] = prim;
  };
  const std::vector<double> mean =
      mean_over_trials(run.trials, run.threads, np * (frames + 2) + 1, trial, run.progress);
  E3Sweep r;
  r.mu = mu;
  r.trials = run.trials;
  r.primary = mean[np * (frames + 2)];
  const auto trials = static_cast<double>(run.trials);
  const std::size_t window = std::min<std::size_t>(200, tail);
  for (std::size_t v = 0; v < variants.size(); ++v) {
    r.names.push_back(variants[v].name);
    r.points.emplace_back(g);
    for (std::size_t i = 0; i < g; ++i) {
      const std::size_t p = v * g + i;
      E3SweepPoint& pt = r.points[v][i];
      const double converged = mean[np * frames + p];  // fraction of trials
      pt.diverged_trials = run.trials - static_cast<std::size_t>(std::lround(converged * trials));
      pt.resets = static_cast<std::uint64_t>(std::llround(mean[np * frames + np + p] * trials));
      if (pt.diverged_trials == run.trials) continue;
      std::vector<double> curve(mean.begin() + static_cast<std::ptrdiff_t>(p * frames),
                                mean.begin() + static_cast<std::ptrdiff_t>((p + 1) * frames));
      for (double& c : curve) c /= converged;  // the mean over the converged trials
      pt.residual = steady_state(curve);
      pt.settle = first_within(curve, pt.residual * std::pow(10.0, 0.1), window);
    }
  }
  return r;
}

StepLimit find_step_limit(const std::function<StepProbe(double)>& probe, double start, double max_mu, double rel_tol) {
  if (!(start > 0.0) || !(max_mu >= start) || !std::isfinite(max_mu) || !(rel_tol > 0.0))
    throw std::invalid_argument("step limit: needs 0 < start <= max_mu and rel_tol > 0");
  StepLimit r;
  auto converges = [&](double mu) {
    StepProbe p = probe(mu);
    p.mu = mu;
    r.probes.push_back(p);
    return p.converged;
  };
  if (!converges(start)) {
    r.mu_fail = start;
    return r;  // mu_max = 0: not even the start converges
  }
  double lo = start, hi = 0.0;
  while (hi == 0.0 && lo < max_mu) {  // bracket: double until a probe fails
    const double next = std::min(2.0 * lo, max_mu);
    (converges(next) ? lo : hi) = next;
  }
  while (hi > 0.0 && hi > lo * (1.0 + rel_tol)) {  // geometric bisection
    const double mid = std::sqrt(lo * hi);
    (converges(mid) ? lo : hi) = mid;
  }
  r.mu_max = lo;
  r.mu_fail = hi;
  return r;
}

StepLimit find_e3_step_limit(const E3Scenario& sc, const Variant& variant, const RunOptions& run, double start,
                             double max_mu, double rel_tol, const std::function<void(const StepProbe&)>& on_probe) {
  auto probe = [&](double mu) {
    const E3Sweep s = run_e3_stepsize(sc, {variant}, {mu}, run);
    StepProbe p;
    p.mu = mu;
    p.diverged_trials = s.points[0][0].diverged_trials;
    p.converged = p.diverged_trials == 0;
    if (on_probe) on_probe(p);
    return p;
  };
  return find_step_limit(probe, start, max_mu, rel_tol);
}

E3StepsizeExperiment run_e3_stepsize_experiment(const E3Scenario& sc, const RunOptions& search_run,
                                                const RunOptions& sweep_run,
                                                const std::function<void(const StepProbe&)>& on_probe,
                                                const E3StepsizeSearch& search) {
  E3StepsizeExperiment r;
  r.variants = e3_stepsize_variants(sc);
  r.limit = find_e3_step_limit(sc, r.variants[0], search_run, search.mu_start, search.mu_search_max, search.tolerance,
                               on_probe);
  if (r.limit.mu_max == 0.0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", search.mu_start);
    throw std::runtime_error(std::string("e3-stepsize: FxDMLMS does not converge even at μ = ") + buf +
                             " (--iterations too small?)");
  }
  r.sweep = run_e3_stepsize(sc, r.variants, log_grid(search.mu_start, r.limit.mu_max, search.per_octave), sweep_run);
  return r;
}

}  // namespace anc::experiment
