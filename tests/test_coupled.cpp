// SPDX-License-Identifier: Apache-2.0
// The coupled plant and its four controllers (SPEC §12) against the naive
// model of tests/coupled_model.hpp, in f64 (relative error) and f32 (SNR),
// and the identities that tie them to the decoupled engine: at coupling 0
// fxdmlms is today's engine bit for bit, multichannel is none with step
// μ/N, adfxlms is none with step a_ll·μ; on the full graph with uniform
// weights adfxlms is multichannel up to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "coupled_model.hpp"
#include "engine_harness.hpp"

namespace {

using namespace anc;
using anc::test::CoupledModel;

struct Case {
  std::string name;
  Algorithm algorithm = Algorithm::fxdmlms;
  bool normalized = false;
  std::size_t combine_every = 1;
  Update update = Update::every_sample;
  double leakage = 0.0;
  double coupling = 1.0;
  Topology topology = Topology::ring;
  Combination rule = Combination::metropolis;
};

std::vector<double> random_row(Rng& rng, std::size_t len, double scale) {
  std::vector<double> r(len);
  for (std::size_t i = 0; i < len; ++i) r[i] = scale * rng.gaussian() * std::exp(-0.4 * static_cast<double>(i));
  return r;
}

/// N² random paths, the cross paths (l != k) scaled by `coupling`.
std::vector<std::vector<double>> random_matrix(Rng& rng, std::size_t n, std::size_t len, double coupling) {
  std::vector<std::vector<double>> m;
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> r = random_row(rng, len, l == k ? 0.6 : 0.3);
      for (double& v : r) v *= l == k ? 1.0 : coupling;
      m.push_back(r);
    }
  return m;
}

Graph graph_for(Topology t, std::size_t n) {
  switch (t) {
    case Topology::full:
      return make_full(n);
    case Topology::geometric:
      return make_geometric(n, 0.6, 3);
    default:
      return make_ring(n);
  }
}

EngineConfig coupled_config(const Case& cs, std::size_t n, std::uint64_t seed) {
  Rng rng(seed, 7);
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = n;
  c.fast_taps = 5;
  c.slow_taps = 3;
  c.decimation = 2;
  c.decimator_taps = 9;
  c.mu_fast = cs.normalized ? 0.05 : 0.01;
  c.mu_slow = cs.normalized ? 0.04 : 0.008;
  c.normalized = cs.normalized;
  c.leakage = cs.leakage;
  c.update = cs.update;
  c.combine_every = cs.combine_every;
  c.algorithm = cs.algorithm;
  c.combination = combination_matrix(graph_for(cs.topology, n), cs.rule);
  c.secondary_matrix = random_matrix(rng, n, 6, cs.coupling);
  c.reference = true;
  return c;
}

struct Signals {
  std::vector<double> x, d;  // x: one channel; d: planar N × frames
};

Signals make_signals(std::size_t n, std::size_t frames, std::uint64_t seed) {
  Rng rng(seed, 11);
  Signals s;
  s.x = anc::test::gaussian_signal(rng, frames);
  s.d.assign(n * frames, 0.0);
  for (std::size_t l = 0; l < n; ++l) {
    const std::vector<double> p = random_row(rng, 8, 0.8);
    for (std::size_t t = 0; t < frames; ++t)
      for (std::size_t j = 0; j < p.size() && j <= t; ++j) s.d[l * frames + t] += p[j] * s.x[t - j];
  }
  return s;
}

CoupledModel run_model(const EngineConfig& c, const Engine<double>& ref, const Signals& s, std::size_t frames) {
  const auto dec = ref.decimator_taps();
  CoupledModel m(c, std::vector<double>(dec.begin(), dec.end()));
  std::vector<double> din(c.nodes);
  for (std::size_t t = 0; t < frames; ++t) {
    for (std::size_t l = 0; l < c.nodes; ++l) din[l] = s.d[l * frames + t];
    m.step(s.x[t], din);
  }
  return m;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> v = {
      {"fxdmlms", Algorithm::fxdmlms},
      {"fxdmlms_nlms_k3", Algorithm::fxdmlms, true, 3},
      {"none", Algorithm::none},
      {"multichannel", Algorithm::multichannel},
      {"multichannel_nlms_leak", Algorithm::multichannel, true, 1, Update::every_sample, 0.01},
      {"adfxlms", Algorithm::adfxlms},
      {"adfxlms_nlms", Algorithm::adfxlms, true},
      {"adfxlms_k3_slow", Algorithm::adfxlms, false, 3, Update::slow_rate},
      {"adfxlms_geometric_leak", Algorithm::adfxlms, false, 1, Update::every_sample, 0.02, 1.0, Topology::geometric},
  };
  return v;
}

class CoupledVsModel : public ::testing::TestWithParam<Case> {};

TEST_P(CoupledVsModel, DoubleMatchesTheNaiveModel) {
  const Case cs = GetParam();
  const std::size_t n = 5, frames = 1500;
  const EngineConfig c = coupled_config(cs, n, 1);
  Engine<double> eng(c);
  EXPECT_STREQ(eng.kernel_name(), "coupled-reference");
  const Signals s = make_signals(n, frames, 2);
  const auto r = anc::test::run_blocks(eng, s.x, s.d, frames, 37);
  const CoupledModel m = run_model(c, eng, s, frames);
  double peak = 0.0, err = 0.0;
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t t = 0; t < frames; ++t) {
      peak = std::max(peak, std::abs(m.e[l][t]));
      err = std::max(err, std::abs(r.e[l * frames + t] - m.e[l][t]));
    }
  EXPECT_LT(err, 1e-10 * peak) << "max |e - e_model| " << err << " of " << peak;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t i = 0; i < c.fast_taps; ++i) EXPECT_NEAR(eng.fast_weights(k)[i], m.w[k][i], 1e-10);
  EXPECT_EQ(eng.watchdog_resets(0), 0u);
  // Adaptation did something (what it reaches on these random paths is
  // the experiments' subject, not this test's).
  double wn = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    wn += [&] {
      double a = 0.0;
      for (double v : eng.fast_weights(k)) a += v * v;
      return a;
    }();
  EXPECT_GT(wn, 1e-6);
}

TEST_P(CoupledVsModel, FloatWithin60dBOfTheModel) {
  const Case cs = GetParam();
  const std::size_t n = 5, frames = 1500;
  const EngineConfig c = coupled_config(cs, n, 1);
  Engine<float> eng(c);
  Engine<double> ref(c);
  const Signals s = make_signals(n, frames, 2);
  const auto r =
      anc::test::run_blocks(eng, anc::test::cast_vector<float>(s.x), anc::test::cast_vector<float>(s.d), frames, 64);
  const CoupledModel m = run_model(c, ref, s, frames);
  double sig = 0.0, noise = 0.0;
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t t = 0; t < frames; ++t) {
      sig += m.e[l][t] * m.e[l][t];
      const double dv = static_cast<double>(r.e[l * frames + t]) - m.e[l][t];
      noise += dv * dv;
    }
  EXPECT_GT(10.0 * std::log10(sig / noise), 60.0);
}

INSTANTIATE_TEST_SUITE_P(Algorithms, CoupledVsModel, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

/// The diagonal of a matrix as the decoupled engine's N rows.
std::vector<std::vector<double>> diagonal(const std::vector<std::vector<double>>& m, std::size_t n) {
  std::vector<std::vector<double>> d;
  for (std::size_t k = 0; k < n; ++k) d.push_back(m[k * n + k]);
  return d;
}

/// The decoupled engine fed the shared reference on every node's channel.
template <class T>
std::vector<T> run_decoupled(EngineConfig c, const Signals& s, std::size_t frames) {
  const std::size_t n = c.nodes;
  c.secondary = diagonal(c.secondary_matrix, n);
  c.secondary_matrix.clear();
  c.algorithm = Algorithm::fxdmlms;
  Engine<T> eng(c);
  EXPECT_STREQ(eng.kernel_name(), "reference");
  std::vector<double> xs(n * frames);
  for (std::size_t k = 0; k < n; ++k) std::copy(s.x.begin(), s.x.end(), xs.begin() + static_cast<long>(k * frames));
  return anc::test::run_blocks(eng, anc::test::cast_vector<T>(xs), anc::test::cast_vector<T>(s.d), frames, 50).e;
}

template <class T>
std::vector<T> run_coupled(const EngineConfig& c, const Signals& s, std::size_t frames) {
  Engine<T> eng(c);
  return anc::test::run_blocks(eng, anc::test::cast_vector<T>(s.x), anc::test::cast_vector<T>(s.d), frames, 50).e;
}

template <class T>
void fxdmlms_at_coupling_zero_is_the_decoupled_engine(bool normalized, std::size_t every) {
  Case cs{"z", Algorithm::fxdmlms, normalized, every};
  cs.coupling = 0.0;
  const std::size_t n = 6, frames = 3000;
  const EngineConfig c = coupled_config(cs, n, 5);
  const Signals s = make_signals(n, frames, 6);
  const std::vector<T> a = run_coupled<T>(c, s, frames), b = run_decoupled<T>(c, s, frames);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "sample " << i;
}

TEST(CoupledIdentity, FxdmlmsAtCouplingZeroIsTheDecoupledEngineBitForBit) {
  fxdmlms_at_coupling_zero_is_the_decoupled_engine<double>(false, 1);
  fxdmlms_at_coupling_zero_is_the_decoupled_engine<double>(true, 2);
  fxdmlms_at_coupling_zero_is_the_decoupled_engine<float>(false, 1);
  fxdmlms_at_coupling_zero_is_the_decoupled_engine<float>(true, 3);
}

template <class T>
void multichannel_at_coupling_zero_is_none_with_mu_over_n(bool normalized) {
  Case cs{"z", Algorithm::multichannel, normalized};
  cs.coupling = 0.0;
  const std::size_t n = 4, frames = 3000;  // N a power of two: μ/N is exact
  const EngineConfig c = coupled_config(cs, n, 8);
  EngineConfig none = c;
  none.algorithm = Algorithm::none;
  none.mu_fast = c.mu_fast / static_cast<double>(n);
  none.mu_slow = c.mu_slow / static_cast<double>(n);
  const Signals s = make_signals(n, frames, 9);
  const std::vector<T> a = run_coupled<T>(c, s, frames), b = run_coupled<T>(none, s, frames);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "sample " << i;
}

TEST(CoupledIdentity, MultichannelAtCouplingZeroIsNoneWithStepMuOverN) {
  multichannel_at_coupling_zero_is_none_with_mu_over_n<double>(false);
  multichannel_at_coupling_zero_is_none_with_mu_over_n<double>(true);
  multichannel_at_coupling_zero_is_none_with_mu_over_n<float>(false);
}

double max_rel(const std::vector<double>& a, const std::vector<double>& b) {
  double peak = 0.0, err = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    peak = std::max(peak, std::abs(b[i]));
    err = std::max(err, std::abs(a[i] - b[i]));
  }
  return err / peak;
}

TEST(CoupledIdentity, AdfxlmsAtCouplingZeroIsNoneWithStepAllTimesMu) {
  // A ring with uniform weights: a_ll = 1/3 at every node.
  for (bool normalized : {false, true}) {
    Case cs{"z", Algorithm::adfxlms, normalized};
    cs.coupling = 0.0;
    cs.rule = Combination::uniform;
    const std::size_t n = 6, frames = 3000;
    const EngineConfig c = coupled_config(cs, n, 10);
    EngineConfig none = c;
    none.algorithm = Algorithm::none;
    none.mu_fast = c.mu_fast / 3.0;
    none.mu_slow = c.mu_slow / 3.0;
    const Signals s = make_signals(n, frames, 11);
    const double rel = max_rel(run_coupled<double>(c, s, frames), run_coupled<double>(none, s, frames));
    EXPECT_LT(rel, 1e-12) << "normalized " << normalized;
  }
}

TEST(CoupledIdentity, AdfxlmsOnTheFullGraphWithUniformWeightsIsMultichannel) {
  for (bool normalized : {false, true}) {
    Case cs{"full", Algorithm::adfxlms, normalized};
    cs.topology = Topology::full;
    cs.rule = Combination::uniform;
    const std::size_t n = 5, frames = 3000;
    const EngineConfig c = coupled_config(cs, n, 12);
    EngineConfig mc = c;
    mc.algorithm = Algorithm::multichannel;
    const Signals s = make_signals(n, frames, 13);
    const std::vector<double> a = run_coupled<double>(c, s, frames), b = run_coupled<double>(mc, s, frames);
    EXPECT_LT(max_rel(a, b), 1e-12) << "normalized " << normalized;
    // and not trivially: the cross paths matter (fxdmlms differs).
    EngineConfig fx = c;
    fx.algorithm = Algorithm::fxdmlms;
    EXPECT_GT(max_rel(run_coupled<double>(fx, s, frames), b), 1e-3);
  }
}

TEST(CoupledConfig, RejectsWhatItCannotRun) {
  Case cs{"bad", Algorithm::adfxlms};
  EngineConfig c = coupled_config(cs, 3, 1);
  EngineConfig bad = c;
  bad.secondary_matrix.pop_back();
  EXPECT_THROW(Engine<double>{bad}, std::invalid_argument);
  bad = c;
  bad.secondary = {{1.0}};
  EXPECT_THROW(Engine<double>{bad}, std::invalid_argument);
  bad = c;
  bad.secondary_matrix.clear();
  bad.secondary = {{1.0}};
  EXPECT_THROW(Engine<double>{bad}, std::invalid_argument);  // adfxlms without a coupled plant
  bad = c;
  bad.strategy = Strategy::centralized;
  EXPECT_THROW(Engine<double>{bad}, std::invalid_argument);
}

TEST(CoupledWatchdog, NonFiniteReferenceResetsEveryNodeAndOutputsStayFinite) {
  Case cs{"nan", Algorithm::adfxlms};
  const std::size_t n = 4, frames = 600;
  EngineConfig c = coupled_config(cs, n, 3);
  c.reference = false;  // the shell picks the coupled backend either way
  Engine<double> eng(c);
  Signals s = make_signals(n, frames, 4);
  s.x[300] = std::nan("");
  const auto r = anc::test::run_blocks(eng, s.x, s.d, frames, 64);
  for (double v : r.e) ASSERT_TRUE(std::isfinite(v));
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(eng.watchdog_resets(k), 1u);
}

}  // namespace
