// SPDX-License-Identifier: Apache-2.0
// Polyphase decimator and its default design against naive references.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/design.hpp"
#include "anc/dsp/random.hpp"
#include "engine_harness.hpp"

using namespace anc;

namespace {

// "Convolve, then keep n = Δm + δ", the definition, with a full convolution.
std::vector<double> naive_decimate(const std::vector<double>& x, const std::vector<double>& b, std::size_t D,
                                   std::size_t ph) {
  std::vector<double> full(x.size(), 0.0);
  for (std::size_t n = 0; n < x.size(); ++n)
    for (std::size_t i = 0; i < b.size() && i <= n; ++i) full[n] += b[i] * x[n - i];
  std::vector<double> kept;
  for (std::size_t n = ph; n < x.size(); n += D) kept.push_back(full[n]);
  return kept;
}

// Runs the decimator over x in blocks of `block`; a guard region after the
// output catches writes past max_outputs().
std::vector<double> run(const std::vector<double>& x, const std::vector<double>& b, std::size_t D, std::size_t ph,
                        std::size_t block) {
  std::vector<double> state(dsp::PolyphaseDecimator<double>::state_size(b.size()));
  dsp::PolyphaseDecimator<double> dec(b, D, ph, state);
  std::vector<double> out;
  const double guard = 12345.678;
  for (std::size_t t = 0; t < x.size(); t += block) {
    const std::size_t len = std::min(block, x.size() - t);
    const std::size_t cap = dsp::PolyphaseDecimator<double>::max_outputs(len, D);
    std::vector<double> buf(cap + 4, guard);
    const std::size_t got = dec.process({x.data() + t, len}, {buf.data(), cap});
    EXPECT_LE(got, cap);
    for (std::size_t i = cap; i < buf.size(); ++i) EXPECT_EQ(buf[i], guard) << "overrun";
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<long>(got));
  }
  return out;
}

}  // namespace

TEST(Decimator, MatchesConvolveThenKeepForEverySetupAndBlockSize) {
  Rng rng(1);
  const auto x = test::gaussian_signal(rng, 1237);
  for (std::size_t D : {1u, 2u, 3u, 4u, 7u})
    for (std::size_t ph = 0; ph < D; ++ph)
      for (std::size_t taps : {1u, 2u, 13u, 33u}) {
        const auto b = test::gaussian_signal(rng, taps);
        const auto ref = naive_decimate(x, b, D, ph);
        const auto whole = run(x, b, D, ph, x.size());
        ASSERT_EQ(whole.size(), ref.size());
        double worst = 0.0;
        for (std::size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(whole[i] - ref[i]));
        EXPECT_LE(worst, 1e-12) << "D=" << D << " ph=" << ph << " taps=" << taps;
        for (std::size_t block : {1u, 7u, 64u, 300u}) {
          const auto split = run(x, b, D, ph, block);
          EXPECT_EQ(split, whole) << "D=" << D << " ph=" << ph << " taps=" << taps << " block=" << block;
        }
      }
}

TEST(Decimator, ConfigErrorsAreReportedOnce) {
  EXPECT_EQ(dsp::decimator_config_error(2, 1, 5), nullptr);
  EXPECT_NE(dsp::decimator_config_error(0, 0, 5), nullptr);
  EXPECT_NE(dsp::decimator_config_error(2, 2, 5), nullptr);
  EXPECT_NE(dsp::decimator_config_error(2, 0, 0), nullptr);
}

TEST(Decimator, ReportsGroupDelayOfLinearPhaseDesign) {
  std::vector<double> b(33), state(66);
  dsp::design_antialias<double>(b, 2);
  dsp::PolyphaseDecimator<double> dec(b, 2, 0, state);
  EXPECT_DOUBLE_EQ(dec.group_delay(), 16.0);
  // An impulse comes out at fast time (L−1)/2 = 16, i.e. slow sample 8, as the
  // largest value (the centre tap of the symmetric design).
  std::vector<double> x(80, 0.0), out(40);
  x[0] = 1.0;
  const std::size_t got = dec.process(x, out);
  ASSERT_EQ(got, 40u);
  std::size_t peak = 0;
  for (std::size_t m = 0; m < got; ++m)
    if (std::abs(out[m]) > std::abs(out[peak])) peak = m;
  EXPECT_EQ(peak * 2, 16u);
}

namespace {
double gain_db(const std::vector<double>& b, double f) {  // f in cycles per sample
  std::complex<double> acc = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i)
    acc += b[i] * std::polar(1.0, -2.0 * 3.14159265358979323846 * f * static_cast<double>(i));
  return 20.0 * std::log10(std::abs(acc));
}
}  // namespace

// The documented design: unity DC gain, symmetric, −6 dB at fs/(2Δ), and a
// stop band well below the pass band past the transition.
TEST(Design, KaiserSincAntialiasProperties) {
  for (std::size_t D : {2u, 3u, 4u}) {
    std::vector<double> b(dsp::default_decimator_taps(D));
    dsp::design_antialias<double>(b, D);
    double sum = 0.0;
    for (double v : b) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-12);
    for (std::size_t i = 0; i < b.size(); ++i) EXPECT_NEAR(b[i], b[b.size() - 1 - i], 1e-15);
    const double fc = 0.5 / static_cast<double>(D);
    EXPECT_NEAR(gain_db(b, fc), -6.02, 0.5) << "D=" << D;
    EXPECT_NEAR(gain_db(b, 0.25 * fc), 0.0, 0.05) << "pass band, D=" << D;
    EXPECT_LT(gain_db(b, 1.6 * fc), -50.0) << "stop band, D=" << D;
  }
}
