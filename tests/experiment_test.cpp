// SPDX-License-Identifier: Apache-2.0
// The science of the paper's experiments, on few trials: the orderings the
// paper claims (diffusion beats non-cooperation, centralized bounds
// diffusion, the two-rate model beats single-rate on a two-rate system) and
// the E3 residual against the Wiener floor. Plus the pieces the figures rest
// on: trial-order reduction, the exact output power, the zeros of S.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/dsp/random.hpp"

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
