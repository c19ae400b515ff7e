// SPDX-License-Identifier: Apache-2.0
// Q15 two-rate (filtered-x) LMS: the controller output and the adapt step of
// §3/§4 in fixed point, after CMSIS-DSP's arm_lms_q15 (§8 of the spec).
//
// Weight format: with a headroom post_shift p (0 <= p <= 7) a weight int16 w
// stands for w·2^(p−15), so weights span [−2^p, 2^p). Signals are Q15.
//
// Output (arm_lms_q15): y = sat16((Σ w_i x_i + Σ h_i u_i) >> (15 − p)).
// Scaling and overflow: one exact int64 accumulator for both branches,
// arithmetic shift right (truncation), saturation to int16.
//
// Adapt step, per tap (φ = (1 − μγ)w + μ' e r of §3):
//     φ_i = sat16(w_i + round((α·r_i − λ_s·w_i) / 2^s))
// with α = μ·e (Q15 × Q15, exact in int32) and, for plain LMS, s = 30 + p;
// λ_s = μγ·2^s is the leakage in the same scale, so the update and the leakage
// share one rounding. Scaling and overflow: |α·r| < 2^45 and |λ_s·w| < 2^62
// (s <= 47, μγ < 1), so the int64 sum is exact; the rounding is to nearest
// (ties towards +∞), never truncation — truncation biases every update by
// −½ LSB and makes the weights drift; the result saturates to int16.
// Unlike arm_lms_q15, α = μ·e is not rounded back to Q15 before the tap
// product: at small errors that rounding would zero the whole update.
// Updates smaller than ½ LSB of a weight still vanish (the Q15 dead zone).
//
// Normalized LMS without division: μ' = μ / 2^⌊log2(ε + P)⌋ with P = ‖x'‖² +
// ‖u'‖² (exact int64 sum of squares in Q30), i.e. s = p + k, k = ⌊log2(ε+P)⌋
// (one CLZ). The effective step lies in [μ/(ε+P), 2μ/(ε+P)) — at most a factor
// two above exact NLMS, hence stable for every μ < 1 (exact NLMS is stable for
// μ < 2). s is clamped to [1, 47] (k > 47 − p needs ‖r‖² >= 2^(17−p) in real
// units, i.e. thousands of full-scale taps).
//
// Real-time: every function here is integer-only, noexcept, allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>

#include "anc/dsp/q15.hpp"

#if defined(__SSE2__)
#  include <emmintrin.h>
#elif defined(__ARM_FEATURE_DSP)
#  include <arm_acle.h>

#  include <cstring>
#endif

namespace anc::dsp {

inline constexpr int kQ15MaxPostShift = 7;
inline constexpr int kQ15LeakShift = 47;  // λ is kept as μγ·2^47

/// The wide controller output before saturation: (Σ w x + Σ h u) >> (15 − p).
ANC_REALTIME constexpr std::int64_t lms_output_wide_q15(const q15_t* w, const q15_t* x, std::size_t m1, const q15_t* h,
                                                        const q15_t* u, std::size_t m2, int post_shift) noexcept {
  return mac_q15(mac_q15(0, w, x, m1), h, u, m2) >> (15 - post_shift);
}

/// y = sat16((Σ w x + Σ h u) >> (15 − p)) (arm_lms_q15's output stage).
ANC_REALTIME constexpr q15_t lms_output_q15(const q15_t* w, const q15_t* x, std::size_t m1, const q15_t* h,
                                            const q15_t* u, std::size_t m2, int post_shift) noexcept {
  return sat16(lms_output_wide_q15(w, x, m1, h, u, m2, post_shift));
}

/// The per-sample constants of one adapt step.
struct LmsStepQ15 {
  std::int32_t alpha = 0;   // μ·e (Q30)
  std::int64_t lambda = 0;  // μγ·2^shift
  int shift = 30;           // s
};

/// λ = μγ·2^47 from μ (Q15) and γ·2^32 (gamma_q32); set-up / block rate.
constexpr std::int64_t leak_q47(q15_t mu, std::uint32_t gamma_q32) noexcept {
  return static_cast<std::int64_t>(mu) * static_cast<std::int64_t>(gamma_q32);
}

/// λ rescaled from 2^47 to 2^s (rounded), 1 <= s <= 47.
ANC_REALTIME constexpr std::int64_t leak_at(std::int64_t lambda47, int s) noexcept {
  return s >= kQ15LeakShift ? lambda47 : round_shift(lambda47, kQ15LeakShift - s);
}

/// Plain LMS: s = 30 + p.
ANC_REALTIME constexpr LmsStepQ15 lms_step_q15(q15_t mu, q15_t e, std::int64_t lambda47, int post_shift) noexcept {
  LmsStepQ15 st;
  st.alpha = static_cast<std::int32_t>(mu) * static_cast<std::int32_t>(e);
  st.shift = 30 + post_shift;
  st.lambda = leak_at(lambda47, st.shift);
  return st;
}

/// Normalized LMS by a power-of-two estimate of ε + P (P, ε in Q30, ε >= 1).
ANC_REALTIME constexpr LmsStepQ15 nlms_step_q15(q15_t mu, q15_t e, std::int64_t power_q30, std::int64_t eps_q30,
                                                std::int64_t lambda47, int post_shift) noexcept {
  LmsStepQ15 st;
  st.alpha = static_cast<std::int32_t>(mu) * static_cast<std::int32_t>(e);
  int s = post_shift + floor_log2(static_cast<std::uint64_t>(power_q30 + eps_q30));
  st.shift = s < 1 ? 1 : (s > kQ15LeakShift ? kQ15LeakShift : s);
  st.lambda = leak_at(lambda47, st.shift);
  return st;
}

/// Σ r_i² in Q30, the power P of a regressor (exact in int64).
ANC_REALTIME constexpr std::int64_t energy_q15(const q15_t* r, std::size_t n) noexcept { return mac_q15(0, r, r, n); }

/// φ_i = sat16(w_i + round((α·r_i − λ·w_i) / 2^s)); `out` may alias `w`.
ANC_REALTIME constexpr void lms_update_q15(q15_t* out, const q15_t* w, const q15_t* r, std::size_t n,
                                           const LmsStepQ15& st) noexcept {
  const std::int64_t half = std::int64_t{1} << (st.shift - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t acc = static_cast<std::int64_t>(st.alpha) * r[i] - st.lambda * w[i];
    out[i] = sat16(static_cast<std::int64_t>(w[i]) + ((acc + half) >> st.shift));
  }
}

/// lms_update_q15, bit for bit, 8 taps at a time with SSE2 (every x86-64; the
/// rest, and other targets, by lms_update_q15) when there is no leakage
/// (λ = 0), 16 <= s <= 40 (plain LMS: s = 30 + p) and α < 2^30 (only
/// μ = e = −32768 gives α = 2^30). Baseline x86-64 has no 64-bit vector
/// product; instead α = α_h·2^15 + α_l (α_h = α >> 15 and 0 <= α_l < 2^15
/// both fit int16 for α < 2^30), A = α_h·r and B = α_l·r are exact
/// 16 × 16-bit products, and
///   round((α·r) / 2^s) = ⌊(2^15·(A + 2^(s−16)) + B) / 2^s⌋
///                      = (A + 2^(s−16) + (B >> 15)) >> (s − 15),
/// since the low 15 bits of B cannot carry past the division; |A| <= 2^30,
/// so the sum fits int32 for s <= 40. Then φ = sat16(w + that), as there.
///
/// On Arm cores with the DSP extension (__ARM_FEATURE_DSP: Cortex-M4, ...),
/// two taps per step when λ = 0 and 30 <= s <= 47 (plain LMS always):
/// `smlawb` / `smlawt` give ⌊α·r / 2^16⌋ + 2^(s−17) for the low / high
/// halfword of a pair of r, exactly (|α·r| <= 2^45, the sum < 2^31), and
///   round((α·r) / 2^s) = ⌊(⌊α·r / 2^16⌋ + 2^(s−17)) / 2^(s−16)⌋,
/// since ⌊⌊X / a⌋ / b⌋ = ⌊X / (a·b)⌋ and the bias 2^(s−1) is a whole
/// multiple of 2^16. For s >= 30 that rounded step δ lies in [−2^15, 2^15 − 1]
/// (−2^45 <= α·r <= 2^45 − 2^30 for any int16 μ, e, r), so two of them fit
/// one word of halfwords and `qadd16` gives sat16(w + δ) for both taps.
ANC_REALTIME inline void lms_update_q15_fast(q15_t* out, const q15_t* w, const q15_t* r, std::size_t n,
                                             const LmsStepQ15& st) noexcept {
  std::size_t done = 0;
#if defined(__SSE2__)
  if (st.lambda == 0 && st.shift >= 16 && st.shift <= 40 && st.alpha < (std::int32_t{1} << 30)) {
    const __m128i vah = _mm_set1_epi16(static_cast<std::int16_t>(st.alpha >> 15));
    const __m128i val = _mm_set1_epi16(static_cast<std::int16_t>(st.alpha & 0x7FFF));
    const __m128i bias = _mm_set1_epi32(std::int32_t{1} << (st.shift - 16));
    const __m128i sh = _mm_cvtsi32_si128(st.shift - 15);
    for (; done + 8 <= n; done += 8) {
      const __m128i rv = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r + done));
      const __m128i wv = _mm_loadu_si128(reinterpret_cast<const __m128i*>(w + done));
      // 32-bit products from the low and high halves of the 16 × 16-bit ones.
      const __m128i alo = _mm_mullo_epi16(rv, vah), ahi = _mm_mulhi_epi16(rv, vah);
      const __m128i blo = _mm_mullo_epi16(rv, val), bhi = _mm_mulhi_epi16(rv, val);
      const __m128i a0 = _mm_unpacklo_epi16(alo, ahi), a1 = _mm_unpackhi_epi16(alo, ahi);
      const __m128i b0 = _mm_unpacklo_epi16(blo, bhi), b1 = _mm_unpackhi_epi16(blo, bhi);
      const __m128i d0 = _mm_sra_epi32(_mm_add_epi32(_mm_add_epi32(a0, bias), _mm_srai_epi32(b0, 15)), sh);
      const __m128i d1 = _mm_sra_epi32(_mm_add_epi32(_mm_add_epi32(a1, bias), _mm_srai_epi32(b1, 15)), sh);
      // w sign-extended to int32 (each lane with itself, shifted back), + Δ, saturated.
      const __m128i w0 = _mm_srai_epi32(_mm_unpacklo_epi16(wv, wv), 16);
      const __m128i w1 = _mm_srai_epi32(_mm_unpackhi_epi16(wv, wv), 16);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + done),
                       _mm_packs_epi32(_mm_add_epi32(w0, d0), _mm_add_epi32(w1, d1)));
    }
  }
#elif defined(__ARM_FEATURE_DSP)
  if (st.lambda == 0 && st.shift >= 30 && st.shift <= kQ15LeakShift) {
    const std::int32_t alpha = st.alpha, bias = std::int32_t{1} << (st.shift - 17);
    const int sh = st.shift - 16;
    done = n & ~std::size_t{1};
    q15_t* o = out;
    const q15_t* wp = w;
    for (const q15_t *rp = r, *const end = r + done; rp != end; rp += 2, wp += 2, o += 2) {
      std::int32_t rv, wv;
      std::memcpy(&rv, rp, sizeof rv);
      std::memcpy(&wv, wp, sizeof wv);
      const std::int32_t d0 = __smlawb(alpha, rv, bias) >> sh;
      const std::int32_t d1 = __smlawt(alpha, rv, bias) >> sh;
      const std::int32_t dv = static_cast<std::int32_t>((static_cast<std::uint32_t>(d0) & 0xFFFFu) |
                                                        (static_cast<std::uint32_t>(d1) << 16));
      const std::int32_t phi = __qadd16(wv, dv);
      std::memcpy(o, &phi, sizeof phi);
    }
  }
#endif
  if (done < n) lms_update_q15(out + done, w + done, r + done, n - done, st);
}

}  // namespace anc::dsp
