// SPDX-License-Identifier: Apache-2.0
// Monte-Carlo runners for the paper's experiments (§7): E1 (DMLMS
// estimation: learning curves, baselines, step-size grid) and E3 (FxDMLMS
// ANC: residual against the Wiener floor, baselines, f32/f64 kernels, and
// the step-size sweep up to FxDMLMS's stability limit).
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
#include <limits>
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
  double mu_fast = 0.4, mu_slow = 0.4;  // learning curves (the paper's best cell)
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

/// One E1 trial's signals, planar node-major (node k at [k·frames,
/// (k+1)·frames)): x_k (Rng(seed, trial)), the noiseless output z_k of the
/// unknown two-rate system [w°; h°] and d_k = z_k + v_k.
struct E1Signals {
  std::size_t frames = 0;
  std::vector<double> x, z, d;
};
E1Signals make_e1_signals(const E1Scenario& sc, std::uint64_t trial);

/// Fig. 6 and beyond: dmlms, centralized, noncooperative, single_rate_dlms
/// (M2 = 0) and dmlms_slow_rate (update = slow_rate), all at the scenario μ.
std::vector<Variant> e1_learning_variants(const E1Scenario& sc);

struct E1Result {
  Curves emse;  // ζ(n) = (1/N) Σ_k (z_k − y_k)²
  Curves msd;   // (1/N) Σ_k ‖w° − w_k‖² + ‖h° − h_k‖² after the update at n
};
E1Result run_e1(const E1Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run);

/// The μ grid of `anc experiment e1-stepsize` (the paper's Fig. 5), for μ1 and μ2.
std::vector<double> e1_stepsize_grid();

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
  /// Error-microphone noise (off by default): white Gaussian v_k added to
  /// each measured e_k at SNR_k of d_k over v_k, SNR_k ~ U[lo, hi] dB per
  /// node, drawn from the seed as E1 draws its SNRs (lo = hi: one value for
  /// all). The controllers adapt on the noisy e_k; every residual reported
  /// is the acoustic one, e_k − v_k, so the Wiener floor still applies.
  bool error_noise = false;
  double error_snr_lo_db = 20.0, error_snr_hi_db = 20.0;
};

struct E3Scenario {
  E3Options options;
  AncScenario anc;
  /// Per node: E[d_k²] and the Wiener floor J_min,k of the two-rate
  /// controller (M1, M2) and of the single-rate one (M1, M2 = 0), estimated
  /// from a separate record of floor_record samples.
  std::vector<double> d_power, floor_power, floor_power_single;
  /// Per node, with E3Options::error_noise: SNR_k [dB] and σ²_v,k =
  /// σ²_k ‖P‖² / 10^(SNR_k/10) (exact E[d_k²] over the SNR); empty without.
  std::vector<double> error_snr_db, error_noise_variance;
  std::vector<std::complex<double>> secondary_zeros;  // zeros of S(z), |z| descending
  bool secondary_minimum_phase = false;               // every zero strictly inside |z| = 1
  double mean_floor() const;                          // (1/N) Σ_k J_min,k
  double mean_floor_single() const;
  double mean_d_power() const;
};

E3Scenario make_e3_scenario(const E3Options& options);

/// One trial's record: x_k and the primary noise d_k (Rng(seed, trial)), and
/// the error-microphone noise v_k (its own stream; empty without error noise).
struct E3Trial {
  AncSignals signals;
  std::vector<double> error_noise;  // planar like signals.d
};
E3Trial make_e3_trial(const E3Scenario& sc, std::uint64_t trial);

/// Fig. 9: fxdmlms, fxdlms_single_rate (M2 = 0), fxlms_noncooperative.
std::vector<Variant> e3_learning_variants(const E3Scenario& sc);
/// The FxDMLMS run on each kernel: fxdmlms_f64, fxdmlms_f32, fxdmlms_q15.
std::vector<Variant> e3_kernel_variants(const E3Scenario& sc);

/// The curves of `anc experiment e3-learning`: e3_learning_variants, then
/// the f32 and Q15 FxDMLMS of e3_kernel_variants (its f64 one is fxdmlms).
std::vector<Variant> e3_learning_experiment_variants(const E3Scenario& sc);

struct E3Result {
  Curves residual;                   // ρ(n) = (1/N) Σ_k e_k(n)²; variants whose kernel is unavailable are absent
  std::vector<double> primary;       // (1/N) Σ_k d_k(n)², the uncontrolled noise
  std::vector<std::string> skipped;  // variant names left out (kernel unavailable)
};
E3Result run_e3(const E3Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run);

// ------------------------------------------------------ E3 step sizes ------

/// The sweep's curves: fxdmlms (Metropolis), centralized (fusion centre),
/// fxlms_noncooperative and fxdlms_single_rate (M2 = 0, Metropolis).
std::vector<Variant> e3_stepsize_variants(const E3Scenario& sc);

/// lo·2^(i/per_octave) for i = 0, 1, … while below hi·(1 − 1e-9), then hi.
std::vector<double> log_grid(double lo, double hi, std::size_t per_octave);

/// One curve at one step size. A trial diverged when the watchdog reset a
/// node, or the residual of its steady-state window (the last 10 %) is
/// non-finite or not below the trial's primary noise there (a slow blow-up
/// that has not reached the watchdog's limits yet). Diverged trials are left
/// out of `residual` and `settle` and counted.
struct E3SweepPoint {
  double residual = std::numeric_limits<double>::quiet_NaN();  // steady-state ρ (linear), converged trials
  /// First iteration at which the moving average (window min(200, tail)) of
  /// the converged trials' mean ρ(n) is within 1 dB of `residual`; NaN when
  /// every trial diverged.
  double settle = std::numeric_limits<double>::quiet_NaN();
  std::size_t diverged_trials = 0;
  /// Watchdog resets summed over trials and nodes. The engine counts a trip
  /// once per block and node, and a trial runs as one block, so this is the
  /// number of (trial, node) pairs whose node tripped.
  std::uint64_t resets = 0;
  bool diverged() const { return diverged_trials > 0; }
};

struct E3Sweep {
  std::vector<double> mu;                         // μ1 = μ2 = mu[i]
  std::vector<std::string> names;                 // the variants' names
  std::vector<std::vector<E3SweepPoint>> points;  // [variant][mu]
  double primary = 0.0;                           // steady-state (1/N) Σ_k d_k² over all trials (linear)
  std::size_t trials = 0;
  const std::vector<E3SweepPoint>& at(const std::string& name) const;  // throws if absent
};

/// Runs every variant at every μ (μ1 = μ2) on the same trials.
E3Sweep run_e3_stepsize(const E3Scenario& sc, const std::vector<Variant>& variants, const std::vector<double>& mu,
                        const RunOptions& run);

/// The search for the largest converging step: from `start` (which must
/// converge) the step doubles until a probe fails or `max_mu` is passed,
/// then geometric bisection, sqrt(lo·hi), until hi/lo <= 1 + rel_tol.
struct StepProbe {
  double mu = 0.0;
  bool converged = false;
  std::size_t diverged_trials = 0;  // filled by find_e3_step_limit
};
struct StepLimit {
  double mu_max = 0.0;            // largest probe that converged
  double mu_fail = 0.0;           // smallest probe that failed; 0 if none up to max_mu
  std::vector<StepProbe> probes;  // in the order probed
};
StepLimit find_step_limit(const std::function<StepProbe(double)>& probe, double start, double max_mu, double rel_tol);
/// The search on `variant` of E3: a probe converges when no trial diverged
/// (E3SweepPoint's test) over all run.trials trials. `on_probe` is called
/// after each probe.
StepLimit find_e3_step_limit(const E3Scenario& sc, const Variant& variant, const RunOptions& run, double start = 0.0025,
                             double max_mu = 1.0, double rel_tol = 0.02,
                             const std::function<void(const StepProbe&)>& on_probe = {});

/// `anc experiment e3-stepsize` (one sweep): the search for FxDMLMS's
/// largest converging step from mu_start, then every e3_stepsize_variants
/// curve on log_grid(mu_start, μ_max, per_octave). The CLI runs it on the
/// noiseless scenario and again with error-microphone noise at
/// kE3StepsizeErrorSnrDb (unless --error-snr gives another).
struct E3StepsizeSearch {
  double mu_start = 0.0025, mu_search_max = 1.0, tolerance = 0.02;
  std::size_t per_octave = 4;
};
inline constexpr double kE3StepsizeErrorSnrDb = 20.0;
struct E3StepsizeExperiment {
  std::vector<Variant> variants;  // e3_stepsize_variants
  StepLimit limit;
  E3Sweep sweep;
};
/// `search_run` runs the probes, `sweep_run` the grid (the same trials;
/// their progress callbacks differ). Throws std::runtime_error when
/// FxDMLMS does not converge even at mu_start.
E3StepsizeExperiment run_e3_stepsize_experiment(const E3Scenario& sc, const RunOptions& search_run,
                                                const RunOptions& sweep_run,
                                                const std::function<void(const StepProbe&)>& on_probe = {},
                                                const E3StepsizeSearch& search = {});

/// The experiments of `anc experiment NAME`, in the order of `all`.
const std::vector<std::string>& experiment_names();

/// Zeros of the FIR Σ_j b_j z^{−j} (roots of b_0 z^{L−1} + … + b_{L−1}),
/// from the eigenvalues of the companion matrix; trailing zero taps dropped.
std::vector<std::complex<double>> fir_zeros(std::span<const double> taps);

}  // namespace anc::experiment
