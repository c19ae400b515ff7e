// SPDX-License-Identifier: Apache-2.0
// The two-rate regressor state of one node (§2 and §4 of the spec).
//
// At every fast time n, step(x(n), s(n)) advances:
//   - the fast history          x(n) = [x(n), …, x(n−M1+1)]
//   - the decimator on s (the slow channel's source, by default x itself),
//     which produces u(m) at n = Δm + δ, and the slow history
//                               u(n) = [u(m(n)), …, u(m(n)−M2+1)]
//   - when a secondary-path model ŝ (Ls taps) is given, the filtered-x
//     histories of FxDMLMS:
//       x'(n) = Σ_j ŝ_j x(n−j)      x'(n) = [x'(n), …, x'(n−M1+1)]
//       f(n)  = Σ_j ŝ_j ū(n−j)      u'(n) = [f(n), f(n−Δ), …, f(n−(M2−1)Δ)]
//     where ū(n) = u(m(n)) is the slow signal held at the fast rate; u' is the
//     exact gradient of (s ∗ y)(n) with respect to the slow weights h.
//
// Memory: one caller-provided buffer of storage_size(shape) elements; the
// decimator and model taps are kept by reference.
// Real-time: step() never allocates, locks or throws.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "anc/dsp/arena.hpp"
#include "anc/dsp/decimator.hpp"
#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/kernels.hpp"

#if defined(__SSE2__)
#  include <emmintrin.h>
#endif

namespace anc::dsp {

struct TwoRateShape {
  std::size_t fast_taps = 0;       // M1
  std::size_t slow_taps = 0;       // M2 (0 = single-rate)
  std::size_t factor = 1;          // Δ
  std::size_t phase = 0;           // δ
  std::size_t decimator_taps = 1;  // L_d
  std::size_t model_taps = 0;      // Ls (0 = no filtered-x histories)

  constexpr std::size_t fast_history() const noexcept { return std::max(fast_taps, model_taps); }
  constexpr std::size_t f_history() const noexcept { return slow_taps == 0 ? 0 : (slow_taps - 1) * factor + 1; }
  constexpr bool filtered() const noexcept { return model_taps > 0; }
};

/// Arith: the arithmetic policy (FloatArith<T>, or Q15Arith for
/// TwoRateRegressorQ15), used by the decimator and both filtered histories.
template <class T, class Arith = FloatArith<T>>
class TwoRateRegressor {
  using Decimator = PolyphaseDecimator<T, Arith>;

 public:
  static constexpr std::size_t storage_size(const TwoRateShape& s) noexcept {
    using Line = DelayLine<T>;
    std::size_t n = Line::storage_size(s.fast_history()) + Line::storage_size(s.slow_taps);
    if (s.slow_taps > 0) n += Decimator::state_size(s.decimator_taps);
    if (s.filtered()) {
      n += Line::storage_size(s.fast_taps);  // x'
      if (s.slow_taps > 0) n += Line::storage_size(s.model_taps) + Line::storage_size(s.f_history()) + s.slow_taps;
    }
    return n;
  }

  TwoRateRegressor() noexcept = default;
  TwoRateRegressor(const TwoRateShape& shape, std::span<const T> decimator_taps, std::span<const T> model_taps,
                   std::span<T> storage) noexcept
      : shape_(shape), model_(model_taps) {
    // Too small a buffer: an inert regressor (all lengths 0) that ok() reports.
    ok_ = storage.size() >= storage_size(shape);
    ANC_DSP_ASSERT(ok_ && "TwoRateRegressor: storage smaller than storage_size(shape)");
    if (!ok_) {
      shape_ = TwoRateShape{};
      model_ = {};
      return;
    }
    Arena<T> arena(storage);
    x_ = DelayLine<T>(arena.take(DelayLine<T>::storage_size(shape.fast_history())), shape.fast_history());
    u_ = DelayLine<T>(arena.take(DelayLine<T>::storage_size(shape.slow_taps)), shape.slow_taps);
    if (shape.slow_taps > 0)
      dec_ =
          Decimator(decimator_taps, shape.factor, shape.phase, arena.take(Decimator::state_size(shape.decimator_taps)));
    if (shape.filtered()) {
      xf_ = DelayLine<T>(arena.take(DelayLine<T>::storage_size(shape.fast_taps)), shape.fast_taps);
      if (shape.slow_taps > 0) {
        ubar_ = DelayLine<T>(arena.take(DelayLine<T>::storage_size(shape.model_taps)), shape.model_taps);
        f_ = DelayLine<T>(arena.take(DelayLine<T>::storage_size(shape.f_history())), shape.f_history());
        uf_ = arena.take(shape.slow_taps).data();
      }
    }
    reset();
  }
  TwoRateRegressor(const TwoRateRegressor&) = delete;
  TwoRateRegressor& operator=(const TwoRateRegressor&) = delete;
  TwoRateRegressor(TwoRateRegressor&&) noexcept = default;
  TwoRateRegressor& operator=(TwoRateRegressor&&) noexcept = default;

  /// Clears every history and restarts the decimation schedule (time 0).
  void reset() noexcept {
    clear();
    dec_.reset();
  }

  /// Clears every history but keeps the decimation schedule on the running
  /// time, so slow samples stay at n = Δm + δ after a node reset.
  void clear() noexcept {
    x_.reset();
    u_.reset();
    dec_.clear();
    xf_.reset();
    ubar_.reset();
    f_.reset();
    for (std::size_t i = 0; uf_ != nullptr && i < shape_.slow_taps; ++i) uf_[i] = T{};
    held_ = T{};
    tick_ = false;
  }

  /// Advances one fast sample: x = reference x(n), s = slow-channel source.
  ANC_REALTIME void step(T x, T s) noexcept {
    x_.push(x);
    tick_ = false;
    if (shape_.slow_taps > 0) {
      T u;
      if (dec_.push(s, u)) {
        u_.push(u);
        held_ = u;
        tick_ = true;
      }
    }
    if (!shape_.filtered()) return;
    xf_.push(Arith::dot(model_.data(), x_.window(), shape_.model_taps));
    if (shape_.slow_taps == 0) return;
    ubar_.push(held_);
    f_.push(Arith::dot(model_.data(), ubar_.window(), shape_.model_taps));
    const T* f = f_.window();
    std::size_t i = 0;
#if defined(__SSE2__)
    // Q15, Δ = 2 on x86: 8 even samples per step (the low halves of the
    // 32-bit lanes, sign-extended and packed back, exactly), stored with one
    // 16-byte store that the update's 16-byte load of u' is forwarded from.
    // f[2i + 15] lies in the doubled line for i + 8 <= M2 (its length is 2·M2 − 1).
    if constexpr (std::is_same_v<T, std::int16_t>) {
      if (shape_.factor == 2)
        for (; i + 8 <= shape_.slow_taps; i += 8) {
          const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(f + 2 * i));
          const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(f + 2 * i + 8));
          _mm_storeu_si128(
              reinterpret_cast<__m128i*>(uf_ + i),
              _mm_packs_epi32(_mm_srai_epi32(_mm_slli_epi32(a, 16), 16), _mm_srai_epi32(_mm_slli_epi32(b, 16), 16)));
        }
    }
#endif
    for (; i < shape_.slow_taps; ++i) uf_[i] = f[i * shape_.factor];
  }

  /// True when the last step was at a kept slow instant n = Δm + δ.
  bool slow_tick() const noexcept { return tick_; }
  /// ū(n) = u(m(n)), zero before the first slow sample.
  T held_slow() const noexcept { return held_; }

  const T* fast() const noexcept { return x_.window(); }            // M1 values
  const T* slow() const noexcept { return u_.window(); }            // M2 values
  const T* filtered_fast() const noexcept { return xf_.window(); }  // M1 values (filtered shapes)
  const T* filtered_slow() const noexcept { return uf_; }           // M2 values (filtered shapes)

  const TwoRateShape& shape() const noexcept { return shape_; }
  /// False when the storage given to the constructor was smaller than
  /// storage_size(shape); the regressor is then inert (every length 0).
  bool ok() const noexcept { return ok_; }
  const Decimator& decimator() const noexcept { return dec_; }

 private:
  TwoRateShape shape_{};
  std::span<const T> model_{};
  DelayLine<T> x_{}, u_{}, xf_{}, ubar_{}, f_{};
  Decimator dec_{};
  T* uf_ = nullptr;
  T held_{};
  bool tick_ = false;
  bool ok_ = true;
};

}  // namespace anc::dsp
