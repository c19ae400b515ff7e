// SPDX-License-Identifier: Apache-2.0
// Polyphase decimator by Δ with phase δ (§2 of the spec).
//
// Slow sample m is produced at fast time n_m = Δm + δ:
//     u(m) = Σ_{i=0}^{L−1} b[i]·x(Δm + δ − i)
// Only the kept outputs are computed: a push() that is not at a kept instant
// costs one delay-line write. Taps are in natural order and kept by reference.
// The caller provides a state buffer of state_size(L) elements. Block length is
// free (any number of fast samples per call); state is carried across calls.
//
// Set-up is checked once by config_error(), never per sample.
// Real-time: push()/process() never allocate, lock or throw.
#pragma once

#include <cstddef>
#include <span>

#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/kernels.hpp"

namespace anc::dsp {

/// nullptr when (factor, phase, taps) is a valid decimator, else a message.
inline const char* decimator_config_error(std::size_t factor, std::size_t phase, std::size_t taps) noexcept {
  if (factor < 1) return "decimation factor must be >= 1";
  if (phase >= factor) return "decimation phase must be < decimation factor";
  if (taps < 1) return "decimator needs at least one tap";
  return nullptr;
}

/// Arith: the arithmetic policy (FloatArith<T>, or Q15Arith for DecimatorQ15).
template <class T, class Arith = FloatArith<T>>
class PolyphaseDecimator {
 public:
  static constexpr std::size_t state_size(std::size_t taps) noexcept { return DelayLine<T>::storage_size(taps); }
  /// Most outputs a call with `frames` fast samples can produce.
  static constexpr std::size_t max_outputs(std::size_t frames, std::size_t factor) noexcept {
    return (frames + factor - 1) / factor;
  }

  PolyphaseDecimator() noexcept = default;
  /// Preconditions: decimator_config_error(factor, phase, taps.size()) == nullptr.
  PolyphaseDecimator(std::span<const T> taps, std::size_t factor, std::size_t phase, std::span<T> state) noexcept
      : taps_(taps), line_(state, taps.size()), factor_(factor), phase_(phase) {
    reset();
  }

  /// Clears the history and restarts the schedule: the next push is fast time 0.
  void reset() noexcept {
    clear();
    until_ = phase_;
  }
  /// Clears the history only: outputs stay at n = Δm + δ of the running time
  /// (a node reset mid-stream must not shift its slow samples).
  void clear() noexcept { line_.reset(); }

  /// Pushes x(n); returns true and writes u(m) when n is a kept instant.
  ANC_REALTIME bool push(T x, T& out) noexcept {
    line_.push(x);
    if (until_ != 0) {
      --until_;
      return false;
    }
    until_ = factor_ - 1;
    out = Arith::dot(taps_.data(), line_.window(), taps_.size());
    return true;
  }

  /// Decimates a block; returns the number of slow samples written to `out`
  /// (at most max_outputs(in.size(), factor())).
  ANC_REALTIME std::size_t process(std::span<const T> in, std::span<T> out) noexcept {
    std::size_t count = 0;
    for (T x : in) {
      T u;
      if (push(x, u)) out[count++] = u;
    }
    return count;
  }

  std::size_t factor() const noexcept { return factor_; }
  std::size_t phase() const noexcept { return phase_; }
  std::span<const T> taps() const noexcept { return taps_; }
  /// Group delay in fast samples, (L − 1)/2: exact for the symmetric
  /// (linear-phase) default design, nominal for arbitrary explicit taps.
  double group_delay() const noexcept { return 0.5 * static_cast<double>(taps_.size() - 1); }

 private:
  std::span<const T> taps_{};
  DelayLine<T> line_{};
  std::size_t factor_ = 1;
  std::size_t phase_ = 0;
  std::size_t until_ = 0;  // fast samples to go before the next kept output
};

}  // namespace anc::dsp
