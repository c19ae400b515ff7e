// SPDX-License-Identifier: Apache-2.0
// FIR filter and delay line against a naive direct-form convolution.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "anc/dsp/arena.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "engine_harness.hpp"

using namespace anc;

TEST(Fir, MatchesDirectConvolutionForAwkwardSizes) {
  Rng rng(2);
  const auto x = test::gaussian_signal(rng, 1001);
  for (std::size_t taps : {1u, 2u, 13u, 25u}) {
    const auto b = test::gaussian_signal(rng, taps);
    std::vector<double> ref(x.size(), 0.0);
    for (std::size_t n = 0; n < x.size(); ++n)
      for (std::size_t i = 0; i < taps && i <= n; ++i) ref[n] += b[i] * x[n - i];
    for (std::size_t block : {1u, 7u, 64u, 300u, 1001u}) {
      std::vector<double> state(dsp::Fir<double>::state_size(taps));
      dsp::Fir<double> fir(b, state);
      std::vector<double> out(x.size() + 3, -1.0);
      for (std::size_t t = 0; t < x.size(); t += block) {
        const std::size_t len = std::min(block, x.size() - t);
        fir.process({x.data() + t, len}, {out.data() + t, len});
      }
      for (std::size_t n = 0; n < x.size(); ++n) ASSERT_NEAR(out[n], ref[n], 1e-12) << taps << " " << block;
      for (std::size_t n = x.size(); n < out.size(); ++n) EXPECT_EQ(out[n], -1.0) << "overrun";
    }
  }
}

TEST(Fir, ResetIsDeterministic) {
  Rng rng(3);
  const auto x = test::gaussian_signal(rng, 200);
  const auto b = test::gaussian_signal(rng, 9);
  std::vector<double> state(dsp::Fir<double>::state_size(b.size()));
  dsp::Fir<double> fir(b, state);
  std::vector<double> first(x.size()), second(x.size());
  fir.process(x, first);
  fir.reset();
  fir.process(x, second);
  EXPECT_EQ(first, second);
}

TEST(DelayLine, WindowIsNewestFirstAcrossWraps) {
  std::vector<int> storage(dsp::DelayLine<int>::storage_size(5));
  dsp::DelayLine<int> line(storage, 5);
  for (int v = 1; v <= 23; ++v) {
    line.push(v);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(line.window()[i], v - i > 0 ? v - i : 0);
  }
}

// Arena::take hands out consecutive pieces and refuses one that does not fit
// (a debug build stops at the assertion instead).
TEST(Arena, TakeChecksItsBounds) {
  std::vector<int> buf(10);
  anc::dsp::Arena<int> arena(buf);
  const auto a = arena.take(4), b = arena.take(6);
  EXPECT_EQ(a.data(), buf.data());
  EXPECT_EQ(b.data(), buf.data() + 4);
  EXPECT_EQ(b.size(), 6u);
  EXPECT_FALSE(arena.exhausted());
  EXPECT_DEBUG_DEATH(
      {
        const auto c = arena.take(1);
        EXPECT_TRUE(c.empty());
      },
      "storage smaller");
#ifdef NDEBUG
  EXPECT_TRUE(arena.exhausted());
  EXPECT_EQ(arena.used(), 10u);
#endif
}

// The storage sizes are constant expressions (a firmware sizes static buffers
// with them), and the regressor's matches its layout, counted here by hand:
// fast history 2·max(M1, Ls), slow history 2·M2, decimator 2·Ld, x' 2·M1,
// ū 2·Ls, f 2·((M2−1)Δ+1), u' M2.
TEST(Arena, RegressorStorageSizeIsConstexprAndChecked) {
  constexpr anc::dsp::TwoRateShape shape{16, 8, 2, 0, 33, 8};
  constexpr std::size_t n = anc::dsp::TwoRateRegressor<float>::storage_size(shape);
  static_assert(n == 2 * 16 + 2 * 8 + 2 * 33 + 2 * 16 + 2 * 8 + 2 * (7 * 2 + 1) + 8);
  std::array<float, n> storage{};
  std::vector<float> dec(33, 0.f), model(8, 0.f);
  const anc::dsp::TwoRateRegressor<float> fits(shape, dec, model, storage);
  EXPECT_TRUE(fits.ok());
  EXPECT_DEBUG_DEATH(
      {
        const anc::dsp::TwoRateRegressor<float> small(shape, dec, model, std::span<float>(storage).first(n - 1));
        EXPECT_FALSE(small.ok());
        EXPECT_EQ(small.shape().fast_taps, 0u);
      },
      "storage smaller");
}
