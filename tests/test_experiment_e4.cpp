// SPDX-License-Identifier: Apache-2.0
// E4 (acoustic coupling) and the multichannel Wiener floor: at coupling 0
// the floor is the sum of the per-node floors of the decoupled solver
// (anc_wiener_floor, an independent computation), no controller beats the
// floor, and the results do not depend on the thread count. Few trials and
// short records: seconds.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/sim/experiment_e4.hpp"
#include "anc/sim/wiener.hpp"

namespace {

namespace ex = anc::experiment;

ex::E4Options small_options() {
  ex::E4Options o;
  o.nodes = 4;
  o.radius = 0.8;
  o.couplings = {0.0, 1.0};
  o.iterations = 3000;
  o.floor_record = 6000;
  return o;
}

TEST(CoupledWiener, AtCouplingZeroTheFloorIsTheSumOfTheNodeFloors) {
  const ex::E4Scenario sc = ex::make_e4_scenario(small_options());
  const std::size_t n = sc.options.nodes, frames = 6000;
  anc::Rng rng(3, 1);
  std::vector<double> x(frames);
  for (double& v : x) v = rng.gaussian();
  std::vector<std::vector<double>> d(n, std::vector<double>(frames, 0.0));
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t t = 0; t < frames; ++t)
      for (std::size_t j = 0; j < sc.primary[l].size() && j <= t; ++j) d[l][t] += sc.primary[l][j] * x[t - j];
  const anc::EngineConfig c = sc.config(anc::Algorithm::multichannel, 0);
  const std::size_t skip = 700;
  const anc::WienerResult joint = anc::coupled_wiener_floor(x, d, sc.secondary[0], c, skip);
  double sum_floor = 0.0, sum_d = 0.0;
  for (std::size_t l = 0; l < n; ++l) {
    const anc::WienerResult one = anc::anc_wiener_floor(x, d[l], sc.secondary[0][l * n + l], c, skip);
    sum_floor += one.floor_power;
    sum_d += one.d_power;
  }
  EXPECT_NEAR(joint.d_power, sum_d, 1e-9 * sum_d);
  EXPECT_NEAR(joint.floor_power, sum_floor, 1e-6 * sum_d);
  // At coupling 1 the cross paths add degrees of freedom: the floor is no higher.
  const anc::WienerResult coupled = anc::coupled_wiener_floor(x, d, sc.secondary[1], c, skip);
  EXPECT_LT(coupled.floor_power, joint.d_power);
}

TEST(ExperimentE4, NoControllerBeatsTheFloorAndThreadsDoNotMatter) {
  const ex::E4Scenario sc = ex::make_e4_scenario(small_options());
  ex::RunOptions one, two;
  one.trials = two.trials = 2;
  one.threads = 1;
  two.threads = 2;
  const ex::E4Result a = ex::run_e4(sc, one), b = ex::run_e4(sc, two);
  const std::vector<double> floor = sc.floor_db();
  ASSERT_EQ(a.points.size(), 4u);
  for (std::size_t i = 0; i < a.points.size(); ++i)
    for (std::size_t c = 0; c < floor.size(); ++c) {
      EXPECT_EQ(a.points[i][c].attenuation_db, b.points[i][c].attenuation_db);
      // The floor is estimated from another record: 0.5 dB of slack.
      EXPECT_GT(a.points[i][c].attenuation_db, floor[c] - 0.5) << i << ' ' << c;
    }
  EXPECT_EQ(a.learning.values, b.learning.values);
  EXPECT_EQ(a.learning.names.size(), 4u);
  EXPECT_EQ(a.primary.size(), sc.options.iterations);
}

}  // namespace
