// SPDX-License-Identifier: Apache-2.0
// Issue test 5: the filtered regressors x′, u′ of §4 are the gradient of
// (s ∗ y)(n) with respect to w and h. The plant output is computed naively
// (decimate by definition, hold, convolve) and differentiated numerically.
#include <gtest/gtest.h>

#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "engine_harness.hpp"

using namespace anc;

namespace {

struct Naive {
  std::vector<double> x, b, s;
  std::size_t m1, m2, D, ph;
  double xat(long t) const { return t < 0 ? 0.0 : x[static_cast<std::size_t>(t)]; }
  long m_of(long t) const {
    return t < static_cast<long>(ph) ? -1 : (t - static_cast<long>(ph)) / static_cast<long>(D);
  }
  double u(long m) const {
    if (m < 0) return 0.0;
    double acc = 0.0;
    for (std::size_t i = 0; i < b.size(); ++i)
      acc += b[i] * xat(static_cast<long>(D) * m + static_cast<long>(ph) - static_cast<long>(i));
    return acc;
  }
  double y(const std::vector<double>& w, const std::vector<double>& h, long t) const {
    if (t < 0) return 0.0;
    double acc = 0.0;
    for (std::size_t i = 0; i < m1; ++i) acc += w[i] * xat(t - static_cast<long>(i));
    for (std::size_t i = 0; i < m2; ++i) acc += h[i] * u(m_of(t) - static_cast<long>(i));
    return acc;
  }
  double plant(const std::vector<double>& w, const std::vector<double>& h, long n) const {
    double acc = 0.0;
    for (std::size_t j = 0; j < s.size(); ++j) acc += s[j] * y(w, h, n - static_cast<long>(j));
    return acc;
  }
};

}  // namespace

class FilteredRegressorGradient : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FilteredRegressorGradient, EqualsFiniteDifferenceOfPlantOutput) {
  const std::size_t D = GetParam();
  for (std::size_t ph = 0; ph < D; ++ph) {
    Rng rng(100 + D, ph);
    Naive nv;
    nv.m1 = 4;
    nv.m2 = 3;
    nv.D = D;
    nv.ph = ph;
    nv.b = test::gaussian_signal(rng, 5);
    nv.s = test::gaussian_signal(rng, 6);
    const std::size_t frames = 80;
    nv.x = test::gaussian_signal(rng, frames);
    const auto w0 = test::gaussian_signal(rng, nv.m1);
    const auto h0 = test::gaussian_signal(rng, nv.m2);

    dsp::TwoRateShape shape{nv.m1, nv.m2, D, ph, nv.b.size(), nv.s.size()};
    std::vector<double> storage(dsp::TwoRateRegressor<double>::storage_size(shape));
    dsp::TwoRateRegressor<double> reg(shape, nv.b, nv.s, storage);
    const double eps = 1e-3;
    for (std::size_t n = 0; n < frames; ++n) {
      reg.step(nv.x[n], nv.x[n]);
      if (n % 7 != 3 && n + 1 != frames) continue;  // check a spread of instants, incl. start-up
      const long t = static_cast<long>(n);
      for (std::size_t i = 0; i < nv.m1; ++i) {
        auto wp = w0, wm = w0;
        wp[i] += eps;
        wm[i] -= eps;
        const double g = (nv.plant(wp, h0, t) - nv.plant(wm, h0, t)) / (2 * eps);
        EXPECT_NEAR(reg.filtered_fast()[i], g, 1e-9) << "D=" << D << " ph=" << ph << " n=" << n << " w" << i;
      }
      for (std::size_t i = 0; i < nv.m2; ++i) {
        auto hp = h0, hm = h0;
        hp[i] += eps;
        hm[i] -= eps;
        const double g = (nv.plant(w0, hp, t) - nv.plant(w0, hm, t)) / (2 * eps);
        EXPECT_NEAR(reg.filtered_slow()[i], g, 1e-9) << "D=" << D << " ph=" << ph << " n=" << n << " h" << i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Decimation, FilteredRegressorGradient, ::testing::Values(2u, 3u));

// The paper's form u′(m) = u(m) ∗ s filtered at the slow rate is not the
// gradient: this test shows the difference is real, so the check above can fail.
TEST(FilteredRegressorGradient, SlowRateFilteringIsNotTheGradient) {
  Rng rng(7);
  Naive nv;
  nv.m1 = 2;
  nv.m2 = 3;
  nv.D = 2;
  nv.ph = 0;
  nv.b = {1.0};
  nv.s = test::gaussian_signal(rng, 4);
  nv.x = test::gaussian_signal(rng, 60);
  const long n = 50;
  std::vector<double> w0(nv.m1, 0.0), h0(nv.m2, 0.0);
  double worst = 0.0;
  for (std::size_t i = 0; i < nv.m2; ++i) {
    auto hp = h0;
    hp[i] = 1.0;
    const double g = nv.plant(w0, hp, n);
    double slow_filtered = 0.0;  // Σ_j s_j u(m(n) − i − j)
    for (std::size_t j = 0; j < nv.s.size(); ++j)
      slow_filtered += nv.s[j] * nv.u(nv.m_of(n) - static_cast<long>(i + j));
    worst = std::max(worst, std::abs(g - slow_filtered));
  }
  EXPECT_GT(worst, 1e-3);
}
