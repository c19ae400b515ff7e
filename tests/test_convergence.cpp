// SPDX-License-Identifier: Apache-2.0
// Issue test 6: the algorithms converge to the known optima.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/scenario.hpp"
#include "anc/sim/wiener.hpp"
#include "engine_harness.hpp"

using namespace anc;

// DMLMS estimation: network MSD below −40 dB at 40 dB SNR, against the true
// two-rate system [w°; h°] (unit norm).
TEST(Convergence, EstimationReachesMsdBelowMinus40dB) {
  const std::size_t n = 8, m1 = 5, m2 = 4, frames = 20000;
  EngineConfig c;
  c.mode = Mode::estimation;
  c.nodes = n;
  c.fast_taps = m1;
  c.slow_taps = m2;
  c.decimation = 2;
  c.mu_fast = c.mu_slow = 0.01;
  c.combination = combination_matrix(make_geometric(n, 0.5, 2), Combination::metropolis);
  Rng rng(21);
  auto theta = test::gaussian_signal(rng, m1 + m2);
  double norm = 0.0;
  for (double v : theta) norm += v * v;
  for (double& v : theta) v /= std::sqrt(norm);

  // z_k from the same two-rate regressor the definition uses (default decimator).
  const std::vector<double> dec = decimator_taps_for(c);
  dsp::TwoRateShape shape{m1, m2, 2, 0, dec.size(), 0};
  std::vector<double> x(n * frames), d(n * frames);
  for (std::size_t k = 0; k < n; ++k) {
    std::vector<double> storage(dsp::TwoRateRegressor<double>::storage_size(shape));
    dsp::TwoRateRegressor<double> reg(shape, dec, {}, storage);
    const double sd = std::sqrt(rng.uniform(0.1, 0.4));
    std::vector<double> z(frames);
    double pz = 0.0;
    for (std::size_t t = 0; t < frames; ++t) {
      x[k * frames + t] = sd * rng.gaussian();
      reg.step(x[k * frames + t], x[k * frames + t]);
      z[t] = dsp::dot(theta.data(), reg.fast(), m1) + dsp::dot(theta.data() + m1, reg.slow(), m2);
      pz += z[t] * z[t];
    }
    const double noise_sd = std::sqrt(pz / frames / 1e4);  // 40 dB SNR
    for (std::size_t t = 0; t < frames; ++t) d[k * frames + t] = z[t] + noise_sd * rng.gaussian();
  }
  Engine<double> engine(c);
  test::run_blocks(engine, x, d, frames, 64);
  double msd = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < m1; ++i) msd += std::pow(engine.fast_weights(k)[i] - theta[i], 2);
    for (std::size_t i = 0; i < m2; ++i) msd += std::pow(engine.slow_weights(k)[i] - theta[m1 + i], 2);
  }
  msd /= static_cast<double>(n);
  const double msd_db = 10.0 * std::log10(msd);
  RecordProperty("msd_db", std::to_string(msd_db));
  EXPECT_LT(msd_db, -40.0);
}

// FxDMLMS: the steady-state residual is within 1 dB of the Wiener bound
// computed with Eigen from the same record.
TEST(Convergence, AncResidualWithinOneDbOfWienerBound) {
  AncScenarioOptions o;
  o.nodes = 4;
  o.radius = 0.8;
  o.seed = 7;
  o.mu = 0.004;
  const AncScenario sc = make_anc_scenario(o);
  const std::size_t frames = 60000, n = sc.config.nodes;
  const AncSignals sig = make_anc_signals(sc, frames, 7, 0);
  Engine<double> engine(sc.config);
  const auto out = test::run_blocks(engine, sig.x, sig.d, frames, 64);

  const std::size_t tail = 10000;
  double pe = 0.0, floor_power = 0.0, pd = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t t = frames - tail; t < frames; ++t) pe += std::pow(out.e[k * frames + t], 2);
    const WienerResult w = anc_wiener_floor({sig.x.data() + k * frames, frames}, {sig.d.data() + k * frames, frames},
                                            sc.secondary, sc.config, 64);
    floor_power += w.floor_power;
    pd += w.d_power;
  }
  pe /= static_cast<double>(tail);
  const double residual_db = 10.0 * std::log10(pe / pd);
  const double floor_db = 10.0 * std::log10(floor_power / pd);
  RecordProperty("residual_db", std::to_string(residual_db));
  RecordProperty("floor_db", std::to_string(floor_db));
  EXPECT_LT(floor_db, -10.0) << "scenario too easy to be a test";
  EXPECT_GE(residual_db, floor_db - 0.2) << "below the Wiener bound: the bound or the engine is wrong";
  EXPECT_LE(residual_db, floor_db + 1.0);
}
