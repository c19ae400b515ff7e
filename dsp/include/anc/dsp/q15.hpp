// SPDX-License-Identifier: Apache-2.0
// Q15 fixed-point primitives (§8 of the spec): the arithmetic every Q15 kernel
// is built from, following CMSIS-DSP's conventions so that this host code is a
// bit-exact model of an Arm target.
//
// Format: a Q15 sample is a std::int16_t v standing for v / 2^15, range
// [−1, 1 − 2^−15]. Kernels are separately named (…_q15) and work on
// std::int16_t; there are no macros that change meaning between builds. Every
// widening is explicit (int16 × int16 → int32 product, sums in int64) and every
// narrowing saturates (sat16); nothing ever wraps.
//
// Set-up helpers (to_q15, from_q15) use floating point and belong to
// construction time only; the per-sample kernels are integer-only.
// Real-time: everything here is noexcept, allocation-free and header-only,
// usable freestanding (no heap, no exceptions, no RTTI, no I/O).
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "anc/dsp/realtime.hpp"

#if defined(__SSE2__)
#  include <emmintrin.h>
#elif defined(__ARM_FEATURE_DSP)
#  include <arm_acle.h>

#  include <cstring>
#endif

namespace anc::dsp {

using q15_t = std::int16_t;

inline constexpr std::int32_t kQ15Max = 32767;
inline constexpr std::int32_t kQ15Min = -32768;
inline constexpr std::int32_t kQ15One = 32768;  // 1.0 in Q15 (not an int16: used for combination weights)

/// Saturates to the int16 range (CMSIS __SSAT(x, 16)).
ANC_REALTIME constexpr q15_t sat16(std::int64_t x) noexcept {
  return static_cast<q15_t>(x > kQ15Max ? kQ15Max : (x < kQ15Min ? kQ15Min : x));
}

#if defined(__ARM_FEATURE_DSP) && !defined(__SSE2__)
/// p[0] in the low and p[1] in the high halfword (little endian; Cortex-M
/// loads 32 bits from any halfword address).
ANC_REALTIME inline std::int32_t load_pair_q15(const q15_t* p) noexcept {
  std::int32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
#endif

/// Q15 × Q15 products accumulated in 64 bits: Σ a[i]·b[i] as an exact Q30 sum.
/// Scaling and overflow: each product fits in 31 bits; the int64 sum cannot
/// overflow for n < 2^32.
///
/// At run time on x86 (SSE2, every x86-64), 8 products at a time: `pmaddwd`
/// sums pairs into int32. A pair sum lies in [−2^31 + 2^16, 2^31] and only
/// 2^31 (all four operands −32768) wraps, to −2^31; minus 2^16 every pair sum
/// p is exact in int32. The lanes keep two int32 sums and never widen: S = Σ p
/// modulo 2^32 and H = Σ ⌊p / 2^16⌋, exact (|H| <= n·2^14). Then Σ p =
/// 2^16·H + L with L = Σ (p mod 2^16) in [0, 2^32) for n < 2^17, so
/// L = (S − 2^16·H) mod 2^32, and 2^16 per pair is added back. The same
/// integer, so bit for bit the loop (longer arrays take the loop).
///
/// On Arm cores with the DSP extension (__ARM_FEATURE_DSP: Cortex-M4, M7,
/// M33 with DSP, A-profile AArch32), 4 products per two `smlald`: each adds
/// the two 16 × 16-bit products of a pair of halfwords to the 64-bit
/// accumulator, exactly. The same integer, so bit for bit the loop.
ANC_REALTIME constexpr std::int64_t mac_q15(std::int64_t acc, const q15_t* a, const q15_t* b, std::size_t n) noexcept {
  std::size_t i = 0;
#if defined(__SSE2__)
  if (!std::is_constant_evaluated() && n >= 8 && n < (std::size_t{1} << 17)) {
    const __m128i off = _mm_set1_epi32(1 << 16);
    __m128i sum = _mm_setzero_si128(), high = _mm_setzero_si128();
    for (; i + 8 <= n; i += 8) {
      const __m128i p = _mm_sub_epi32(_mm_madd_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + i)),
                                                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + i))),
                                      off);
      sum = _mm_add_epi32(sum, p);
      high = _mm_add_epi32(high, _mm_srai_epi32(p, 16));
    }
    sum = _mm_add_epi32(sum, _mm_shuffle_epi32(sum, 0x4E));
    high = _mm_add_epi32(high, _mm_shuffle_epi32(high, 0x4E));
    sum = _mm_add_epi32(sum, _mm_shuffle_epi32(sum, 0xB1));
    high = _mm_add_epi32(high, _mm_shuffle_epi32(high, 0xB1));
    const std::int64_t h = _mm_cvtsi128_si32(high);
    const std::uint32_t low =
        static_cast<std::uint32_t>(_mm_cvtsi128_si32(sum)) - (static_cast<std::uint32_t>(h) << 16);
    acc += h * (std::int64_t{1} << 16) + static_cast<std::int64_t>(low) +
           static_cast<std::int64_t>(i / 2) * (std::int64_t{1} << 16);
  }
#elif defined(__ARM_FEATURE_DSP)
  if (!std::is_constant_evaluated()) {
    for (const q15_t* const end = a + (n & ~std::size_t{3}); a != end; a += 4, b += 4)
      acc = __smlald(load_pair_q15(b + 2), load_pair_q15(a + 2), __smlald(load_pair_q15(b), load_pair_q15(a), acc));
    for (std::size_t t = n & 3; t != 0; --t) acc += static_cast<std::int32_t>(*a++) * static_cast<std::int32_t>(*b++);
    return acc;
  }
#endif
  for (; i < n; ++i) acc += static_cast<std::int32_t>(a[i]) * static_cast<std::int32_t>(b[i]);
  return acc;
}

/// Same as mac_q15 with a strided second operand b[i·stride].
ANC_REALTIME constexpr std::int64_t mac_q15_strided(std::int64_t acc, const q15_t* a, const q15_t* b,
                                                    std::size_t stride, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) acc += static_cast<std::int32_t>(a[i]) * static_cast<std::int32_t>(b[i * stride]);
  return acc;
}

/// The output stage of arm_fir_q15 / arm_fir_decimate_q15: a Q30 (or, with a
/// post_shift, Q(30 − p)) accumulator to Q15 by arithmetic shift right
/// (truncation towards −∞), then saturation. CMSIS saturates the shifted value
/// after narrowing it to 32 bits; the two agree whenever |acc| < 2^46, i.e. for
/// every filter shorter than 2^16 taps.
ANC_REALTIME constexpr q15_t q15_from_acc(std::int64_t acc, int shift = 15) noexcept { return sat16(acc >> shift); }

/// Q15 dot product with the FIR output stage: sat16((Σ a[i]·b[i]) >> 15).
ANC_REALTIME constexpr q15_t dot_q15(const q15_t* a, const q15_t* b, std::size_t n) noexcept {
  return q15_from_acc(mac_q15(0, a, b, n));
}

/// Saturating Q15 difference a − b (the error e = d − y is never wrapped).
ANC_REALTIME constexpr q15_t sub_sat_q15(q15_t a, q15_t b) noexcept {
  return sat16(static_cast<std::int32_t>(a) - static_cast<std::int32_t>(b));
}

/// Round-to-nearest arithmetic shift right (ties towards +∞), shift >= 1.
ANC_REALTIME constexpr std::int64_t round_shift(std::int64_t x, int shift) noexcept {
  return (x + (std::int64_t{1} << (shift - 1))) >> shift;
}

/// Index of the highest set bit of v > 0 (floor(log2 v)); −1 for v == 0.
/// Compiles to one CLZ instruction on Arm.
ANC_REALTIME constexpr int floor_log2(std::uint64_t v) noexcept {
  int k = -1;
  while (v != 0) {
    v >>= 1;
    ++k;
  }
  return k;
}

// ---- Set-up time conversions (floating point; never on the audio path) ----

/// Rounds v·2^frac_bits to nearest; `ok` is cleared when it does not fit in
/// [lo, hi]. The result is clamped.
constexpr std::int64_t to_fixed(double v, int frac_bits, std::int64_t lo, std::int64_t hi, bool& ok) noexcept {
  double s = v;
  for (int i = 0; i < frac_bits; ++i) s *= 2.0;
  if (!(s == s)) {  // NaN
    ok = false;
    return 0;
  }
  const double r = s < 0 ? s - 0.5 : s + 0.5;
  if (r >= static_cast<double>(hi) + 1.0 || r <= static_cast<double>(lo) - 1.0) {
    ok = false;
    return r > 0 ? hi : lo;
  }
  return static_cast<std::int64_t>(r);  // truncation of r = round half away from zero of s
}

/// Nearest Q15 value of v; `ok` is cleared when v is outside [−1, 1 − 2^−16).
constexpr q15_t to_q15(double v, bool& ok) noexcept {
  return static_cast<q15_t>(to_fixed(v, 15, kQ15Min, kQ15Max, ok));
}

/// Q15 to double (tests, telemetry, set-up).
constexpr double from_q15(std::int32_t v) noexcept { return static_cast<double>(v) / 32768.0; }

/// Arithmetic policy of the Q15 filter units (FirQ15, DecimatorQ15,
/// TwoRateRegressorQ15): dot_q15, i.e. the exact int64 sum of Q30 products,
/// >> 15 (truncation towards −∞) and saturation to int16 (arm_fir_q15).
struct Q15Arith {
  ANC_REALTIME static q15_t dot(const q15_t* a, const q15_t* b, std::size_t n) noexcept { return dot_q15(a, b, n); }
};

}  // namespace anc::dsp
