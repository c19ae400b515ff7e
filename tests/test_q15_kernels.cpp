// SPDX-License-Identifier: Apache-2.0
// Q15 kernels (dsp/q15*.hpp) against the scalar reference model
// (q15_reference.hpp): bit-exact on random and full-scale vectors over the
// awkward sizes, CMSIS arithmetic on hand-computed vectors, and accuracy
// against double precision in engineering units (dB SNR, LSB).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "anc/dsp/design.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_combine.hpp"
#include "anc/dsp/q15_decimator.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/dsp/q15_two_rate_regressor.hpp"
#include "anc/dsp/random.hpp"
#include "q15_reference.hpp"

namespace {

using anc::dsp::q15_t;
using Vec = std::vector<q15_t>;

const std::size_t kLengths[] = {1, 2, 13, 33};
const std::size_t kBlocks[] = {1, 7, 64, 300};

Vec random_q15(anc::Rng& rng, std::size_t n) {
  Vec v(n);
  for (auto& s : v) s = static_cast<q15_t>(static_cast<std::int32_t>(rng.next() >> 48) - 32768);
  return v;
}
Vec constant(std::size_t n, q15_t value) { return Vec(n, value); }

/// Inputs of one case: random, and the full-scale extremes that must saturate.
std::vector<std::pair<Vec, Vec>> cases(anc::Rng& rng, std::size_t taps, std::size_t len) {
  std::vector<std::pair<Vec, Vec>> c;
  c.emplace_back(random_q15(rng, taps), random_q15(rng, len));
  c.emplace_back(constant(taps, 32767), constant(len, 32767));
  c.emplace_back(constant(taps, -32768), constant(len, -32768));
  c.emplace_back(constant(taps, -32768), constant(len, 32767));
  c.emplace_back(constant(taps, 32767), constant(len, -32768));
  return c;
}

TEST(Q15Fir, BitExactAgainstReferenceAllSizesAndBlocks) {
  anc::Rng rng(11);
  const std::size_t len = 601;
  for (std::size_t taps : kLengths) {
    for (const auto& [b, x] : cases(rng, taps, len)) {
      const Vec want = q15ref::fir(b, x);
      for (std::size_t block : kBlocks) {
        Vec state(anc::dsp::FirQ15::state_size(taps));
        anc::dsp::FirQ15 fir(b, state);
        Vec got(len + 8, 0x5a5a);  // guard region after the output
        for (std::size_t i = 0; i < len; i += block) {
          const std::size_t m = std::min(block, len - i);
          fir.process(std::span<const q15_t>(x).subspan(i, m), std::span<q15_t>(got).subspan(i, m));
        }
        for (std::size_t i = len; i < got.size(); ++i) ASSERT_EQ(got[i], 0x5a5a) << "overrun";
        got.resize(len);
        ASSERT_EQ(got, want) << "taps " << taps << " block " << block;
      }
    }
  }
}

TEST(Q15Fir, FullScaleSaturatesWithTheRightSignAndNeverWraps) {
  for (std::size_t taps : kLengths) {
    const Vec pos = q15ref::fir(constant(taps, -32768), constant(50, -32768));  // (−1)(−1) = +1 → 32767
    const Vec neg = q15ref::fir(constant(taps, 32767), constant(50, -32768));
    Vec state(anc::dsp::FirQ15::state_size(taps));
    Vec b1 = constant(taps, -32768), b2 = constant(taps, 32767), xs = constant(50, -32768);
    anc::dsp::FirQ15 fa(b1, state);
    Vec out(50);
    fa.process(xs, out);
    for (q15_t v : out) ASSERT_EQ(v, 32767);
    Vec state2(anc::dsp::FirQ15::state_size(taps));
    anc::dsp::FirQ15 fb(b2, state2);
    fb.process(xs, out);
    // 32767·(−32768)·t >> 15 = −32767·t: exact for one tap, saturated beyond.
    EXPECT_EQ(out[0], -32767);
    for (std::size_t i = 1; i < 50 && taps > 1; ++i) ASSERT_EQ(out[i], -32768);
    EXPECT_EQ(pos.back(), 32767);
    EXPECT_EQ(neg.back(), taps == 1 ? -32767 : -32768);
  }
}

// The CMSIS arithmetic by hand: Σ products in 64 bits, >> 15 floors (also for
// negatives), then saturation.
TEST(Q15Fir, HandComputedCmsisArithmetic) {
  {
    const Vec b = {16384, -8192};  // 0.5, −0.25
    const Vec x = {32767, -1, 1, -32768, 0};
    Vec st(anc::dsp::FirQ15::state_size(2)), y(5);
    anc::dsp::FirQ15 f(b, st);
    f.process(x, y);
    // n=0: 16384·32767 = 536854528 → /32768 = 16383.5 → 16383 (truncation, not 16384)
    EXPECT_EQ(y[0], 16383);
    // n=1: 16384·(−1) − 8192·32767 = −268443648 → −8192.5 → −8193 (floor, not −8192)
    EXPECT_EQ(y[1], -8193);
    // n=2: 16384·1 − 8192·(−1) = 24576 → 0.75 → 0
    EXPECT_EQ(y[2], 0);
    // n=3: 16384·(−32768) − 8192·1 = −536879104 → −16384.25 → −16385
    EXPECT_EQ(y[3], -16385);
    // n=4: 0 − 8192·(−32768) = 268435456 → 8192 exactly
    EXPECT_EQ(y[4], 8192);
  }
  {
    const Vec b = {-32768};  // −1 × −1 = +1 does not fit: 2^30 >> 15 = 32768 → 32767
    const Vec x = {-32768, 32767};
    Vec st(anc::dsp::FirQ15::state_size(1)), y(2);
    anc::dsp::FirQ15 f(b, st);
    f.process(x, y);
    EXPECT_EQ(y[0], 32767);
    EXPECT_EQ(y[1], -32767);
  }
  {
    const Vec b = {32767, 32767};  // gain ~2: 2·32767² = 2147352578 → 65534 → 32767
    const Vec x = {32767, 32767, -32768, -32768};
    Vec st(anc::dsp::FirQ15::state_size(2)), y(4);
    anc::dsp::FirQ15 f(b, st);
    f.process(x, y);
    EXPECT_EQ(y[0], 32766);   // 32767² = 1073676289 → 32766.0000305 → 32766
    EXPECT_EQ(y[1], 32767);   // saturated
    EXPECT_EQ(y[2], -1);      // 32767·(−32768 + 32767) = −32767 → −0.99997 → −1
    EXPECT_EQ(y[3], -32768);  // −2147418112 → −65534 → saturated
  }
}

TEST(Q15Decimator, HandComputedCmsisArithmetic) {
  const Vec b = {16384, 16384};  // mean of two samples
  const Vec x = {100, 201, -3, -4, 32767, 32767};
  Vec st(anc::dsp::DecimatorQ15::state_size(2)), u(3);
  anc::dsp::DecimatorQ15 d0(b, 2, 0, st);  // arm_fir_decimate_q15: outputs at n = 0, 2, 4
  ASSERT_EQ(d0.process(x, u), 3u);
  EXPECT_EQ(u[0], 50);                     // 100/2
  EXPECT_EQ(u[1], 99);                     // (−3 + 201)/2
  EXPECT_EQ(u[2], 16381);                  // (32767 − 4)/2 = 16381.5 → 16381
  anc::dsp::DecimatorQ15 d1(b, 2, 1, st);  // phase 1: n = 1, 3, 5
  ASSERT_EQ(d1.process(x, u), 3u);
  EXPECT_EQ(u[0], 150);                   // 301/2 = 150.5 → 150
  EXPECT_EQ(u[1], -4);                    // −7/2 = −3.5 → −4 (floor)
  EXPECT_EQ(u[2], 32767);                 // (32767 + 32767)/2 exactly
  const Vec big = {32767, 32767, 32767};  // gain 3 saturates
  Vec st3(anc::dsp::DecimatorQ15::state_size(3));
  anc::dsp::DecimatorQ15 d3(big, 3, 2, st3);
  const Vec xs = {-32768, -32768, -32768};
  Vec o(1);
  ASSERT_EQ(d3.process(xs, o), 1u);
  EXPECT_EQ(o[0], -32768);
}

TEST(Q15Decimator, BitExactAgainstReferenceAllFactorsPhasesBlocks) {
  anc::Rng rng(12);
  const std::size_t len = 601;
  for (std::size_t taps : kLengths)
    for (std::size_t factor : {1u, 2u, 3u, 5u})
      for (std::size_t phase = 0; phase < factor; ++phase)
        for (const auto& [b, x] : cases(rng, taps, len)) {
          const Vec want = q15ref::decimate(b, factor, phase, x);
          for (std::size_t block : kBlocks) {
            Vec st(anc::dsp::DecimatorQ15::state_size(taps));
            anc::dsp::DecimatorQ15 dec(b, factor, phase, st);
            Vec got;
            Vec out(anc::dsp::DecimatorQ15::max_outputs(block, factor));
            for (std::size_t i = 0; i < len; i += block) {
              const std::size_t m = std::min(block, len - i);
              const std::size_t c = dec.process(std::span<const q15_t>(x).subspan(i, m), out);
              ASSERT_LE(c, anc::dsp::DecimatorQ15::max_outputs(m, factor));
              got.insert(got.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(c));
            }
            ASSERT_EQ(got, want) << "taps " << taps << " factor " << factor << " phase " << phase;
          }
        }
}

TEST(Q15TwoRateRegressor, BitExactAgainstReference) {
  anc::Rng rng(13);
  const std::size_t len = 300;
  for (std::size_t m1 : kLengths)
    for (std::size_t m2 : {0u, 1u, 2u, 13u})
      for (std::size_t ls : {0u, 1u, 13u})
        for (std::size_t factor : {1u, 2u, 3u}) {
          const std::size_t phase = factor - 1;
          anc::dsp::TwoRateShape sh{m1, m2, factor, phase, 13, ls};
          const Vec dec = random_q15(rng, 13), model = random_q15(rng, ls);
          const Vec x = random_q15(rng, len), s = random_q15(rng, len);
          const auto ref = q15ref::two_rate(m1, m2, factor, phase, dec, model, x, s);
          Vec storage(anc::dsp::TwoRateRegressorQ15::storage_size(sh));
          anc::dsp::TwoRateRegressorQ15 r(sh, dec, model, storage);
          for (std::size_t n = 0; n < len; ++n) {
            r.step(x[n], s[n]);
            ASSERT_EQ(Vec(r.fast(), r.fast() + m1), ref.fast[n]);
            ASSERT_EQ(Vec(r.slow(), r.slow() + m2), ref.slow[n]);
            if (ls > 0) {
              ASSERT_EQ(Vec(r.filtered_fast(), r.filtered_fast() + m1), ref.ffast[n]);
              if (m2 > 0) {
                ASSERT_EQ(Vec(r.filtered_slow(), r.filtered_slow() + m2), ref.fslow[n]) << n;
              }
            }
          }
        }
}

TEST(Q15Lms, OutputAndUpdateBitExactIncludingSaturation) {
  anc::Rng rng(14);
  for (std::size_t n : kLengths)
    for (int p = 0; p <= anc::dsp::kQ15MaxPostShift; ++p)
      for (int trial = 0; trial < 40; ++trial) {
        const bool full = trial % 4 == 0;
        const Vec w = full ? constant(n, trial % 8 ? 32767 : -32768) : random_q15(rng, n);
        const Vec x = full ? constant(n, -32768) : random_q15(rng, n);
        const Vec h = random_q15(rng, n / 2), u = random_q15(rng, n / 2);
        ASSERT_EQ(anc::dsp::lms_output_q15(w.data(), x.data(), n, h.data(), u.data(), h.size(), p),
                  q15ref::lms_output(w, x, h, u, p));
        const q15_t mu = static_cast<q15_t>(rng.next() >> 49);  // [0, 32767]
        const q15_t e = full ? q15_t{-32768} : random_q15(rng, 1)[0];
        const std::uint32_t gamma = trial % 3 == 0 ? 0u : static_cast<std::uint32_t>(rng.next() >> 40);
        const bool normalized = trial % 2 == 1;
        const std::int64_t power = anc::dsp::energy_q15(x.data(), n) + anc::dsp::energy_q15(u.data(), u.size());
        const std::int64_t eps = 1 + static_cast<std::int64_t>(rng.next() >> 50);
        const std::int64_t lam = anc::dsp::leak_q47(mu, gamma);
        const auto st =
            normalized ? anc::dsp::nlms_step_q15(mu, e, power, eps, lam, p) : anc::dsp::lms_step_q15(mu, e, lam, p);
        ASSERT_EQ(st.shift, q15ref::update_shift(normalized, power, eps, p));
        Vec got(n);
        anc::dsp::lms_update_q15(got.data(), w.data(), x.data(), n, st);
        ASSERT_EQ(got, q15ref::lms_update(w, x, mu, e, gamma, st.shift)) << "n " << n << " p " << p;
        Vec alias = w;  // out may alias w
        anc::dsp::lms_update_q15(alias.data(), alias.data(), x.data(), n, st);
        ASSERT_EQ(alias, got);
      }
}

// mac_q15 (vectorized at run time on x86) against a plain int64 loop: random
// and full-scale operands, the one pair that wraps in 32 bits (all −32768),
// every length up to 40 and a long one.
TEST(Q15Mac, BitExactAgainstInt64LoopIncludingTheWrappingPair) {
  anc::Rng rng(5);
  auto naive = [](std::int64_t acc, const Vec& a, const Vec& b) {
    for (std::size_t i = 0; i < a.size(); ++i) acc += std::int64_t{a[i]} * std::int64_t{b[i]};
    return acc;
  };
  for (std::size_t n = 0; n <= 40; ++n) {
    for (int trial = 0; trial < 6; ++trial) {
      Vec a = random_q15(rng, n), b = random_q15(rng, n);
      if (trial == 1) a.assign(n, q15_t{-32768}), b.assign(n, q15_t{-32768});  // every pair wraps
      if (trial == 2) a.assign(n, q15_t{-32768}), b.assign(n, q15_t{32767});
      if (trial == 3)
        for (std::size_t i = 0; i < n; ++i) a[i] = b[i] = (i % 3) ? q15_t{-32768} : q15_t{32767};
      const std::int64_t acc0 = trial == 4 ? -(std::int64_t{1} << 40) : 12345;
      ASSERT_EQ(anc::dsp::mac_q15(acc0, a.data(), b.data(), n), naive(acc0, a, b)) << "n " << n << " trial " << trial;
    }
  }
  // Every misalignment of either operand, full-scale runs mixed with random values.
  for (std::size_t n = 0; n <= 40; ++n)
    for (std::size_t oa = 0; oa < 8; ++oa)
      for (std::size_t ob = 0; ob < 8; ++ob) {
        Vec a = random_q15(rng, n + 8), b = random_q15(rng, n + 8);
        for (std::size_t i = 0; i < a.size(); ++i)
          if (i % 5 < 2) a[i] = b[i] = q15_t{-32768};
        const Vec as(a.begin() + static_cast<std::ptrdiff_t>(oa), a.begin() + static_cast<std::ptrdiff_t>(oa + n));
        const Vec bs(b.begin() + static_cast<std::ptrdiff_t>(ob), b.begin() + static_cast<std::ptrdiff_t>(ob + n));
        ASSERT_EQ(anc::dsp::mac_q15(-7, a.data() + oa, b.data() + ob, n), naive(-7, as, bs))
            << "n " << n << " offsets " << oa << " " << ob;
      }
  Vec a(4099, q15_t{-32768}), b(4099, q15_t{-32768});
  EXPECT_EQ(anc::dsp::mac_q15(0, a.data(), b.data(), a.size()), std::int64_t{4099} << 30);
  // The longest arrays of the vector loop (n < 2^17) and beyond, at both extremes.
  for (const std::size_t n : {(std::size_t{1} << 17) - 1, std::size_t{1} << 17}) {
    Vec big(n, q15_t{-32768}), pos(n, q15_t{32767});
    EXPECT_EQ(anc::dsp::mac_q15(0, big.data(), big.data(), n), static_cast<std::int64_t>(n) << 30) << n;
    EXPECT_EQ(anc::dsp::mac_q15(0, big.data(), pos.data(), n), -static_cast<std::int64_t>(n) * 32768 * 32767) << n;
  }
  static_assert(anc::dsp::mac_q15(0, nullptr, nullptr, 0) == 0);
}

// The SSE2 update (lms_update_q15_fast) against the scalar kernel, bit for
// bit: random and extreme α (μ·e over the whole Q15 × Q15 range), r and w
// (full scale, saturating), every shift it takes and one beyond, lengths
// around the 8-tap vectors, in place too.
TEST(Q15Lms, FastUpdateBitExactAgainstScalar) {
  anc::Rng rng(11);
  const std::int32_t alphas[] = {
      0, 1, -1, 32767 * 32767, -32767 * 32768, 32767 * -32768 + 1, 1 << 15, -(1 << 15), (1 << 15) - 1, 12345 * 678};
  std::size_t checked = 0;
  for (int shift = 14; shift <= 42; ++shift) {
    for (std::size_t n : {1u, 7u, 8u, 9u, 16u, 24u, 37u}) {
      for (int trial = 0; trial < 12; ++trial) {
        Vec w = random_q15(rng, n), r = random_q15(rng, n);
        if (trial % 3 == 0)
          for (std::size_t i = 0; i < n; ++i) {
            r[i] = (i % 2) ? q15_t{-32768} : q15_t{32767};
            w[i] = (i % 3) ? q15_t{32767} : q15_t{-32768};
          }
        anc::dsp::LmsStepQ15 st;
        st.shift = shift;
        st.lambda = 0;
        const auto mu = static_cast<std::int32_t>(std::floor(rng.uniform(0.0, 32768.0)));
        const auto e = static_cast<std::int32_t>(std::floor(rng.uniform(-32768.0, 32768.0)));
        st.alpha = trial < 10 ? alphas[trial] : mu * e;
        Vec want(n), got(n), alias = w;
        anc::dsp::lms_update_q15(want.data(), w.data(), r.data(), n, st);
        anc::dsp::lms_update_q15_fast(got.data(), w.data(), r.data(), n, st);
        anc::dsp::lms_update_q15_fast(alias.data(), alias.data(), r.data(), n, st);
        ASSERT_EQ(got, want) << "shift " << shift << " n " << n << " alpha " << st.alpha;
        ASSERT_EQ(alias, want) << "in place, shift " << shift << " n " << n;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 29u * 7u * 12u);
}

TEST(Q15Lms, UpdateRoundsToNearestAndSaturates) {
  // p = 0, s = 30: Δ = μ·e·r / 2^30. μ = 0.5, e = 0.5, r = 2^−15·3 → Δ = 0.75 LSB → +1
  // (truncation would give 0); r negative → −0.75 → −1 (truncation would give −1 too,
  // but −0.25 must give 0 where truncation gives −1).
  const Vec w = {0, 0, 0, 32767, -32768};
  const Vec r = {3, -3, -1, 32767, -32768};
  const auto st = anc::dsp::lms_step_q15(16384, 16384, 0, 0);
  Vec out(5);
  anc::dsp::lms_update_q15(out.data(), w.data(), r.data(), 5, st);
  EXPECT_EQ(out[0], 1);
  EXPECT_EQ(out[1], -1);
  EXPECT_EQ(out[2], 0);       // −0.25 LSB rounds to 0
  EXPECT_EQ(out[3], 32767);   // saturated, not wrapped
  EXPECT_EQ(out[4], -32768);  // 0.25·(−1) added to −1: saturated
}

TEST(Q15Combine, QuantizedColumnsSumToOneAndMatchReference) {
  anc::Rng rng(15);
  for (std::size_t n : {1u, 2u, 3u, 7u, 13u, 33u}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> c(n);
      double sum = 0;
      for (auto& v : c) sum += (v = rng.uniform() < 0.3 ? 0.0 : rng.uniform());
      if (sum == 0) c[0] = sum = 1;
      for (auto& v : c) v /= sum;
      std::vector<std::int32_t> q(n);
      ASSERT_TRUE(anc::dsp::quantize_column_q15(c.data(), n, q.data()));
      std::int64_t total = 0;
      for (std::size_t i = 0; i < n; ++i) {
        total += q[i];
        ASSERT_LE(std::abs(q[i] - c[i] * 32768.0), 1.0);  // within 1 LSB of the exact weight
        ASSERT_TRUE(c[i] != 0.0 || q[i] == 0);            // zero stays zero (off N_k)
      }
      ASSERT_EQ(total, 32768);
      ASSERT_EQ(q, q15ref::quantize_column(c));

      const std::size_t m = 13;
      Vec phi(n * m);
      for (auto& v : phi) v = random_q15(rng, 1)[0];
      if (trial % 5 == 0) std::fill(phi.begin(), phi.end(), static_cast<q15_t>(trial % 2 ? 32767 : -32768));
      std::vector<std::uint32_t> idx(n);
      for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<std::uint32_t>(i);
      Vec got(m);
      anc::dsp::combine_q15(got.data(), m, phi.data(), m, idx.data(), q.data(), n);
      std::vector<Vec> phis;
      for (std::size_t l = 0; l < n; ++l)
        phis.emplace_back(phi.begin() + static_cast<std::ptrdiff_t>(l * m),
                          phi.begin() + static_cast<std::ptrdiff_t>((l + 1) * m));
      ASSERT_EQ(got, q15ref::combine(phis, q));
    }
  }
}

TEST(Q15Combine, ConsensusIsAFixedPoint) {
  // Metropolis on a 3-node line: columns (2/3, 1/3, 0), (1/3, 1/3, 1/3), (0, 1/3, 2/3).
  const double third = 1.0 / 3.0;
  const std::vector<std::vector<double>> cols = {{2 * third, third, 0}, {third, third, third}, {0, third, 2 * third}};
  for (const auto& col : cols) {
    std::vector<std::int32_t> q(3);
    ASSERT_TRUE(anc::dsp::quantize_column_q15(col.data(), 3, q.data()));
    const std::uint32_t idx[3] = {0, 1, 2};
    for (q15_t v : {q15_t{-32768}, q15_t{-1}, q15_t{1}, q15_t{12345}, q15_t{32767}}) {
      const Vec phi(3, v);
      q15_t out;
      anc::dsp::combine_q15(&out, 1, phi.data(), 1, idx, q.data(), 3);
      EXPECT_EQ(out, v);
    }
  }
  const double bad[2] = {0.5, 0.6};
  std::int32_t q[2];
  EXPECT_FALSE(anc::dsp::quantize_column_q15(bad, 2, q));
}

// CMSIS-style accuracy: the Q15 output against double precision computed from
// the same (quantized) taps and input, for an input at −6 dBFS.
struct Accuracy {
  double snr_db = 0, max_lsb = 0;
};
Accuracy compare(const Vec& got, const std::vector<double>& ref) {
  double s = 0, n = 0, mx = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double err = anc::dsp::from_q15(got[i]) - ref[i];
    s += ref[i] * ref[i];
    n += err * err;
    mx = std::max(mx, std::abs(err) * 32768.0);
  }
  return {10 * std::log10(s / n), mx};
}

Vec minus6dbfs_noise(std::size_t len, std::uint64_t seed) {
  anc::Rng rng(seed);
  Vec x(len);
  for (auto& v : x) v = static_cast<q15_t>(std::lround(rng.uniform(-0.5, 0.5) * 32768.0));  // peak −6 dBFS
  return x;
}

TEST(Q15Accuracy, FirAndDecimatorSnrAgainstDouble) {
  const std::size_t len = 20000;
  const Vec x = minus6dbfs_noise(len, 16);
  for (std::size_t factor : {2u, 3u}) {
    std::vector<double> bd(anc::dsp::default_decimator_taps(factor));
    anc::dsp::design_antialias<double>(bd, factor);
    Vec b(bd.size());
    bool ok = true;
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = anc::dsp::to_q15(bd[i], ok);
    ASSERT_TRUE(ok);
    auto ref_at = [&](std::size_t n) {
      double acc = 0;
      for (std::size_t i = 0; i < b.size() && i <= n; ++i)
        acc += anc::dsp::from_q15(b[i]) * anc::dsp::from_q15(x[n - i]);
      return acc;
    };
    // FIR
    Vec st(anc::dsp::FirQ15::state_size(b.size())), y(len);
    anc::dsp::FirQ15 fir(b, st);
    fir.process(x, y);
    std::vector<double> yr(len);
    for (std::size_t n = 0; n < len; ++n) yr[n] = ref_at(n);
    const Accuracy af = compare(y, yr);
    // Decimator, every phase
    for (std::size_t phase = 0; phase < factor; ++phase) {
      Vec ds(anc::dsp::DecimatorQ15::state_size(b.size())), u(len);
      anc::dsp::DecimatorQ15 dec(b, factor, phase, ds);
      u.resize(dec.process(x, u));
      std::vector<double> ur;
      for (std::size_t n = phase; n < len; n += factor) ur.push_back(ref_at(n));
      const Accuracy ad = compare(u, ur);
      EXPECT_GE(ad.snr_db, 70.0) << "decimator factor " << factor << " phase " << phase;
      EXPECT_LE(ad.max_lsb, 5.0);
      std::printf("[q15 accuracy] decimator D=%zu phase=%zu: SNR %.1f dB, max error %.2f LSB\n", factor, phase,
                  ad.snr_db, ad.max_lsb);
    }
    EXPECT_GE(af.snr_db, 70.0) << "fir " << b.size() << " taps";
    EXPECT_LE(af.max_lsb, 5.0);
    std::printf("[q15 accuracy] fir %zu taps: SNR %.1f dB, max error %.2f LSB\n", b.size(), af.snr_db, af.max_lsb);
  }
}

}  // namespace
