// SPDX-License-Identifier: Apache-2.0
// Vector kernels shared by the float and double paths (one template).
//
// Plain loops in a fixed summation order, so results are deterministic and
// independent of block size. These are the scalar reference paths; optimized
// variants must match them within the tolerance their tests state.
// Real-time: no allocation, no exceptions.
#pragma once

#include <cstddef>

#include "anc/dsp/realtime.hpp"

namespace anc::dsp {

/// Σ a[i]·b[i], i = 0..n-1.
template <class T>
ANC_REALTIME inline T dot(const T* a, const T* b, std::size_t n) noexcept {
  T acc{};
  for (std::size_t i = 0; i < n; ++i) acc += a[i] * b[i];
  return acc;
}

/// Σ a[i]·b[i·stride], i = 0..n-1.
template <class T>
ANC_REALTIME inline T dot_strided(const T* a, const T* b, std::size_t stride, std::size_t n) noexcept {
  T acc{};
  for (std::size_t i = 0; i < n; ++i) acc += a[i] * b[i * stride];
  return acc;
}

/// Σ a[i]², i = 0..n-1.
template <class T>
ANC_REALTIME inline T energy(const T* a, std::size_t n) noexcept {
  return dot(a, a, n);
}

/// LMS adapt step of §3: out[i] = keep·w[i] + step·r[i], with keep = 1 − μγ
/// (leakage) and step = μ'·e. `out` may alias `w`.
template <class T>
ANC_REALTIME inline void lms_adapt(T* out, const T* w, const T* r, T keep, T step, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = keep * w[i] + step * r[i];
}

/// Same as lms_adapt with a strided regressor r[i·stride].
template <class T>
ANC_REALTIME inline void lms_adapt_strided(T* out, const T* w, const T* r, std::size_t stride, T keep, T step,
                                           std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = keep * w[i] + step * r[i * stride];
}

/// out[i] += c·in[i]: one term of the Adapt-then-Combine sum w_k = Σ_l c_lk φ_l.
template <class T>
ANC_REALTIME inline void axpy(T* out, const T* in, T c, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] += c * in[i];
}

/// Arithmetic policy of the filter units (Fir, PolyphaseDecimator,
/// TwoRateRegressor): how a tap window reduces to one output sample. For
/// float and double it is the plain dot product; Q15Arith (q15.hpp) is the
/// fixed-point one. The units are otherwise the same code for every format.
template <class T>
struct FloatArith {
  ANC_REALTIME static T dot(const T* a, const T* b, std::size_t n) noexcept { return dsp::dot(a, b, n); }
};

}  // namespace anc::dsp
