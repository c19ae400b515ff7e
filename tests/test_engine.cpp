// SPDX-License-Identifier: Apache-2.0
// Engine<T> against independent naive references (SPEC §3–§5, §9).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "engine_harness.hpp"
#include "reference_model.hpp"

using namespace anc;
using namespace anc::test;

namespace {

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

struct Case {
  friend void PrintTo(const Case& cs, std::ostream* os) { *os << cs.name; }
  std::string name;
  Mode mode;
  std::size_t decimation, phase;
  Update update;
  std::size_t combine_every;
  bool normalized;
  double leakage;
  Strategy strategy;
  bool separate_slow;
};

EngineConfig config_for(const Case& cs, Rng& rng) {
  EngineConfig c;
  c.mode = cs.mode;
  c.nodes = 4;
  c.fast_taps = 5;
  c.slow_taps = 3;
  c.decimation = cs.decimation;
  c.phase = cs.phase;
  c.decimator_taps = 7;
  c.mu_fast = cs.normalized ? 0.3 : 0.02;
  c.mu_slow = cs.normalized ? 0.2 : 0.015;
  c.normalized = cs.normalized;
  c.leakage = cs.leakage;
  c.update = cs.update;
  c.combine_every = cs.combine_every;
  c.strategy = cs.strategy;
  c.separate_slow_input = cs.separate_slow;
  c.combination = combination_matrix(make_ring(4), Combination::metropolis);
  if (cs.mode != Mode::estimation) {
    for (std::size_t k = 0; k < c.nodes; ++k) c.secondary.push_back(gaussian_signal(rng, 3, 0.5));
    c.secondary[0][0] = 1.0;
    if (cs.mode == Mode::anc_live) c.secondary_model = c.secondary;
  }
  return c;
}

}  // namespace

class EngineVsReference : public ::testing::TestWithParam<Case> {};

// The engine equals the naive formula-by-formula model for every mode,
// schedule and option (double precision, ≤ 1e-12 absolute on O(1) signals).
TEST_P(EngineVsReference, MatchesNaiveModel) {
  const Case cs = GetParam();
  Rng rng(42, cs.decimation * 10 + cs.phase);
  const EngineConfig c = config_for(cs, rng);
  const std::size_t frames = 400, n = c.nodes;
  const auto x = gaussian_signal(rng, n * frames);
  const auto d = gaussian_signal(rng, n * frames);
  const auto slow = gaussian_signal(rng, n * frames);

  Engine<double> engine(c);
  const auto out = run_blocks(engine, x, d, frames, 13, cs.separate_slow ? &slow : nullptr);

  ReferenceModel ref(c, decimator_taps_for(c));
  for (std::size_t t = 0; t < frames; ++t) {
    std::vector<double> xi(n), di(n), si(n);
    for (std::size_t k = 0; k < n; ++k) {
      xi[k] = x[k * frames + t];
      di[k] = d[k * frames + t];
      si[k] = slow[k * frames + t];
    }
    ref.step(xi, di, cs.separate_slow ? &si : nullptr);
  }
  std::vector<double> ref_e, ref_y;
  for (std::size_t k = 0; k < n; ++k) {
    ref_e.insert(ref_e.end(), ref.e[k].begin(), ref.e[k].end());
    ref_y.insert(ref_y.end(), ref.y[k].begin(), ref.y[k].end());
  }
  EXPECT_LE(max_abs_diff(out.e, ref_e), 1e-12);
  EXPECT_LE(max_abs_diff(out.y, ref_y), 1e-12);
  // The adaptation did something: the output is not identically zero.
  double energy_y = 0.0;
  for (double v : out.y) energy_y += v * v;
  EXPECT_GT(energy_y, 1e-3);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < c.fast_taps; ++i) EXPECT_NEAR(engine.fast_weights(k)[i], ref.w[k][i], 1e-12);
    for (std::size_t i = 0; i < c.slow_taps; ++i) EXPECT_NEAR(engine.slow_weights(k)[i], ref.h[k][i], 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, EngineVsReference,
    ::testing::Values(
        Case{"est_d2p0", Mode::estimation, 2, 0, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false},
        Case{"est_d2p1", Mode::estimation, 2, 1, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false},
        Case{"est_d3p2_slowrate", Mode::estimation, 3, 2, Update::slow_rate, 1, false, 0.0, Strategy::diffusion, false},
        Case{"est_d3p1_combine3", Mode::estimation, 3, 1, Update::every_sample, 3, false, 0.0, Strategy::diffusion,
             false},
        Case{"est_nlms_leak", Mode::estimation, 2, 1, Update::every_sample, 1, true, 0.05, Strategy::diffusion, false},
        Case{"est_centralized", Mode::estimation, 2, 0, Update::every_sample, 1, false, 0.0, Strategy::centralized,
             false},
        Case{"est_central_nlms", Mode::estimation, 3, 1, Update::slow_rate, 1, true, 0.01, Strategy::centralized,
             false},
        Case{"est_separate_slow", Mode::estimation, 4, 3, Update::every_sample, 2, false, 0.0, Strategy::diffusion,
             true},
        Case{"anc_d2p0", Mode::anc_offline, 2, 0, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false},
        Case{"anc_d3p2", Mode::anc_offline, 3, 2, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false},
        Case{"anc_d2p1_slowrate_c2", Mode::anc_offline, 2, 1, Update::slow_rate, 2, false, 0.0, Strategy::diffusion,
             false},
        Case{"anc_nlms_leak", Mode::anc_offline, 4, 2, Update::every_sample, 1, true, 0.02, Strategy::diffusion, false},
        Case{"anc_centralized", Mode::anc_offline, 2, 1, Update::every_sample, 1, false, 0.0, Strategy::centralized,
             false},
        Case{"anc_d1", Mode::anc_offline, 1, 0, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false},
        Case{"live_d2p1", Mode::anc_live, 2, 1, Update::every_sample, 1, false, 0.0, Strategy::diffusion, false}),
    [](const ::testing::TestParamInfo<Case>& p) { return p.param.name; });

// Issue test 3: with Δ = 1, a one-tap unity decimator and μ1 = μ2, DMLMS is
// single-rate diffusion LMS on the concatenated regressor [x(n..n−M1+1);
// x(n..n−M2+1)] — written here as the textbook ATC diffusion LMS.
TEST(Engine, DeltaOneEqualsSingleRateDiffusionOnConcatenatedRegressor) {
  const std::size_t n = 5, m1 = 4, m2 = 3, frames = 1500, dim = m1 + m2;
  const double mu = 0.03;
  const Graph g = make_geometric(n, 0.6, 3);
  EngineConfig c;
  c.mode = Mode::estimation;
  c.nodes = n;
  c.fast_taps = m1;
  c.slow_taps = m2;
  c.decimation = 1;
  c.phase = 0;
  c.decimator_coeffs = {1.0};
  c.mu_fast = c.mu_slow = mu;
  c.combination = combination_matrix(g, Combination::metropolis);

  Rng rng(5);
  const auto x = gaussian_signal(rng, n * frames);
  std::vector<double> d(n * frames);
  const auto wo = gaussian_signal(rng, dim);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      double z = 0.0;
      for (std::size_t i = 0; i < dim; ++i) {
        const std::size_t lag = i < m1 ? i : i - m1;
        z += t >= lag ? wo[i] * x[k * frames + t - lag] : 0.0;
      }
      d[k * frames + t] = z + 0.1 * rng.gaussian();
    }

  Engine<double> engine(c);
  const auto out = run_blocks(engine, x, d, frames, 64);

  // Textbook ATC diffusion LMS.
  std::vector<std::vector<double>> w(n, std::vector<double>(dim, 0.0)), phi = w;
  std::vector<double> e(n * frames);
  for (std::size_t t = 0; t < frames; ++t) {
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> r(dim);
      for (std::size_t i = 0; i < dim; ++i) {
        const std::size_t lag = i < m1 ? i : i - m1;
        r[i] = t >= lag ? x[k * frames + t - lag] : 0.0;
      }
      double yk = 0.0;
      for (std::size_t i = 0; i < dim; ++i) yk += w[k][i] * r[i];
      const double ek = d[k * frames + t] - yk;
      e[k * frames + t] = ek;
      for (std::size_t i = 0; i < dim; ++i) phi[k][i] = w[k][i] + mu * ek * r[i];
    }
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < dim; ++i) {
        double acc = 0.0;
        for (std::size_t l = 0; l < n; ++l) acc += c.combination(l, k) * phi[l][i];
        w[k][i] = acc;
      }
  }
  EXPECT_LE(max_abs_diff(out.e, e), 1e-12);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < m1; ++i) EXPECT_NEAR(engine.fast_weights(k)[i], w[k][i], 1e-12);
}

// Issue test 4: combination = none is N independent LMS filters.
TEST(Engine, NoCombinationEqualsIndependentLms) {
  const std::size_t n = 3, m1 = 6, frames = 2000;
  EngineConfig c;
  c.mode = Mode::estimation;
  c.nodes = n;
  c.fast_taps = m1;
  c.slow_taps = 0;
  c.mu_fast = 0.01;
  c.combination = combination_matrix(make_full(n), Combination::none);
  Rng rng(9);
  const auto x = gaussian_signal(rng, n * frames);
  const auto d = gaussian_signal(rng, n * frames);
  Engine<double> engine(c);
  const auto out = run_blocks(engine, x, d, frames, 7);

  for (std::size_t k = 0; k < n; ++k) {
    std::vector<double> w(m1, 0.0);
    double worst = 0.0;
    for (std::size_t t = 0; t < frames; ++t) {
      double yk = 0.0;
      for (std::size_t i = 0; i < m1 && i <= t; ++i) yk += w[i] * x[k * frames + t - i];
      const double ek = d[k * frames + t] - yk;
      for (std::size_t i = 0; i < m1 && i <= t; ++i) w[i] += c.mu_fast * ek * x[k * frames + t - i];
      worst = std::max(worst, std::abs(ek - out.e[k * frames + t]));
    }
    EXPECT_LE(worst, 1e-12) << "node " << k;
  }
}

// Issue test 7: identical outputs for any block split, float and double.
template <class T>
void check_block_invariance(Mode mode) {
  Rng rng(11);
  EngineConfig c;
  c.mode = mode;
  c.nodes = 6;
  c.fast_taps = 16;
  c.slow_taps = 8;
  c.decimation = 3;
  c.phase = 1;
  c.mu_fast = c.mu_slow = 0.004;
  c.combine_every = 2;
  c.combination = combination_matrix(make_ring(6), Combination::metropolis);
  if (mode != Mode::estimation) c.secondary = {gaussian_signal(rng, 8, 0.4)};
  const std::size_t frames = 3001;
  const auto x = cast_vector<T>(gaussian_signal(rng, c.nodes * frames));
  const auto d = cast_vector<T>(gaussian_signal(rng, c.nodes * frames));
  Engine<T> whole_engine(c);
  const auto whole = run_blocks(whole_engine, x, d, frames, frames);
  for (std::size_t block : {1u, 7u, 64u, 300u}) {
    Engine<T> engine(c);
    const auto out = run_blocks(engine, x, d, frames, block);
    EXPECT_EQ(0, std::memcmp(out.e.data(), whole.e.data(), out.e.size() * sizeof(T))) << "block " << block;
    EXPECT_EQ(0, std::memcmp(out.y.data(), whole.y.data(), out.y.size() * sizeof(T))) << "block " << block;
  }
}

TEST(Engine, BitIdenticalForAnyBlockSplitDouble) { check_block_invariance<double>(Mode::anc_offline); }
TEST(Engine, BitIdenticalForAnyBlockSplitFloat) { check_block_invariance<float>(Mode::anc_offline); }
TEST(Engine, BitIdenticalForAnyBlockSplitEstimation) { check_block_invariance<float>(Mode::estimation); }

namespace {

EngineConfig small_anc_config() {
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = 4;
  c.fast_taps = 8;
  c.slow_taps = 4;
  c.mu_fast = c.mu_slow = 0.01;
  c.combination = combination_matrix(make_ring(4), Combination::metropolis);
  c.secondary = {{0.9, 0.3, -0.1}};
  c.telemetry_capacity = 1024;
  return c;
}

bool all_finite(const std::vector<float>& v) {
  for (float s : v)
    if (!std::isfinite(s)) return false;
  return true;
}

std::size_t divergence_records(Engine<float>& engine, std::uint32_t node) {
  std::size_t count = 0;
  TelemetryRecord r;
  while (engine.telemetry().try_pop(r))
    if (r.kind == TelemetryRecord::Kind::divergence && r.node == node) ++count;
  return count;
}

}  // namespace

// Issue test 8a: a NaN input sample ends in a reported reset and finite outputs.
TEST(Watchdog, NanInputResetsNodeAndOutputsStayFinite) {
  const EngineConfig c = small_anc_config();
  Rng rng(3);
  const std::size_t frames = 2000;
  auto x = cast_vector<float>(gaussian_signal(rng, c.nodes * frames, 0.3));
  auto d = cast_vector<float>(gaussian_signal(rng, c.nodes * frames, 0.3));
  x[2 * frames + 700] = std::numeric_limits<float>::quiet_NaN();
  d[1 * frames + 900] = std::numeric_limits<float>::infinity();
  Engine<float> engine(c);
  const auto out = run_blocks(engine, x, d, frames, 64);
  EXPECT_TRUE(all_finite(out.e));
  EXPECT_TRUE(all_finite(out.y));
  EXPECT_EQ(engine.watchdog_resets(2), 1u);
  EXPECT_EQ(engine.watchdog_resets(1), 1u);
  EXPECT_EQ(engine.watchdog_resets(0), 0u);
  EXPECT_EQ(divergence_records(engine, 2), 1u);
  for (std::size_t k = 0; k < c.nodes; ++k)
    for (float w : engine.fast_weights(k)) EXPECT_TRUE(std::isfinite(w));
}

// Issue test 8b: a deliberately unstable μ ends in reported resets and finite outputs.
TEST(Watchdog, UnstableStepSizeResetsAndOutputsStayFinite) {
  EngineConfig c = small_anc_config();
  c.mu_fast = c.mu_slow = 50.0;
  Rng rng(4);
  const std::size_t frames = 4000;
  const auto x = cast_vector<float>(gaussian_signal(rng, c.nodes * frames));
  const auto d = cast_vector<float>(gaussian_signal(rng, c.nodes * frames));
  Engine<float> engine(c);
  const auto out = run_blocks(engine, x, d, frames, 64);
  EXPECT_TRUE(all_finite(out.e));
  EXPECT_TRUE(all_finite(out.y));
  std::uint32_t total = 0;
  for (std::size_t k = 0; k < c.nodes; ++k) total += engine.watchdog_resets(k);
  EXPECT_GT(total, 0u);
  for (float v : out.y) EXPECT_LE(std::abs(v), c.watchdog_output_limit);
}

// Control messages arrive over the SPSC queue and act at the next block.
TEST(Control, FreezeBypassResetAndStepSize) {
  // No combination, so μ = 0 leaves the weights exactly where they are
  // (with diffusion, μ = 0 still averages neighbours).
  EngineConfig c = small_anc_config();
  c.combination = combination_matrix(make_ring(4), Combination::none);
  Rng rng(8);
  const std::size_t frames = 512;
  const auto x = cast_vector<float>(gaussian_signal(rng, c.nodes * frames));
  const auto d = cast_vector<float>(gaussian_signal(rng, c.nodes * frames));
  Engine<float> engine(c);
  run_blocks(engine, x, d, frames, 64);
  const std::vector<float> w_before(engine.fast_weights(0).begin(), engine.fast_weights(0).end());

  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::freeze, -1, 0.0}));
  run_blocks(engine, x, d, frames, 64);
  EXPECT_TRUE(std::equal(w_before.begin(), w_before.end(), engine.fast_weights(0).begin()));

  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0}));
  auto out = run_blocks(engine, x, d, frames, 64);
  for (float v : out.y) EXPECT_EQ(v, 0.0f);

  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::bypass_off, -1, 0.0}));
  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::resume, -1, 0.0}));
  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::set_mu_fast, -1, 0.0}));
  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::set_mu_slow, -1, 0.0}));
  run_blocks(engine, x, d, frames, 64);
  EXPECT_TRUE(std::equal(w_before.begin(), w_before.end(), engine.fast_weights(0).begin()));

  ASSERT_TRUE(engine.control().try_push({ControlMessage::Kind::reset, 0, 0.0}));
  run_blocks(engine, x, d, 1, 1);
  for (float w : engine.fast_weights(0)) EXPECT_EQ(w, 0.0f);
  for (float w : engine.fast_weights(1)) EXPECT_NE(w, 0.0f);
}

TEST(Config, InvalidSetupsAreRejectedNamingTheKey) {
  auto expect_error = [](EngineConfig c, const std::string& key) {
    try {
      Engine<double> e(c);
      ADD_FAILURE() << "accepted invalid " << key;
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(key), std::string::npos) << ex.what();
    }
  };
  EngineConfig ok;
  ok.mode = Mode::estimation;
  EngineConfig c = ok;
  c.decimation = 0;
  expect_error(c, "rates.decimation");
  c = ok;
  c.phase = 2;
  expect_error(c, "rates.phase");
  c = ok;
  c.fast_taps = 0;
  expect_error(c, "filter.fast_taps");
  c = ok;
  c.mu_fast = -0.1;
  expect_error(c, "filter.mu_fast");
  c = ok;
  c.combine_every = 0;
  expect_error(c, "network.combine_every");
  c = ok;
  c.mode = Mode::anc_offline;
  expect_error(c, "paths.secondary");
}

// A node reset mid-stream clears weights and histories but keeps the slow
// schedule on global time (n = Δm + δ). Independent check: resetting every
// node at n0 must equal running, without reset, on inputs zeroed before n0
// (zero input leaves zero weights and zero histories). n0 is chosen off the
// slow grid, where restarting the decimator's schedule would shift it.
TEST(Control, NodeResetKeepsTheSlowScheduleOnGlobalTime) {
  for (bool reference : {true, false}) {
    EngineConfig c;
    c.mode = Mode::estimation;
    c.nodes = 3;
    c.fast_taps = 4;
    c.slow_taps = 3;
    c.decimation = 3;
    c.phase = 1;
    c.mu_fast = c.mu_slow = 0.02;
    c.combine_every = 2;
    c.reference = reference;
    c.combination = combination_matrix(make_ring(3), Combination::metropolis);
    const std::size_t frames = 600, n0 = 101;  // (101 − 1) mod 3 ≠ 0
    Rng rng(77);
    const auto x = gaussian_signal(rng, c.nodes * frames);
    const auto d = gaussian_signal(rng, c.nodes * frames);
    auto xz = x, dz = d;
    for (std::size_t k = 0; k < c.nodes; ++k)
      for (std::size_t t = 0; t < n0; ++t) xz[k * frames + t] = dz[k * frames + t] = 0.0;

    Engine<double> with_reset(c);
    std::vector<double> e_reset(c.nodes * frames);
    for (std::size_t t = 0; t < frames; t = (t < n0 ? n0 : frames)) {
      if (t == n0) {
        ASSERT_TRUE(with_reset.control().try_push({ControlMessage::Kind::reset, -1, 0.0}));
      }
      BlockIo<double> io;
      io.frames = (t < n0 ? n0 : frames) - t;
      io.x = {x.data() + t, frames};
      io.d = {d.data() + t, frames};
      io.e = {e_reset.data() + t, frames};
      with_reset.process(io);
    }
    Engine<double> zeroed(c);
    const auto out = run_blocks(zeroed, xz, dz, frames, frames);
    for (std::size_t k = 0; k < c.nodes; ++k) {
      for (std::size_t t = n0; t < frames; ++t) {
        ASSERT_EQ(e_reset[k * frames + t], out.e[k * frames + t])
            << "reference=" << reference << " k=" << k << " t=" << t;
      }
    }
  }
}
