// SPDX-License-Identifier: Apache-2.0
// Q15 Adapt-then-Combine: w_k = Σ_{l∈N_k} c_lk φ_l with combination weights
// quantized so that every column sums exactly to one in Q15 (§5, §8).
//
// Weight format: c is an int32 in [0, 32768] standing for c / 2^15 (1.0 itself
// must be representable: a node without neighbours keeps c_kk = 1).
// quantize_column_q15() rounds a column by largest remainder: floor every
// c·2^15, then give the missing LSBs, one each, to the entries with the largest
// fractional parts (ties: lowest index), so Σ_l c_lk = 2^15 exactly. Hence a
// consensus (all φ_l equal) is a fixed point of the combine, bit for bit.
//
// Scaling and overflow (combine_q15): products c·φ < 2^30 are summed exactly
// in int64, rounded to nearest (ties towards +∞) by >> 15 and saturated. As
// the weights are non-negative and sum to one the result lies between the
// smallest and largest φ_l, so the saturation is a guard that never engages.
//
// Real-time: quantize_column_q15 is set-up time (floating point, no heap);
// combine_q15 is integer-only, noexcept, allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>

#include "anc/dsp/q15.hpp"

namespace anc::dsp {

/// Quantizes one column c[0..n) (non-negative, summing to one within 1e-9)
/// into q[0..n). Returns false when the column is not such a column.
inline bool quantize_column_q15(const double* c, std::size_t n, std::int32_t* q) noexcept {
  double sum = 0.0;
  std::int64_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(c[i] >= 0.0) || !(c[i] <= 1.0)) return false;
    sum += c[i];
    double s = c[i] * 32768.0;
    std::int64_t f = static_cast<std::int64_t>(s);  // floor for s >= 0
    q[i] = static_cast<std::int32_t>(f);
    total += f;
  }
  if (!(sum > 1.0 - 1e-9 && sum < 1.0 + 1e-9)) return false;
  // The deficit is below n (each floor loses < 1 LSB); hand it out one LSB at
  // a time to the largest remainder not yet served.
  std::int64_t deficit = kQ15One - total;
  constexpr std::size_t none = static_cast<std::size_t>(-1);
  while (deficit > 0) {
    std::size_t best = none;
    double best_r = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = c[i] * 32768.0 - static_cast<double>(q[i]);
      if (r > 0.0 && r > best_r) {  // r <= 0: already served (or exact)
        best_r = r;
        best = i;
      }
    }
    if (best == none) return false;
    ++q[best];
    --deficit;
  }
  return deficit == 0;
}

/// out[i] = sat16(round(Σ_j c[j]·phi[idx[j]·stride + i] / 2^15)), i < n.
/// `out` must not alias any φ.
ANC_REALTIME constexpr void combine_q15(q15_t* out, std::size_t n, const q15_t* phi, std::size_t stride,
                                        const std::uint32_t* idx, const std::int32_t* c, std::size_t count) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t acc = 0;
    for (std::size_t j = 0; j < count; ++j)
      acc += static_cast<std::int64_t>(c[j]) * phi[static_cast<std::size_t>(idx[j]) * stride + i];
    out[i] = sat16(round_shift(acc, 15));
  }
}

}  // namespace anc::dsp
