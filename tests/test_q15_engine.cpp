// SPDX-License-Identifier: Apache-2.0
// EngineQ15: bit-exact against the scalar reference network
// (q15_reference.hpp), ANC attenuation against the f64 engine on the E3
// scenario, robustness at full scale, and learning curves (written to
// q15_learning_curve.csv in the working directory).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/scenario.hpp"
#include "q15_reference.hpp"

namespace {

using anc::dsp::q15_t;
using Vec = std::vector<q15_t>;

q15_t quantize(double v) { return anc::dsp::sat16(std::llround(v * 32768.0)); }

/// Runs EngineQ15 over planar x, d in blocks of `block`; returns e.
Vec run_q15(anc::EngineQ15& eng, const Vec& x, const Vec& d, std::size_t frames, std::size_t nodes, std::size_t block) {
  Vec e(nodes * frames), xb(nodes * block), db(nodes * block), eb(nodes * block);
  for (std::size_t i = 0; i < frames; i += block) {
    const std::size_t m = std::min(block, frames - i);
    for (std::size_t k = 0; k < nodes; ++k)
      for (std::size_t t = 0; t < m; ++t) {
        xb[k * block + t] = x[k * frames + i + t];
        db[k * block + t] = d[k * frames + i + t];
      }
    anc::BlockIoQ15 io;
    io.frames = m;
    io.x = {xb.data(), block};
    io.d = {db.data(), block};
    io.e = {eb.data(), block};
    eng.process(io);
    for (std::size_t k = 0; k < nodes; ++k)
      for (std::size_t t = 0; t < m; ++t) e[k * frames + i + t] = eb[k * block + t];
  }
  return e;
}

TEST(EngineQ15, BitExactAgainstReferenceNetwork) {
  anc::Rng rng(21);
  const std::size_t frames = 600;
  // One node: the identity combination (EngineQ15 adapts in place).
  for (const std::size_t nodes : {std::size_t{3}, std::size_t{1}}) {
    const auto cm = anc::combination_matrix(anc::make_line(nodes), anc::Combination::metropolis);
    struct Case {
      bool anc, normalized;
      double leak;
      std::size_t m1, m2, factor, phase;
      int p;
    };
    const Case cases[] = {{true, false, 0.0, 13, 2, 2, 1, 2},
                          {true, true, 0.01, 2, 13, 3, 2, 1},
                          {false, false, 0.05, 1, 0, 1, 0, 0},
                          {false, true, 0.0, 33, 1, 2, 0, 3},
                          {true, false, 0.0, 13, 13, 2, 0, 0}};
    for (const Case& cs : cases) {
      anc::EngineConfig c;
      c.mode = cs.anc ? anc::Mode::anc_offline : anc::Mode::estimation;
      c.nodes = nodes;
      c.fast_taps = cs.m1;
      c.slow_taps = cs.m2;
      c.decimation = cs.factor;
      c.phase = cs.phase;
      c.decimator_taps = 13;
      c.mu_fast = 0.3;
      c.mu_slow = 0.2;
      c.normalized = cs.normalized;
      c.epsilon = 1e-3;
      c.leakage = cs.leak;
      c.q15_post_shift = cs.p;
      c.combination = cm;
      std::vector<double> path = {0.6, -0.3, 0.2, 0.1, -0.05};
      c.secondary = {path};

      q15ref::NetworkSpec sp;
      sp.nodes = nodes;
      sp.m1 = cs.m1;
      sp.m2 = cs.m2;
      sp.factor = cs.factor;
      sp.phase = cs.phase;
      sp.anc = cs.anc;
      sp.normalized = cs.normalized;
      sp.p = cs.p;
      sp.mu1 = quantize(0.3);
      sp.mu2 = quantize(0.2);
      sp.gamma_q32 = static_cast<std::uint32_t>(std::llround(std::ldexp(cs.leak, 32)));
      sp.eps = std::llround(std::ldexp(1e-3, 30));
      for (double v : anc::decimator_taps_for(c)) sp.dec.push_back(std::min<q15_t>(quantize(v), 32767));
      for (double v : path) sp.path.push_back(quantize(v));
      for (std::size_t k = 0; k < nodes; ++k) {
        std::vector<double> col(nodes);
        for (std::size_t l = 0; l < nodes; ++l) col[l] = cm(l, k);
        sp.c.push_back(q15ref::quantize_column(col));
      }

      Vec x(nodes * frames), d(nodes * frames);
      for (std::size_t i = 0; i < x.size(); ++i) {
        x[i] = quantize(0.5 * (2 * rng.uniform() - 1));
        d[i] = static_cast<q15_t>(i % 97 == 0 ? -32768 : quantize(0.9 * (2 * rng.uniform() - 1)));
      }
      const Vec want = q15ref::network(sp, x, d, frames);
      for (std::size_t block : {1u, 7u, 64u, 300u}) {
        anc::EngineQ15 eng(c);
        const Vec got = run_q15(eng, x, d, frames, nodes, block);
        ASSERT_EQ(got, want) << "nodes " << nodes << " anc " << cs.anc << " nlms " << cs.normalized << " block "
                             << block;
      }
    }
  }
}

/// A coupled plant of `nodes` (SPEC §12): own paths around 0.6, cross paths
/// `cross` times smaller and delayed by 1 + (l + k) % 3.
std::vector<std::vector<double>> coupled_matrix(std::size_t nodes, double cross) {
  std::vector<std::vector<double>> m;
  for (std::size_t l = 0; l < nodes; ++l)
    for (std::size_t k = 0; k < nodes; ++k) {
      const std::vector<double> own = {0.6 - 0.1 * static_cast<double>(k), -0.3, 0.2, 0.1, -0.05};
      std::vector<double> row(l == k ? 0 : 1 + (l + k) % 3, 0.0);
      for (double v : own) row.push_back(l == k ? v : cross * v);
      m.push_back(row);
    }
  return m;
}

// The coupled plant in Q15 (fxdmlms on a line graph, and none) against the
// formula-by-formula network of q15_reference.hpp, for any block size.
TEST(EngineQ15, CoupledFxdmlmsAndNoneBitExactAgainstReference) {
  anc::Rng rng(23);
  const std::size_t nodes = 3, frames = 600;
  const auto cm = anc::combination_matrix(anc::make_line(nodes), anc::Combination::metropolis);
  const auto matrix = coupled_matrix(nodes, 0.4);
  Vec x(nodes * frames), d(nodes * frames);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = quantize(0.5 * (2 * rng.uniform() - 1));
    d[i] = quantize(0.6 * (2 * rng.uniform() - 1));
  }
  for (const anc::Algorithm a : {anc::Algorithm::fxdmlms, anc::Algorithm::none})
    for (const bool normalized : {false, true}) {
      anc::EngineConfig c;
      c.mode = anc::Mode::anc_offline;
      c.nodes = nodes;
      c.fast_taps = 13;
      c.slow_taps = 4;
      c.decimation = 2;
      c.phase = 1;
      c.decimator_taps = 13;
      c.mu_fast = 0.3;
      c.mu_slow = 0.2;
      c.normalized = normalized;
      c.epsilon = 1e-3;
      c.combination = cm;
      c.secondary_matrix = matrix;
      c.algorithm = a;

      q15ref::NetworkSpec sp;
      sp.nodes = nodes;
      sp.m1 = 13;
      sp.m2 = 4;
      sp.factor = 2;
      sp.phase = 1;
      sp.normalized = normalized;
      sp.p = c.q15_post_shift;
      sp.mu1 = quantize(0.3);
      sp.mu2 = quantize(0.2);
      sp.eps = std::llround(std::ldexp(1e-3, 30));
      for (double v : anc::decimator_taps_for(c)) sp.dec.push_back(std::min<q15_t>(quantize(v), 32767));
      for (const auto& row : matrix) {
        sp.matrix.emplace_back();
        for (double v : row) sp.matrix.back().push_back(quantize(v));
      }
      for (std::size_t k = 0; k < nodes; ++k) {
        std::vector<double> col(nodes);
        for (std::size_t l = 0; l < nodes; ++l) col[l] = a == anc::Algorithm::none ? (l == k ? 1.0 : 0.0) : cm(l, k);
        sp.c.push_back(q15ref::quantize_column(col));
      }
      const Vec want = q15ref::network(sp, x, d, frames);
      for (std::size_t block : {1u, 7u, 64u}) {
        anc::EngineQ15 eng(c);
        const Vec got = run_q15(eng, x, d, frames, nodes, block);
        ASSERT_EQ(got, want) << anc::to_string(a) << " nlms " << normalized << " block " << block;
      }
    }
}

// At coupling 0 the coupled fxdmlms is the decoupled Q15 engine bit for bit
// (the same own paths, the shared reference on every node).
TEST(EngineQ15, CoupledAtCouplingZeroIsTheDecoupledEngine) {
  anc::Rng rng(29);
  const std::size_t nodes = 4, frames = 2000;
  anc::EngineConfig c;
  c.mode = anc::Mode::anc_offline;
  c.nodes = nodes;
  c.fast_taps = 16;
  c.slow_taps = 8;
  c.mu_fast = c.mu_slow = 0.05;
  c.normalized = true;
  c.combination = anc::combination_matrix(anc::make_ring(nodes), anc::Combination::metropolis);
  anc::EngineConfig decoupled = c;
  c.secondary_matrix = coupled_matrix(nodes, 0.0);
  for (std::size_t k = 0; k < nodes; ++k) decoupled.secondary.push_back(c.secondary_matrix[k * nodes + k]);
  Vec x(nodes * frames), d(nodes * frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const q15_t v = quantize(0.4 * (2 * rng.uniform() - 1));
    for (std::size_t k = 0; k < nodes; ++k) x[k * frames + i] = v;  // the shared reference
  }
  for (q15_t& v : d) v = quantize(0.3 * (2 * rng.uniform() - 1));
  anc::EngineQ15 a(c), b(decoupled);
  const Vec ea = run_q15(a, x, d, frames, nodes, 64), eb = run_q15(b, x, d, frames, nodes, 64);
  EXPECT_EQ(ea, eb);
  for (std::size_t k = 0; k < nodes; ++k) {
    const auto wa = a.fast_weights(k), wb = b.fast_weights(k);
    EXPECT_TRUE(std::equal(wa.begin(), wa.end(), wb.begin())) << "node " << k;
  }
  // adfxlms and multichannel stay f32/f64.
  c.algorithm = anc::Algorithm::adfxlms;
  EXPECT_THROW(anc::EngineQ15{c}, std::invalid_argument);
}

TEST(EngineQ15, RejectsValuesThatDoNotFitQ15NamingTheKey) {
  auto sc = anc::make_anc_scenario({});
  auto expect_key = [](anc::EngineConfig c, const std::string& key) {
    try {
      anc::EngineQ15 e(c);
      ADD_FAILURE() << "accepted, expected an error naming " << key;
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(key), std::string::npos) << ex.what();
    }
  };
  auto c = sc.config;
  c.mu_fast = 1.5;
  expect_key(c, "filter.mu_fast");
  c = sc.config;
  c.secondary = {{0.5, 1.2}};
  expect_key(c, "paths.secondary");
  c = sc.config;
  c.q15_post_shift = 9;
  expect_key(c, "filter.post_shift");
  c = sc.config;
  c.decimator_coeffs = {0.5, -1.5};
  expect_key(c, "rates.decimator_coeffs");
  c = sc.config;
  c.strategy = anc::Strategy::centralized;
  expect_key(c, "network.strategy");
}

// ---- ANC against the f64 engine on E3 --------------------------------------

struct Outcome {
  std::vector<double> e64, d;  // planar, real units
  Vec e15;
  std::uint64_t saturations = 0, resets = 0;
};

/// E3 scenario with noise scaled by `gain` (−20 dBFS: 0.1), an optional extra
/// primary delay, and μ scaled by 1/gain² so μσ² (speed, misadjustment) is E3's.
Outcome run_e3(std::uint64_t seed, std::size_t delay, double gain, double mu, std::size_t frames, bool f64 = true,
               int post_shift = 2) {
  anc::AncScenarioOptions o;
  o.seed = seed;
  auto sc = anc::make_anc_scenario(o);
  sc.config.mu_fast = sc.config.mu_slow = mu;
  sc.config.q15_post_shift = post_shift;
  const std::size_t n = sc.config.nodes;
  auto sig = anc::make_anc_signals(sc, frames, 7, 0);
  Outcome r;
  Vec xq(n * frames), dq(n * frames);
  std::vector<double> xd(n * frames);
  r.d.assign(n * frames, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      const std::size_t i = k * frames + t;
      xq[i] = quantize(gain * sig.x[i]);
      dq[i] = t >= delay ? quantize(gain * sig.d[i - delay]) : q15_t{0};
      xd[i] = anc::dsp::from_q15(xq[i]);  // both engines see the same samples
      r.d[i] = anc::dsp::from_q15(dq[i]);
    }
  anc::EngineQ15 q(sc.config);
  r.e15 = run_q15(q, xq, dq, frames, n, 64);
  for (std::size_t k = 0; k < n; ++k) {
    r.saturations += q.saturations(k);
    r.resets += q.watchdog_resets(k);
  }
  if (f64) {
    anc::Engine<double> eng(sc.config);
    r.e64.assign(n * frames, 0.0);
    anc::BlockIo<double> io;
    io.frames = frames;
    io.x = {xd.data(), frames};
    io.d = {r.d.data(), frames};
    io.e = {r.e64.data(), frames};
    eng.process(io);
  }
  return r;
}

/// Network residual power over frames [a, b) in dB relative to the primary noise.
template <class F>
double attenuation_db(F e_at, const std::vector<double>& d, std::size_t nodes, std::size_t frames, std::size_t a,
                      std::size_t b) {
  double pe = 0, pd = 0;
  for (std::size_t k = 0; k < nodes; ++k)
    for (std::size_t t = a; t < b; ++t) {
      const double e = e_at(k * frames + t);
      pe += e * e;
      pd += d[k * frames + t] * d[k * frames + t];
    }
  return 10 * std::log10(pe / pd);
}

TEST(EngineQ15, E3AttenuationWithinOneAndAHalfDbOfDoubleAtMinus20dBFS) {
  const std::size_t frames = 40000, nodes = 10;
  struct Case {
    std::uint64_t seed;
    std::size_t delay;
  };
  // Seed 2: the E3 set-up as drawn. Seed 1 with a 4-sample primary delay:
  // broadband control becomes causal and the attenuation deep (the harder test).
  for (const Case cs : {Case{2, 0}, Case{1, 4}}) {
    const Outcome r = run_e3(cs.seed, cs.delay, 0.1, 0.005 / (0.1 * 0.1), frames);
    const double a64 = attenuation_db([&](std::size_t i) { return r.e64[i]; }, r.d, nodes, frames, 30000, frames);
    const double a15 =
        attenuation_db([&](std::size_t i) { return anc::dsp::from_q15(r.e15[i]); }, r.d, nodes, frames, 30000, frames);
    std::printf("[q15 E3] seed %llu delay %zu: f64 %.2f dB, q15 %.2f dB\n", static_cast<unsigned long long>(cs.seed),
                cs.delay, a64, a15);
    EXPECT_LT(a64, -10.0) << "the scenario must attenuate for the comparison to mean anything";
    EXPECT_NEAR(a15, a64, 1.5);
    EXPECT_EQ(r.resets, 0u);
  }
}

TEST(EngineQ15, StableForAMillionSamplesAtFullScaleWithSaturation) {
  // Gaussian noise whose peaks reach full scale (RMS about −9 dBFS, peaks
  // clipped at 0 dBFS in x and d), 10^6 samples on each of the 10 nodes.
  const std::size_t frames = 1000000;
  const double gain = 0.35;
  const Outcome r = run_e3(1, 4, gain, 0.005 / (gain * gain), frames, false);
  const std::size_t nodes = 10;
  std::uint64_t rails = 0;
  for (q15_t v : r.e15) rails += (v == 32767 || v == -32768);
  const double a_first =
      attenuation_db([&](std::size_t i) { return anc::dsp::from_q15(r.e15[i]); }, r.d, nodes, frames, 0, 10000);
  const double a_last = attenuation_db([&](std::size_t i) { return anc::dsp::from_q15(r.e15[i]); }, r.d, nodes, frames,
                                       frames - 10000, frames);
  std::printf("[q15 full scale] saturated samples %llu, residual at rails %llu, first %.2f dB, last %.2f dB\n",
              static_cast<unsigned long long>(r.saturations), static_cast<unsigned long long>(rails), a_first, a_last);
  EXPECT_GT(r.saturations, 0u) << "the test must drive the engine into saturation";
  EXPECT_EQ(r.resets, 0u);
  EXPECT_LT(a_last, -10.0);    // still controlling, not diverged
  EXPECT_LT(a_last, a_first);  // and better than at the start
}

TEST(EngineQ15, ResidualKeepsFallingAsLongAsDoubleDoes) {
  // Slow learning (μσ² a tenth of E3's) so the curve spans a long decay into
  // small updates, where truncation would stall the Q15 weights.
  const std::size_t frames = 200000, nodes = 10, window = 4000;
  const Outcome r = run_e3(1, 4, 0.1, 0.05, frames);
  std::ofstream csv("q15_learning_curve.csv");
  csv << "sample,residual_f64_db,residual_q15_db\n";
  double worst_gap = -1e9, first64 = 0;
  std::vector<double> c64s, c15s;
  for (std::size_t a = 0; a < frames; a += window) {
    const double c64 = attenuation_db([&](std::size_t i) { return r.e64[i]; }, r.d, nodes, frames, a, a + window);
    const double c15 =
        attenuation_db([&](std::size_t i) { return anc::dsp::from_q15(r.e15[i]); }, r.d, nodes, frames, a, a + window);
    csv << a + window << ',' << c64 << ',' << c15 << '\n';
    if (a == 0) first64 = c64;
    c64s.push_back(c64);
    c15s.push_back(c15);
    worst_gap = std::max(worst_gap, c15 - c64);
  }
  // Final levels: the mean of the last ten windows (40000 samples).
  auto tail = [](const std::vector<double>& c) {
    double s = 0;
    for (std::size_t i = c.size() - 10; i < c.size(); ++i) s += c[i];
    return s / 10;
  };
  const double last64 = tail(c64s), last15 = tail(c15s);
  // Until it reaches the f64 floor, the Q15 curve must keep falling: no window
  // more than 0.3 dB (window noise) above the best Q15 level so far.
  double best15 = 1e9, worst_rise = -1e9;
  for (double c : c15s) {
    if (best15 > last64 + 0.5) worst_rise = std::max(worst_rise, c - best15);
    best15 = std::min(best15, c);
  }
  std::printf(
      "[q15 learning] f64 %.2f -> %.2f dB, q15 -> %.2f dB; largest transient lag of q15 behind f64 %.2f dB; "
      "largest rise before the floor %.2f dB (curves in q15_learning_curve.csv)\n",
      first64, last64, last15, worst_gap, worst_rise);
  EXPECT_LT(last64 - first64, -20.0) << "the f64 curve must fall a long way";
  EXPECT_NEAR(last15, last64, 0.5) << "the Q15 curve must reach the f64 floor, not stall above it";
  EXPECT_LT(worst_rise, 0.3) << "the Q15 curve must keep falling on the way down";
}

}  // namespace

namespace {

// Q15 analogue of Control.NodeResetKeepsTheSlowScheduleOnGlobalTime
// (test_engine.cpp): resetting every node at an n0 off the slow grid must
// give, from n0 on, exactly the run on inputs zeroed before n0 — the slow
// (decimated) schedule and the combine counter stay on global time.
TEST(EngineQ15, NodeResetKeepsTheSlowScheduleOnGlobalTime) {
  // Estimation mode, as the float test: in anc_offline the simulated plant
  // (the room) keeps the anti-noise emitted before n0, which a controller
  // reset rightly does not erase. Both update schedules.
  for (const bool slow_rate : {false, true}) {
    anc::EngineConfig c;
    c.mode = anc::Mode::estimation;
    c.update = slow_rate ? anc::Update::slow_rate : anc::Update::every_sample;
    c.nodes = 3;
    c.fast_taps = 4;
    c.slow_taps = 3;
    c.decimation = 3;
    c.phase = 1;
    c.mu_fast = c.mu_slow = 0.05;
    c.combine_every = 2;
    c.combination = anc::combination_matrix(anc::make_ring(3), anc::Combination::metropolis);
    const std::size_t frames = 600, n0 = 101;  // (101 − 1) mod 3 ≠ 0
    anc::Rng rng(77);
    Vec x(c.nodes * frames), d(c.nodes * frames);
    for (auto& v : x) v = quantize(0.2 * rng.gaussian());
    for (auto& v : d) v = quantize(0.2 * rng.gaussian());
    Vec xz = x, dz = d;
    for (std::size_t k = 0; k < c.nodes; ++k)
      for (std::size_t t = 0; t < n0; ++t) xz[k * frames + t] = dz[k * frames + t] = 0;

    anc::EngineQ15 with_reset(c);
    Vec e_reset(c.nodes * frames);
    for (std::size_t t = 0; t < frames; t = (t < n0 ? n0 : frames)) {
      if (t == n0) {
        ASSERT_TRUE(with_reset.control().try_push({anc::ControlMessage::Kind::reset, -1, 0.0}));
      }
      anc::BlockIoQ15 io;
      io.frames = (t < n0 ? n0 : frames) - t;
      io.x = {x.data() + t, frames};
      io.d = {d.data() + t, frames};
      io.e = {e_reset.data() + t, frames};
      with_reset.process(io);
    }
    anc::EngineQ15 zeroed(c);
    const Vec e_zero = run_q15(zeroed, xz, dz, frames, c.nodes, frames);
    std::size_t nonzero = 0;
    for (std::size_t k = 0; k < c.nodes; ++k) {
      for (std::size_t t = n0; t < frames; ++t) {
        ASSERT_EQ(e_reset[k * frames + t], e_zero[k * frames + t])
            << "slow_rate=" << slow_rate << " k=" << k << " t=" << t;
        nonzero += e_zero[k * frames + t] != 0;
      }
    }
    EXPECT_GT(nonzero, frames);  // the comparison is not between silent outputs
  }
}

}  // namespace
