// SPDX-License-Identifier: Apache-2.0
// Online secondary-path modelling on the reference path against the naive
// model of tests/online_model_ref.hpp (f64 and f32), the block invariance,
// the plant's change, and the validator's messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/validate.hpp"
#include "engine_harness.hpp"
#include "online_model_ref.hpp"

using namespace anc;

namespace {

struct Case {
  OnlineMethod method;
  OnlineModelConfig::Refilter refilter;
  OnlineModelConfig::Schedule schedule;
  bool normalized;  // the controller's NLMS
  bool change;      // the plant changes during the run
};

EngineConfig online_config(const Case& p) {
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = 3;
  c.fast_taps = 5;
  c.slow_taps = 3;
  c.decimation = 2;
  c.phase = 1;
  c.decimator_taps = 7;
  c.normalized = p.normalized;
  c.mu_fast = c.mu_slow = p.normalized ? 0.05 : 0.01;
  c.combination = combination_matrix(make_ring(3), Combination::metropolis);
  c.secondary = {{0.9, 0.4, -0.2}, {0.7, 0.5, 0.1}, {1.0, -0.3, 0.2}};
  c.secondary_model = {{0.8, 0.3}};  // a wrong initial model, shorter than the plant
  c.online.method = p.method;
  c.online.refilter = p.refilter;
  c.online.schedule = p.schedule;
  c.online.taps = 6;
  c.online.noise_rms = 0.3;
  c.online.noise_rms_min = 0.02;
  c.online.mu = 0.02;
  c.online.mu_min = 0.005;
  c.online.mu_max = 0.05;
  c.online.smoothing = 0.99;
  c.online.seed = 11;
  if (p.change) {
    c.plant_change.at = 700;
    c.plant_change.secondary = {{0.0, 0.0, 0.0, -0.63, -0.28, 0.14}};
  }
  return c;
}

struct Signals {
  std::size_t frames = 0;
  std::vector<double> x, d;  // planar
};

Signals make_signals(std::size_t nodes, std::size_t frames) {
  Signals s;
  s.frames = frames;
  Rng rng(5);
  s.x.resize(nodes * frames);
  s.d.resize(nodes * frames);
  for (double& v : s.x) v = rng.gaussian();
  for (std::size_t k = 0; k < nodes; ++k)  // d = a short primary path on x, plus a little noise
    for (std::size_t t = 0; t < frames; ++t) {
      const double* x = s.x.data() + k * frames;
      s.d[k * frames + t] = 0.6 * (t >= 3 ? x[t - 3] : 0.0) - 0.4 * (t >= 4 ? x[t - 4] : 0.0) + 0.01 * rng.gaussian();
    }
  return s;
}

/// Runs the engine (block size `block`) and the naive model over the same
/// signals; returns the largest |e − e_ref| and |ŝ − ŝ_ref| relative to the
/// RMS of d and to ‖ŝ_ref‖.
template <class T>
std::pair<double, double> compare(const EngineConfig& c, std::size_t frames, std::size_t block) {
  const Signals sig = make_signals(c.nodes, frames);
  Engine<T> engine(c);
  EXPECT_STREQ(engine.kernel_name(), "reference");
  const auto r = test::run_blocks(engine, test::cast_vector<T>(sig.x), test::cast_vector<T>(sig.d), frames, block);
  test::OnlineReferenceModel ref(c, decimator_taps_for(c));
  std::vector<double> xin(c.nodes), din(c.nodes);
  for (std::size_t t = 0; t < frames; ++t) {
    for (std::size_t k = 0; k < c.nodes; ++k) {
      xin[k] = sig.x[k * frames + t];
      din[k] = sig.d[k * frames + t];
    }
    ref.step(xin, din);
  }
  double d2 = 0.0, e_err = 0.0, m_err = 0.0;
  for (double v : sig.d) d2 += v * v;
  const double d_rms = std::sqrt(d2 / static_cast<double>(sig.d.size()));
  for (std::size_t k = 0; k < c.nodes; ++k) {
    for (std::size_t t = 0; t < frames; ++t)
      e_err = std::max(e_err, std::abs(static_cast<double>(r.e[k * frames + t]) - ref.e[k][t]) / d_rms);
    const auto m = engine.secondary_model(k);
    const auto& mr = ref.sh[k].back();
    EXPECT_EQ(m.size(), mr.size());
    double n2 = 0.0;
    for (double v : mr) n2 += v * v;
    for (std::size_t j = 0; j < m.size(); ++j)
      m_err = std::max(m_err, std::abs(static_cast<double>(m[j]) - mr[j]) / std::sqrt(n2));
  }
  return {e_err, m_err};
}

class OnlineVsNaive : public ::testing::TestWithParam<Case> {};

TEST_P(OnlineVsNaive, DoubleMatchesTheFormulas) {
  const auto [e_err, m_err] = compare<double>(online_config(GetParam()), 1500, 37);
  EXPECT_LT(e_err, 1e-9);  // relative to RMS(d)
  EXPECT_LT(m_err, 1e-9);  // relative to ‖ŝ‖
}

TEST_P(OnlineVsNaive, FloatWithinSinglePrecision) {
  // The noise draws are the same; f32 rounding in the closed loop stays small.
  const auto [e_err, m_err] = compare<float>(online_config(GetParam()), 1500, 64);
  EXPECT_LT(e_err, 1e-3);
  EXPECT_LT(m_err, 1e-3);
}

using R = OnlineModelConfig::Refilter;
using S = OnlineModelConfig::Schedule;
INSTANTIATE_TEST_SUITE_P(Variants, OnlineVsNaive,
                         ::testing::Values(Case{OnlineMethod::eriksson, R::recompute, S::fixed, false, false},
                                           Case{OnlineMethod::eriksson, R::transient, S::fixed, true, true},
                                           Case{OnlineMethod::akhtar, R::recompute, S::residual, true, true},
                                           Case{OnlineMethod::akhtar, R::transient, S::residual, false, false},
                                           Case{OnlineMethod::eriksson, R::recompute, S::residual, true, true}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           const Case& c = i.param;
                           return std::string(c.method == OnlineMethod::akhtar ? "akhtar" : "eriksson") +
                                  (c.refilter == R::recompute ? "_recompute" : "_transient") +
                                  (c.schedule == S::residual ? "_residual" : "_fixed") +
                                  (c.normalized ? "_nlms" : "_lms") + (c.change ? "_change" : "");
                         });

TEST(OnlineModel, AnyBlockSplitIsBitIdentical) {
  const EngineConfig c = online_config({OnlineMethod::akhtar, R::recompute, S::residual, true, true});
  const std::size_t frames = 1200;
  const Signals sig = make_signals(c.nodes, frames);
  const auto x = test::cast_vector<float>(sig.x), d = test::cast_vector<float>(sig.d);
  Engine<float> one(c);
  const auto a = test::run_blocks(one, x, d, frames, 1);
  for (const std::size_t block : {7u, 64u, 300u}) {
    Engine<float> other(c);
    const auto b = test::run_blocks(other, x, d, frames, block);
    EXPECT_EQ(a.e, b.e) << "block " << block;
    EXPECT_EQ(a.y, b.y) << "block " << block;
  }
}

TEST(OnlineModel, ResetRestoresTheInitialModelAndNoise) {
  const EngineConfig c = online_config({OnlineMethod::eriksson, R::recompute, S::fixed, true, false});
  const std::size_t frames = 800;
  const Signals sig = make_signals(c.nodes, frames);
  const auto x = test::cast_vector<double>(sig.x), d = test::cast_vector<double>(sig.d);
  Engine<double> engine(c);
  const auto a = test::run_blocks(engine, x, d, frames, 64);
  EXPECT_NE(engine.secondary_model(0)[0], 0.8);  // adapted
  engine.reset();
  EXPECT_EQ(engine.secondary_model(0)[0], 0.8);
  EXPECT_EQ(engine.secondary_model(0)[2], 0.0);  // zero-padded to L
  const auto b = test::run_blocks(engine, x, d, frames, 64);
  EXPECT_EQ(a.e, b.e);
}

TEST(OnlineModel, LoudspeakerSignalCarriesTheNoise) {
  // Frozen controller (μ = 0): y is the auxiliary noise alone, RMS noise_rms.
  EngineConfig c = online_config({OnlineMethod::eriksson, R::recompute, S::fixed, false, false});
  c.mu_fast = c.mu_slow = 0.0;
  const std::size_t frames = 20000;
  const Signals sig = make_signals(c.nodes, frames);
  Engine<double> engine(c);
  const auto r = test::run_blocks(engine, sig.x, sig.d, frames, 128);
  double y2 = 0.0;
  for (std::size_t t = 0; t < frames; ++t) y2 += r.y[t] * r.y[t];
  const double rms = std::sqrt(y2 / static_cast<double>(frames));
  EXPECT_NEAR(20.0 * std::log10(rms / c.online.noise_rms), 0.0, 0.1);  // dB
  EXPECT_DOUBLE_EQ(engine.auxiliary_rms(0), c.online.noise_rms);
}

TEST(PlantChange, ResidualFollowsTheNewPlant) {
  // A fixed controller y = x (w = 1, μ = 0) and d = 0: e = −s ∗ x before
  // sample 50 and −s_new ∗ x from it on, over the same history of y.
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = 1;
  c.fast_taps = 1;
  c.slow_taps = 0;
  c.mu_fast = c.mu_slow = 0.0;
  c.secondary = {{1.0, 0.5}};
  c.plant_change.at = 50;
  c.plant_change.secondary = {{0.0, 0.0, 0.0, -0.7, -0.35}};
  Engine<double> engine(c);
  const std::vector<double> w{1.0};
  ASSERT_TRUE(engine.load_weights(0, w, {}));
  const std::size_t frames = 100;
  Rng rng(3);
  std::vector<double> x(frames), d(frames, 0.0);
  for (double& v : x) v = rng.gaussian();
  const auto r = test::run_blocks(engine, x, d, frames, 16);
  for (std::size_t t = 0; t < frames; ++t) {
    const auto xa = [&](long i) { return i < 0 ? 0.0 : x[static_cast<std::size_t>(i)]; };
    const long n = static_cast<long>(t);
    const double want = t < 50 ? -(xa(n) + 0.5 * xa(n - 1)) : -(-0.7 * xa(n - 3) - 0.35 * xa(n - 4));
    EXPECT_NEAR(r.e[t], want, 1e-12) << "t = " << t;
  }
}

TEST(OnlineModel, ValidatorNamesTheKey) {
  const auto key_of = [](const EngineConfig& c, SampleFormat f = SampleFormat::floating) {
    const auto i = find_config_issue(c, f);
    return i ? i->key : std::string("(valid)");
  };
  const EngineConfig good = online_config({OnlineMethod::akhtar, R::recompute, S::residual, true, true});
  EXPECT_EQ(key_of(good), "(valid)");
  EngineConfig c = good;
  c.online.taps = 2;  // the initial model's length
  EXPECT_EQ(key_of(c), "(valid)");
  c.online.taps = 1;
  EXPECT_EQ(key_of(c), "online_model.taps");
  c = good;
  c.online.noise_rms = 0.0;
  EXPECT_EQ(key_of(c), "online_model.noise_rms");
  c = good;
  c.online.noise_rms_min = 1.0;
  EXPECT_EQ(key_of(c), "online_model.noise_rms_min");
  c = good;
  c.online.mu_min = 0.1;
  EXPECT_EQ(key_of(c), "online_model.mu_min");
  c = good;
  c.online.mu_max = 2.5;
  EXPECT_EQ(key_of(c), "online_model.mu");
  c = good;
  c.online.smoothing = 1.0;
  EXPECT_EQ(key_of(c), "online_model.smoothing");
  c = good;
  c.mode = Mode::estimation;
  EXPECT_EQ(key_of(c), "online_model.method");
  EXPECT_EQ(key_of(good, SampleFormat::q15), "online_model.method");
  c = good;
  c.plant_change.secondary = {{0.1}, {0.2}};  // neither 1 nor 3 rows
  EXPECT_EQ(key_of(c), "path_change.secondary");
  c = good;
  c.mode = Mode::anc_live;
  EXPECT_EQ(key_of(c), "path_change.at");
  EXPECT_THROW(Engine<float>{c}, std::invalid_argument);
}

}  // namespace
