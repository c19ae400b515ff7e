// SPDX-License-Identifier: Apache-2.0
// E3, active noise control (SPEC §7): the scenario with its Wiener floors
// and the residual learning curves of every variant and kernel.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/sim/wiener.hpp"
#include "experiment_common.hpp"

namespace anc::experiment {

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
  sc.secondary_zeros = fir_zeros(sc.anc.secondary);
  sc.secondary_minimum_phase = std::all_of(sc.secondary_zeros.begin(), sc.secondary_zeros.end(),
                                           [](std::complex<double> z) { return std::abs(z) < 1.0; });
  return sc;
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

namespace {

/// Residual power (1/N) Σ_k e_k(n)² of one run, added into `rho`.
template <class T>
void anc_residual(const EngineConfig& c, const AncSignals& s, double* rho) {
  const std::size_t n = c.nodes, frames = s.frames;
  std::vector<T> x(s.x.begin(), s.x.end()), d(s.d.begin(), s.d.end()), e(n * frames);
  Engine<T> engine(c);
  run_record(engine, x.data(), d.data(), e.data(), static_cast<T*>(nullptr), frames);
  const double inv_n = 1.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto v = static_cast<double>(e[k * frames + i]);
      acc += v * v;
    }
    rho[i] = acc * inv_n;
  }
}

/// The Q15 engine on the same record. The sources' variances (0.5–1.5) exceed
/// full scale, so the signals enter at kQ15Gain (−20 dBFS) and μ is scaled by
/// 1/kQ15Gain² so that μσ² — speed and misadjustment — equals the float runs';
/// the residual is scaled back by 1/kQ15Gain² so every curve is in d's units.
constexpr double kQ15Gain = 0.1;

void anc_residual_q15(EngineConfig c, const AncSignals& s, double* rho) {
  const std::size_t n = c.nodes, frames = s.frames;
  c.mu_fast /= kQ15Gain * kQ15Gain;
  c.mu_slow /= kQ15Gain * kQ15Gain;
  std::vector<std::int16_t> x(n * frames), d(n * frames), e(n * frames);
  bool in_range = true;  // at −20 dBFS a clipped sample is an 8σ event; saturating is fine
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = dsp::to_q15(kQ15Gain * s.x[i], in_range);
    d[i] = dsp::to_q15(kQ15Gain * s.d[i], in_range);
  }
  EngineQ15 engine(c);
  BlockIoQ15 io;
  io.frames = frames;
  io.x = {x.data(), frames};
  io.d = {d.data(), frames};
  io.e = {e.data(), frames};
  engine.process(io);
  const double inv = 1.0 / (static_cast<double>(n) * kQ15Gain * kQ15Gain);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double v = dsp::from_q15(e[k * frames + i]);
      acc += v * v;
    }
    rho[i] = acc * inv;
  }
}

void run_anc_trial(const Variant& v, const AncSignals& s, double* rho) {
  switch (v.kernel) {
    case Kernel::f64: anc_residual<double>(v.config, s, rho); return;
    case Kernel::f32: anc_residual<float>(v.config, s, rho); return;
    case Kernel::q15: anc_residual_q15(v.config, s, rho); return;
  }
  throw std::invalid_argument("e3: kernel " + std::string(to_string(v.kernel)) + " is not available");
}

}  // namespace

E3Result run_e3(const E3Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run) {
  E3Result r;
  std::vector<const Variant*> active;
  for (const auto& v : variants) {
    if (v.config.mode != Mode::anc_offline || v.config.nodes != sc.anc.config.nodes)
      throw std::invalid_argument("e3: variant '" + v.name + "' does not match the scenario");
    if (kernel_available(v.kernel)) {
      active.push_back(&v);
    } else {
      r.skipped.push_back(v.name);
    }
  }
  const std::size_t n = sc.anc.config.nodes, frames = sc.options.iterations, nv = active.size();
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const AncSignals s = make_anc_signals(sc.anc, frames, sc.options.scenario.seed, t);
    for (std::size_t v = 0; v < nv; ++v) run_anc_trial(*active[v], s, out.data() + v * frames);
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

}  // namespace anc::experiment
