// SPDX-License-Identifier: Apache-2.0
// The science of the paper's experiments, on few trials: the orderings the
// paper claims (diffusion beats non-cooperation, centralized bounds
// diffusion, the two-rate model beats single-rate on a two-rate system) and
// the E3 residual against the Wiener floor, and where cooperation shows in
// the E3 step-size sweep. Plus the pieces the figures rest on: trial-order
// reduction, the exact output power, the zeros of S, the step-limit search,
// the error-microphone noise.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/sim/experiment.hpp"

namespace ex = anc::experiment;

namespace {

double db(double v) { return 10.0 * std::log10(v); }

ex::RunOptions few(std::size_t trials, std::size_t threads = 2) {
  ex::RunOptions r;
  r.trials = trials;
  r.threads = threads;
  return r;
}

}  // namespace

TEST(MeanOverTrials, SumsInTrialOrderForAnyThreadCount) {
  // Values of very different magnitude: the floating-point sum depends on the
  // order, so equality with the sequential sum proves the reduction order.
  auto fn = [](std::uint64_t t, std::span<double> out) {
    anc::Rng rng(3, t);
    for (double& v : out) v = std::ldexp(rng.uniform(), static_cast<int>(t % 7) * 20 - 60);
  };
  const std::size_t trials = 37, size = 5;
  std::vector<double> expect(size, 0.0), buf(size);
  for (std::uint64_t t = 0; t < trials; ++t) {
    std::fill(buf.begin(), buf.end(), 0.0);
    fn(t, buf);
    for (std::size_t i = 0; i < size; ++i) expect[i] += buf[i];
  }
  for (double& v : expect) v *= 1.0 / static_cast<double>(trials);
  for (std::size_t threads : {1u, 2u, 3u, 8u}) {
    std::size_t calls = 0, last = 0;
    const auto got = ex::mean_over_trials(trials, threads, size, fn, [&](std::size_t done, std::size_t total) {
      ++calls;
      last = done;
      EXPECT_EQ(total, trials);
    });
    for (std::size_t i = 0; i < size; ++i) EXPECT_EQ(got[i], expect[i]) << "threads " << threads << " element " << i;
    EXPECT_EQ(calls, trials);
    EXPECT_EQ(last, trials);
  }
}

TEST(MeanOverTrials, RethrowsAWorkerFailure) {
  auto fn = [](std::uint64_t t, std::span<double>) {
    if (t == 5) throw std::runtime_error("trial 5 failed");
  };
  EXPECT_THROW(ex::mean_over_trials(10, 2, 1, fn), std::runtime_error);
}

TEST(FirZeros, RecoversKnownRoots) {
  // (1 − 0.5 z⁻¹)(1 + 1.25 z⁻¹)(1 − 0.6 z⁻¹ + 0.25 z⁻²): zeros 0.5, −1.25, 0.3 ± 0.4j.
  const std::vector<double> a = {1.0, 0.75, -0.625};
  const std::vector<double> b = {1.0, -0.6, 0.25};
  std::vector<double> taps(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) taps[i + j] += 2.0 * a[i] * b[j];  // gain 2 must not matter
  const auto z = ex::fir_zeros(taps);
  ASSERT_EQ(z.size(), 4u);
  const std::vector<std::complex<double>> want = {{-1.25, 0.0}, {0.5, 0.0}, {0.3, -0.4}, {0.3, 0.4}};
  for (const auto& w : want) {
    double best = 1e9;
    for (const auto& g : z) best = std::min(best, std::abs(g - w));
    EXPECT_LT(best, 1e-12) << w;
  }
  EXPECT_NEAR(std::abs(z[0]), 1.25, 1e-12);  // sorted by |z|, largest first
}

TEST(E1Scenario, OutputPowerMatchesASimulation) {
  // E[z²] per unit input variance from the closed form vs a long simulation
  // of the two-rate regressor: the SNRs of Fig. 4 rest on it.
  ex::E1Options o;
  const ex::E1Scenario sc = ex::make_e1_scenario(o);
  const auto b = anc::decimator_taps_for(sc.config);
  const anc::dsp::TwoRateShape shape{o.fast_taps, o.slow_taps, o.decimation, o.phase, b.size(), 0};
  std::vector<double> storage(anc::dsp::TwoRateRegressor<double>::storage_size(shape));
  anc::dsp::TwoRateRegressor<double> reg(shape, b, {}, storage);
  anc::Rng rng(11, 0);
  double acc = 0.0;
  const std::size_t len = 400000, skip = 200;
  for (std::size_t n = 0; n < len; ++n) {
    const double x = rng.gaussian();
    reg.step(x, x);
    const double z = anc::dsp::dot(sc.w_opt.data(), reg.fast(), o.fast_taps) +
                     anc::dsp::dot(sc.h_opt.data(), reg.slow(), o.slow_taps);
    if (n >= skip) acc += z * z;
  }
  const double sim = acc / static_cast<double>(len - skip);
  EXPECT_NEAR(db(sim), db(sc.output_gain), 0.1);  // 0.1 dB ≈ 4 standard errors here
  for (std::size_t k = 0; k < o.nodes; ++k) {
    EXPECT_NEAR(db(sc.variance[k] * sc.output_gain / sc.noise_variance[k]), sc.snr_db[k], 1e-9);
    EXPECT_GE(sc.snr_db[k], o.snr_lo_db);
    EXPECT_LE(sc.snr_db[k], o.snr_hi_db);
  }
}

TEST(E1Learning, BaselinesOrderAsThePaperClaims) {
  const ex::E1Scenario sc = ex::make_e1_scenario(ex::E1Options{});
  const auto variants = ex::e1_learning_variants(sc);
  const ex::E1Result r = ex::run_e1(sc, variants, few(6));
  auto emse = [&](const char* n) { return db(ex::steady_state(r.emse.at(n))); };
  auto msd = [&](const char* n) { return db(ex::steady_state(r.msd.at(n))); };
  // Cooperation: averaging over neighbours lowers the steady-state error by
  // several dB (about 11 dB measured at 100 trials); require 3 dB.
  EXPECT_LT(emse("dmlms"), emse("noncooperative") - 3.0);
  EXPECT_LT(msd("dmlms"), msd("noncooperative") - 3.0);
  // The fusion centre averages all N nodes: at or below diffusion, within a
  // 0.5 dB allowance for Monte-Carlo noise.
  EXPECT_LE(emse("centralized"), emse("dmlms") + 0.5);
  EXPECT_LE(msd("centralized"), msd("dmlms") + 0.5);
  // The system has a slow-channel part that 5 fast taps cannot represent:
  // the single-rate floor is set by the model error, far above DMLMS.
  EXPECT_GT(emse("single_rate_dlms"), emse("dmlms") + 10.0);
  // Everything converged: DMLMS EMSE well below the noise (SNR >= 10 dB ⇒
  // noise power <= E[z²]/10, and E[z²] ≈ 0.25 · gain).
  const double noise_db = db(0.4 * sc.output_gain / 10.0);
  EXPECT_LT(emse("dmlms"), noise_db - 10.0);
}

TEST(E1Stepsize, GridIsFiniteAndNoWatchdogFires) {
  ex::E1Options o;
  o.iterations = 600;
  const ex::E1Scenario sc = ex::make_e1_scenario(o);
  const std::vector<double> mu = {0.05, 0.4, 0.6};
  const ex::StepsizeGrid g = ex::run_e1_stepsize(sc, mu, few(3));
  ASSERT_EQ(g.emse.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_TRUE(std::isfinite(g.emse[i]));
    EXPECT_EQ(g.resets[i], 0u);
  }
  // Plain LMS misadjustment grows with μ: along the diagonal the steady state rises.
  EXPECT_LT(g.emse[0], g.emse[4]);
  EXPECT_LT(g.emse[4], g.emse[8]);
  EXPECT_EQ(g.emse[g.best_fast * 3 + g.best_slow], *std::min_element(g.emse.begin(), g.emse.end()));
}

TEST(E3Learning, FxDmlmsReachesTheWienerFloor) {
  ex::E3Options o;  // default seed 7, 20000 iterations
  const ex::E3Scenario sc = ex::make_e3_scenario(o);
  ASSERT_EQ(sc.secondary_zeros.size(), o.scenario.secondary_taps - 1);
  std::vector<ex::Variant> v = ex::e3_learning_variants(sc);
  for (auto& k : ex::e3_kernel_variants(sc))
    if (k.kernel == ex::Kernel::f32) v.push_back(k);
  const ex::E3Result r = ex::run_e3(sc, v, few(2));
  const double floor = db(sc.mean_floor());
  const double rho = db(ex::steady_state(r.residual.at("fxdmlms")));
  // The control actually works (the floor of seed 7 is about −18 dB).
  EXPECT_LT(floor - db(sc.mean_d_power()), -10.0);
  EXPECT_LT(rho, floor + 3.0);
  // The floor bounds any controller of these lengths; only Monte-Carlo
  // noise of 2 trials × 10 nodes × 2000 samples lets the estimate dip below.
  EXPECT_GT(rho, floor - 0.5);
  // f32 kernels give the same curve to within 0.2 dB.
  EXPECT_NEAR(db(ex::steady_state(r.residual.at("fxdmlms_f32"))), rho, 0.2);
  // The single-rate floor cannot be below the two-rate one (it is a subset).
  EXPECT_GE(sc.mean_floor_single(), sc.mean_floor() * (1.0 - 1e-9));
}

TEST(E3Learning, UnavailableKernelIsSkippedAndNamed) {
  ex::E3Options o;
  o.iterations = 200;
  o.floor_record = 5000;
  const ex::E3Scenario sc = ex::make_e3_scenario(o);
  const auto kv = ex::e3_kernel_variants(sc);
  const ex::E3Result r = ex::run_e3(sc, kv, few(1));
  for (const auto& v : kv) {
    const bool ran = std::find(r.residual.names.begin(), r.residual.names.end(), v.name) != r.residual.names.end();
    EXPECT_EQ(ran, ex::kernel_available(v.kernel)) << v.name;
  }
  EXPECT_EQ(r.skipped.size() + r.residual.names.size(), kv.size());
}

TEST(StepLimit, BracketsAKnownLimit) {
  // A probe with a known answer: converges iff μ < 0.0731.
  const double limit = 0.0731;
  auto probe = [&](double mu) {
    ex::StepProbe p;
    p.converged = mu < limit;
    return p;
  };
  const ex::StepLimit r = ex::find_step_limit(probe, 0.0025, 1.0, 0.02);
  EXPECT_LT(r.mu_max, limit);
  EXPECT_GE(r.mu_fail, limit);
  EXPECT_LE(r.mu_fail / r.mu_max, 1.02);
  ASSERT_FALSE(r.probes.empty());
  for (const auto& p : r.probes) EXPECT_EQ(p.converged, p.mu < limit) << p.mu;
  // Doubling from 0.0025 brackets in 5 probes (0.08 fails), bisection of the
  // octave to 2 % in ⌈log2(ln 2 / ln 1.02)⌉ = 6 more.
  EXPECT_EQ(r.probes.size(), 1u + 5u + 6u);
  // Nothing fails up to max_mu: the limit is max_mu, no failing probe.
  const ex::StepLimit all = ex::find_step_limit([](double) { return ex::StepProbe{0, true, 0}; }, 0.01, 0.3, 0.02);
  EXPECT_EQ(all.mu_max, 0.3);
  EXPECT_EQ(all.mu_fail, 0.0);
  // The start fails: no converging step.
  const ex::StepLimit none = ex::find_step_limit([](double) { return ex::StepProbe{}; }, 0.01, 0.3, 0.02);
  EXPECT_EQ(none.mu_max, 0.0);
  EXPECT_EQ(none.mu_fail, 0.01);
}

TEST(LogGrid, QuarterOctavesHitTheIssuesSteps) {
  const std::vector<double> g = ex::log_grid(0.0025, 0.0731, 4);
  ASSERT_EQ(g.size(), 21u);  // 0.0025 · 2^(i/4) < 0.0731 for i = 0 … 19, then 0.0731
  EXPECT_EQ(g[4], 0.005);    // exact: scaling by a power of two
  EXPECT_EQ(g[16], 0.04);
  EXPECT_EQ(g.back(), 0.0731);
  for (std::size_t i = 1; i + 1 < g.size(); ++i) EXPECT_NEAR(g[i] / g[i - 1], std::exp2(0.25), 1e-12);
}

TEST(E3Stepsize, CooperationShowsAtALargeStepOnly) {
  ex::E3Options o;  // seed 7, 20000 iterations
  const ex::E3Scenario sc = ex::make_e3_scenario(o);
  const auto all = ex::e3_stepsize_variants(sc);
  ASSERT_EQ(all.size(), 4u);
  const std::vector<ex::Variant> v = {all[0], all[2]};
  ASSERT_EQ(v[0].name, "fxdmlms");
  ASSERT_EQ(v[1].name, "fxlms_noncooperative");
  // At μ = 0.04 the non-cooperative excess comes from bursts of single nodes
  // near their own stability limit, so its trial mean is heavy-tailed: 2.0
  // and 1.8 dB above FxDMLMS over 4 and 8 trials (no burst in the
  // steady-state window), 5 to 7 dB over 10, 12, 16 or 20. The test takes
  // 20, twice the fewest whose mean contains a burst. Over 100 trials, 2
  // diverge and the other 98 are 2.8 dB behind (docs/experiments.md).
  const ex::E3Sweep r = ex::run_e3_stepsize(sc, v, {0.005, 0.04}, few(20));
  const auto& fx = r.at("fxdmlms");
  const auto& non = r.at("fxlms_noncooperative");
  auto att = [&](const ex::E3SweepPoint& p) { return db(p.residual / r.primary); };
  // μ = 0.005: both converge, and every node reaches its floor on its own.
  ASSERT_FALSE(fx[0].diverged());
  ASSERT_FALSE(non[0].diverged());
  EXPECT_NEAR(att(non[0]), att(fx[0]), 0.5);
  // μ = 0.04: diffusion still converges; non-cooperative FxLMS is at least
  // 3 dB worse, or diverges and the watchdog reports it.
  ASSERT_FALSE(fx[1].diverged());
  EXPECT_EQ(fx[1].resets, 0u);
  if (non[1].diverged()) {
    EXPECT_GT(non[1].resets, 0u);
  } else {
    EXPECT_GE(att(non[1]) - att(fx[1]), 3.0);
  }
  // The larger step converges faster (settle time in iterations).
  EXPECT_LT(fx[1].settle, fx[0].settle);
}

TEST(E3ErrorNoise, DrawnPerNodeAtTheRequestedSnr) {
  ex::E3Options o;
  o.iterations = 20000;
  o.floor_record = 5000;
  o.error_noise = true;
  o.error_snr_lo_db = 15.0;
  o.error_snr_hi_db = 25.0;
  const ex::E3Scenario sc = ex::make_e3_scenario(o);
  const std::size_t n = sc.anc.config.nodes, frames = o.iterations;
  ASSERT_EQ(sc.error_snr_db.size(), n);
  const ex::E3Trial t = ex::make_e3_trial(sc, 0);
  ASSERT_EQ(t.error_noise.size(), n * frames);
  double p_energy = 0.0;
  for (double v : sc.anc.primary) p_energy += v * v;
  bool spread = false;
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_GE(sc.error_snr_db[k], 15.0);
    EXPECT_LE(sc.error_snr_db[k], 25.0);
    spread = spread || std::abs(sc.error_snr_db[k] - sc.error_snr_db[0]) > 1.0;
    double dp = 0.0, vp = 0.0;
    for (std::size_t i = 0; i < frames; ++i) {
      dp += t.signals.d[k * frames + i] * t.signals.d[k * frames + i];
      vp += t.error_noise[k * frames + i] * t.error_noise[k * frames + i];
    }
    // The noise power of the record against the exact σ²_k ‖P‖² / 10^(SNR/10)
    // (1 % standard error at 20000 samples), and the SNR against the record's d.
    EXPECT_NEAR(db(vp / static_cast<double>(frames)), db(sc.anc.variance[k] * p_energy) - sc.error_snr_db[k], 0.2)
        << "node " << k;
    EXPECT_NEAR(db(dp / vp), sc.error_snr_db[k], 0.5) << "node " << k;
  }
  EXPECT_TRUE(spread);
}

TEST(E3ErrorNoise, ReportedResidualIsTheAcousticOne) {
  // μ = 0: the controller stays silent, so the acoustic residual is d itself;
  // at 0 dB SNR the measured e = d + v would be 3 dB above it.
  ex::E3Options o;
  o.iterations = 2000;
  o.floor_record = 5000;
  o.error_noise = true;
  o.error_snr_lo_db = o.error_snr_hi_db = 0.0;
  const ex::E3Scenario sc = ex::make_e3_scenario(o);
  ex::Variant still = ex::e3_learning_variants(sc)[0];
  still.config.mu_fast = still.config.mu_slow = 0.0;
  const ex::E3Result r = ex::run_e3(sc, {still}, few(2));
  const auto& rho = r.residual.at("fxdmlms");
  for (std::size_t i = 0; i < rho.size(); i += 97) EXPECT_NEAR(rho[i], r.primary[i], 1e-12 * r.primary[i]) << i;
}
