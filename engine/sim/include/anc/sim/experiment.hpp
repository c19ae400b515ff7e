// SPDX-License-Identifier: Apache-2.0
// Monte-Carlo runners for the paper's experiments (§7): E1 (DMLMS
// estimation: learning curves, baselines, step-size grid) and E3 (FxDMLMS
// ANC: residual against the Wiener floor, baselines, f32/f64 kernels).
//
// Determinism: a scenario (graph, per-node variances and SNRs, unknown
// system, acoustic paths) is a function of the seed alone; trial t draws its
// signals from Rng(seed, t). Trials run on worker threads, but per-trial
// results are summed in trial order, so every curve is bit-identical for any
// thread count.
//
// Analysis code, not the audio path: allocates and may throw
// std::invalid_argument (bad options) or rethrow a worker's exception.
#pragma once

#include <complex>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/scenario.hpp"

namespace anc::experiment {

/// Called after each finished trial with (done, total); serialised by a lock.
using Progress = std::function<void(std::size_t done, std::size_t total)>;

struct RunOptions {
  std::size_t trials = 100;
  std::size_t threads = 0;  // 0 = all hardware threads
  Progress progress;        // optional
};

/// Runs trial_fn(t, out) for t = 0 … trials−1 on `threads` workers; `out`
/// holds `size` zeros on entry. Returns the per-element mean over trials,
/// accumulated in trial order (never in completion order).
std::vector<double> mean_over_trials(std::size_t trials, std::size_t threads, std::size_t size,
                                     const std::function<void(std::uint64_t, std::span<double>)>& trial_fn,
                                     const Progress& progress = {});

/// Mean of the last ⌈fraction·size⌉ values of a curve (the steady state).
double steady_state(std::span<const double> curve, double fraction = 0.1);

/// Named curves of equal length (linear units, trial-averaged).
struct Curves {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
  const std::vector<double>& at(const std::string& name) const;  // throws if absent
};

/// A run of the engine with a given configuration, under a curve name.
enum class Kernel { f64, f32, q15 };
const char* to_string(Kernel k);
/// f64 and f32 run through anc::Engine<double|float>, q15 through EngineQ15
/// (signals at −20 dBFS, μ scaled to keep μσ²). All are available; a kernel
/// that is not is skipped and named in the summary.
bool kernel_available(Kernel k);

struct Variant {
  std::string name;   // curve name, e.g. "dmlms"
  std::string label;  // legend text
  EngineConfig config;
  Kernel kernel = Kernel::f64;
};

// ---------------------------------------------------------------- E1 ------

struct E1Options {
  std::size_t nodes = 20;
  double radius = 0.3;
  std::size_t fast_taps = 5, slow_taps = 4, decimation = 2, phase = 0;
  double var_lo = 0.1, var_hi = 0.4;      // σ²_k of the white input x_k
  double snr_lo_db = 10, snr_hi_db = 30;  // SNR of z_k over v_k
  std::size_t iterations = 2000;
  double mu_fast = 0.4, mu_slow = 0.4;    // learning curves (the paper's best cell)
  std::uint64_t seed = 7;
};

struct E1Scenario {
  E1Options options;
  Graph graph;
  std::vector<double> variance;        // σ²_k
  std::vector<double> snr_db;          // SNR_k
  std::vector<double> noise_variance;  // σ²_v,k = E[z_k²] / 10^(SNR_k/10)
  std::vector<double> w_opt, h_opt;    // [w°; h°], unit norm
  /// E[z²] per unit input variance, exact from the taps, averaged over the Δ
  /// phases of the slow channel: E[z_k²] = σ²_k · output_gain.
  double output_gain = 0.0;
  EngineConfig config;  // estimation, Metropolis, the E1 sizes and μ
};

E1Scenario make_e1_scenario(const E1Options& options);

/// Fig. 6 and beyond: dmlms, centralized, noncooperative, single_rate_dlms
/// (M2 = 0) and dmlms_slow_rate (update = slow_rate), all at the scenario μ.
std::vector<Variant> e1_learning_variants(const E1Scenario& sc);

struct E1Result {
  Curves emse;  // ζ(n) = (1/N) Σ_k (z_k − y_k)²
  Curves msd;   // (1/N) Σ_k ‖w° − w_k‖² + ‖h° − h_k‖² after the update at n
};
E1Result run_e1(const E1Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run);

struct StepsizeGrid {
  std::vector<double> mu;    // the grid values, used for μ1 and μ2
  std::vector<double> emse;  // steady-state EMSE (linear), emse[i1·size + i2] for (μ1 = mu[i1], μ2 = mu[i2])
  /// EMSE averaged over all iterations (linear), same layout: a figure of
  /// merit that also rewards fast convergence.
  std::vector<double> emse_all;
  std::vector<std::uint32_t> resets;  // watchdog resets summed over trials and nodes, same layout
  double tail_fraction = 0.1;
  std::size_t best_fast = 0, best_slow = 0;          // argmin of emse
  std::size_t best_fast_all = 0, best_slow_all = 0;  // argmin of emse_all
};
StepsizeGrid run_e1_stepsize(const E1Scenario& sc, const std::vector<double>& mu, const RunOptions& run,
                             double tail_fraction = 0.1);

// ---------------------------------------------------------------- E3 ------

/// The E3 defaults of §7 with the project's default seed.
inline AncScenarioOptions default_e3_scenario() {
  AncScenarioOptions o;
  o.seed = 7;
  return o;
}

struct E3Options {
  AncScenarioOptions scenario = default_e3_scenario();
  std::size_t iterations = 20000;
  std::size_t floor_record = 200000;  // samples per node for the Wiener floor
};

struct E3Scenario {
  E3Options options;
  AncScenario anc;
  /// Per node: E[d_k²] and the Wiener floor J_min,k of the two-rate
  /// controller (M1, M2) and of the single-rate one (M1, M2 = 0), estimated
  /// from a separate record of floor_record samples.
  std::vector<double> d_power, floor_power, floor_power_single;
  std::vector<std::complex<double>> secondary_zeros;  // zeros of S(z), |z| descending
  bool secondary_minimum_phase = false;               // every zero strictly inside |z| = 1
  double mean_floor() const;         // (1/N) Σ_k J_min,k
  double mean_floor_single() const;
  double mean_d_power() const;
};

E3Scenario make_e3_scenario(const E3Options& options);

/// Fig. 9: fxdmlms, fxdlms_single_rate (M2 = 0), fxlms_noncooperative.
std::vector<Variant> e3_learning_variants(const E3Scenario& sc);
/// The FxDMLMS run on each kernel: fxdmlms_f64, fxdmlms_f32, fxdmlms_q15.
std::vector<Variant> e3_kernel_variants(const E3Scenario& sc);

struct E3Result {
  Curves residual;                // ρ(n) = (1/N) Σ_k e_k(n)²; variants whose kernel is unavailable are absent
  std::vector<double> primary;    // (1/N) Σ_k d_k(n)², the uncontrolled noise
  std::vector<std::string> skipped;  // variant names left out (kernel unavailable)
};
E3Result run_e3(const E3Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run);

/// Zeros of the FIR Σ_j b_j z^{−j} (roots of b_0 z^{L−1} + … + b_{L−1}),
/// from the eigenvalues of the companion matrix; trailing zero taps dropped.
std::vector<std::complex<double>> fir_zeros(std::span<const double> taps);

}  // namespace anc::experiment
