// SPDX-License-Identifier: Apache-2.0
// Direct-form FIR filter, taps in natural order: y(n) = Σ_i b[i]·x(n − i).
//
// Memory: the caller provides the taps (kept by reference) and a state buffer
// of state_size(taps) elements (a doubled delay line). Construction and
// reset() clear the state; process() carries it across calls, so any split of
// a signal into blocks gives identical output.
// Real-time: process()/step() never allocate, lock or throw.
#pragma once

#include <cstddef>
#include <span>

#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/kernels.hpp"

namespace anc::dsp {

/// Arith: the arithmetic policy (FloatArith<T>, or Q15Arith for FirQ15).
template <class T, class Arith = FloatArith<T>>
class Fir {
 public:
  static constexpr std::size_t state_size(std::size_t taps) noexcept { return DelayLine<T>::storage_size(taps); }

  Fir() noexcept = default;
  Fir(std::span<const T> taps, std::span<T> state) noexcept : taps_(taps), line_(state, taps.size()) {}

  void reset() noexcept { line_.reset(); }

  ANC_REALTIME T step(T x) noexcept {
    line_.push(x);
    return Arith::dot(taps_.data(), line_.window(), taps_.size());
  }

  /// out[i] = y(n + i); `in` and `out` have the same length and may alias.
  ANC_REALTIME void process(std::span<const T> in, std::span<T> out) noexcept {
    for (std::size_t i = 0; i < in.size(); ++i) out[i] = step(in[i]);
  }

  std::span<const T> taps() const noexcept { return taps_; }
  /// The last taps().size() inputs, newest first.
  const T* history() const noexcept { return line_.window(); }

 private:
  std::span<const T> taps_{};
  DelayLine<T> line_{};
};

}  // namespace anc::dsp
